#!/usr/bin/env python3
"""rostest: laserscan_to_points.py and trajectory_visualization.py on a tf1-era bag.

The bag, written here and lz4-compressed with ``rosbag compress``: /tf of the old
tf/tfMessage type with '/'-prefixed frame ids; the chain /map -> /odom (5 Hz, drifting) ->
/base_footprint (50 Hz, driving) -> /base_link -> /laser_mount (fixed, repeated on /tf at
10 Hz, as tf1 robots did) -> /base_laser (latched /tf_static); 20 Hz scans on /base_scan in
frame '/base_laser' with NaN, +-inf, zero, below range_min and at or above range_max
beams; the last scan stamped 0.05 s after the last transform (the clock runs on 1 s, with
another topic). The nodes get '/map' and
'/base_link' as parameters. Every scan that tf2 can place must come out as a marker equal
to the tf2 reference (1e-6 m); the others print 'Tf exception:'; the trajectory ends at
tf2's last base_link position in map; neither node dies or prints a traceback.
"""
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

import numpy as np
import rosbag
import rospy
import rostest
from genpy.dynamic import generate_dynamic
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import laserscan_testing as lt  # noqa: E402

START = 2000.0
DURATION = 2.0
TF1_MESSAGE = generate_dynamic('tf/tfMessage', TFMessage._full_text)['tf/tfMessage']


def _tf1_bag(path):
    """Write the bag (uncompressed); return nothing: read it back for the references."""
    tf_messages = []
    for tick in range(int(DURATION / 0.02) + 1):
        stamp = START + 0.02 * tick
        s = stamp - START
        transforms = [lt.make_transform(stamp, '/odom', '/base_footprint', 0.8 * s,
                                        0.3 * math.sin(s), 0.0, 0.5 * s)]
        if tick % 10 == 0:
            transforms.append(lt.make_transform(stamp, '/map', '/odom', 2.0 + 0.05 * s, -1.0,
                                                0.0, 0.3))
        if tick % 5 == 0:
            transforms += [
                lt.make_transform(stamp, '/base_footprint', '/base_link', 0, 0, 0.1, 0),
                lt.make_transform(stamp, '/base_link', '/laser_mount', 0.2, -0.05, 0.2, 0.4)]
        tf_messages.append(transforms)
    static = [lt.make_transform(START, 'laser_mount', 'base_laser', 0.05, 0.0, 0.1, math.pi)]
    rng = np.random.default_rng(7)
    scans = []
    stamp = START + 0.013
    while stamp <= START + DURATION + 0.05:
        ranges = rng.uniform(0.3, 20.0, 361)
        ranges[::17] = float('nan')
        ranges[3::19] = float('inf')
        ranges[5::23] = float('-inf')
        ranges[7::29] = 0.0
        ranges[9::31] = 0.01  # below range_min
        ranges[11::37] = 30.0  # range_max: no return
        ranges[13::41] = 45.0
        scans.append(lt.make_scan(stamp, '/base_laser', ranges, angle_min=-math.pi / 2,
                                  angle_increment=math.radians(0.5), range_min=0.1))
        stamp += 0.05
    lt.write_bag(path, tf_messages, static, scans, scan_topic='/base_scan',
                 tf_class=TF1_MESSAGE)
    # Another topic goes on after tf ends, so the played clock runs past the lookups'
    # 0.2 s timeout (a recorder's /rosout would do the same).
    with rosbag.Bag(path, 'a') as bag:
        for tick in range(1, 11):
            bag.write('/heartbeat', String(data='alive'),
                      rospy.Time.from_sec(START + DURATION + 0.1 * tick))


class TestTf1Bag(unittest.TestCase):
    """The nodes on a tf1-era, compressed bag."""

    @classmethod
    def setUpClass(cls):
        cls.directory = tempfile.mkdtemp(prefix='robustness_tf1_')
        cls.bag_path = os.path.join(cls.directory, 'tf1_robot.bag')
        _tf1_bag(cls.bag_path)
        subprocess.run(['rosbag', 'compress', '--lz4', '--quiet', cls.bag_path], check=True,
                       stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, timeout=60)
        cls.scans = lt.read_scans(cls.bag_path, '/base_scan')
        cls.core = lt.reference_buffer(cls.bag_path)
        cls.points = lt.MarkerCollector('/points')
        # rosbag play --wait-for-subscribers waits for one on every topic of the bag.
        cls.heartbeat = rospy.Subscriber('/heartbeat', String, lambda _: None)
        cls.trajectory = lt.MarkerCollector('/robot_positions')
        cls.laser = lt.NodeUnderTest('laserscan_to_points.py', 'tf1_points',
                                     ['scan:=/base_scan', '_fixed_frame_id:=/map'])
        cls.robot = lt.NodeUnderTest('trajectory_visualization.py', 'tf1_trajectory',
                                     ['_fixed_frame_id:=/map', '_robot_frame_id:=/base_link'])
        lt.wait_for(lambda: lt.subscribed('/tf1_points', ['/base_scan', '/tf', '/tf_static'])
                    and lt.subscribed('/tf1_trajectory', ['/tf', '/tf_static']), 20,
                    'the nodes to subscribe')
        lt.wait_for(lambda: cls.points.connected() and cls.trajectory.connected(), 20,
                    'the nodes to publish')
        lt.play(cls.bag_path)
        time.sleep(1.5)  # wall clock: the last lookup times out, the last markers arrive
        cls.alive = (cls.laser.alive(), cls.robot.alive())
        cls.laser.stop()
        cls.robot.stop()

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.directory, ignore_errors=True)

    def test_bag_is_what_the_test_means(self):
        info = subprocess.run(['rosbag', 'info', '--yaml', self.bag_path], check=True,
                              stdout=subprocess.PIPE, universal_newlines=True).stdout
        self.assertIn('compression: lz4', info)
        self.assertIn('tf/tfMessage', info)

    def test_every_placeable_scan_is_its_tf2_reference(self):
        by_stamp = {marker.header.stamp: marker for marker in self.points.markers()}
        placed = 0
        unplaced = 0
        for scan in self.scans:
            try:
                expected, _ = lt.reference_fixed_points(self.core, 'map', scan)
            except Exception:  # tf2 cannot place it either (before the chain, after tf)
                unplaced += 1
                self.assertNotIn(scan.header.stamp, by_stamp)
                continue
            self.assertIn(scan.header.stamp, by_stamp, 'no marker for a placeable scan')
            marker = by_stamp[scan.header.stamp]
            self.assertEqual(marker.header.frame_id, 'map')
            self.assertEqual(marker.type, Marker.POINTS)
            got = lt.marker_xy(marker)
            self.assertEqual(got.shape, expected.shape)
            np.testing.assert_allclose(got, expected, atol=1e-6)
            placed += 1
        self.assertGreaterEqual(placed, len(self.scans) - 3)
        self.assertGreaterEqual(unplaced, 1, 'the last scan is stamped after the last tf')
        exceptions = [line for line in self.laser.stdout_lines()
                      if line.startswith('Tf exception: ')]
        self.assertEqual(len(exceptions), unplaced, self.laser.stdout_lines())

    def test_trajectory_follows_base_link_in_map(self):
        markers = self.trajectory.markers()
        self.assertTrue(markers)
        last = markers[-1]
        self.assertEqual(last.header.frame_id, 'map')
        self.assertGreater(len(last.points), 10)
        expected = self.core.lookup_transform_core('map', 'base_link', last.header.stamp)
        self.assertAlmostEqual(last.points[-1].x, expected.transform.translation.x, places=9)
        self.assertAlmostEqual(last.points[-1].y, expected.transform.translation.y, places=9)
        # The chain's latest common time: all its dynamic links end at START + DURATION.
        self.assertAlmostEqual(last.header.stamp.to_sec(), START + DURATION, places=6)

    def test_startup_lines_and_no_traceback(self):
        self.assertEqual(self.robot.stdout_lines()[:3],
                         ['Starting the trajectory visualization node.',
                          'fixed_frame_id: /map', 'robot_frame_id: /base_link'])
        self.assertEqual(self.alive, (True, True))
        for node in (self.laser, self.robot):
            self.assertNotIn('Traceback', node.stderr_text())


if __name__ == '__main__':
    rospy.init_node('robustness_tf1_bag_test')
    rostest.rosrun(lt.PACKAGE, 'robustness_tf1_bag', TestTf1Bag)
