#!/usr/bin/env python3
"""rostest: laserscan_to_points.py and trajectory_visualization.py on a tf1-era bag.

The bag, written here and lz4-compressed with ``rosbag compress``: /tf of the old
tf/tfMessage type with '/'-prefixed frame ids; the chain /map -> /odom (5 Hz, drifting) ->
/base_footprint (50 Hz, driving) -> /base_link -> /laser_mount (fixed, repeated on /tf at
10 Hz, as tf1 robots did) -> /base_laser (latched /tf_static); 20 Hz scans on /base_scan in
frame '/base_laser' with NaN, +-inf, zero, below range_min and at or above range_max
beams; the last scan stamped 0.05 s after the last transform (the clock runs on 1 s, with
another topic). The nodes get '/map' and '/base_link' as parameters. Every scan gives
either a marker equal to the tf2 reference (1e-6 m) or one 'Tf exception:' line: the scans
tf2 cannot place all do, and the others only when their transform came too late on a busy
machine; the trajectory ends at tf2's last base_link position in map; neither node dies or
prints a traceback.
"""
import math
import os
import shutil
import subprocess
import tempfile
import unittest

import numpy as np
import rospy
import rostest
from genpy.dynamic import generate_dynamic
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker

from lab3_testing import bags, contract, graph, references
from lab3_testing.bags import make_scan, make_transform
from lab3_testing.collectors import Collector, SimClock
from lab3_testing.paths import PACKAGE
from lab3_testing.processes import TRACEBACK, NodeUnderTest
from lab3_testing.waiting import wait_for

START = 2000.0
DURATION = 2.0
TF1_MESSAGE = generate_dynamic('tf/tfMessage', TFMessage._full_text)['tf/tfMessage']


def _tf1_bag(path):
    """Write the bag (uncompressed); return nothing: read it back for the references."""
    tf_messages = []
    for tick in range(int(DURATION / 0.02) + 1):
        stamp = START + 0.02 * tick
        s = stamp - START
        transforms = [make_transform(stamp, '/odom', '/base_footprint', 0.8 * s,
                                     0.3 * math.sin(s), 0.0, 0.5 * s)]
        if tick % 10 == 0:
            transforms.append(make_transform(stamp, '/map', '/odom', 2.0 + 0.05 * s, -1.0,
                                             0.0, 0.3))
        if tick % 5 == 0:
            transforms += [
                make_transform(stamp, '/base_footprint', '/base_link', 0, 0, 0.1, 0),
                make_transform(stamp, '/base_link', '/laser_mount', 0.2, -0.05, 0.2, 0.4)]
        tf_messages.append(transforms)
    static = [make_transform(START, 'laser_mount', 'base_laser', 0.05, 0.0, 0.1, math.pi)]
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
        scans.append(make_scan(stamp, '/base_laser', ranges, angle_min=-math.pi / 2,
                               angle_increment=math.radians(0.5), range_min=0.1))
        stamp += 0.05
    # Another topic goes on after tf ends, so the played clock runs past the lookups'
    # 0.2 s timeout (a recorder's /rosout would do the same).
    heartbeat = [('/heartbeat', String(data='alive'), START + DURATION + 0.1 * tick)
                 for tick in range(1, 11)]
    bags.write_bag(path, tf_messages, static, scans, scan_topic='/base_scan',
                   tf_class=TF1_MESSAGE, extra=heartbeat)


class TestTf1Bag(unittest.TestCase):
    """The nodes on a tf1-era, compressed bag."""

    @classmethod
    def setUpClass(cls):
        cls.directory = tempfile.mkdtemp(prefix='robustness_tf1_')
        cls.bag_path = os.path.join(cls.directory, 'tf1_robot.bag')
        _tf1_bag(cls.bag_path)
        subprocess.run(['rosbag', 'compress', '--lz4', '--quiet', cls.bag_path], check=True,
                       stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, timeout=60)
        cls.scans = bags.read_scans(cls.bag_path, '/base_scan')
        cls.reference = references.reference_buffer(cls.bag_path)
        cls.points = Collector('/points', Marker)
        # A subscriber on every topic of the bag; the playback starts once all are connected.
        cls.heartbeat = rospy.Subscriber('/heartbeat', String, lambda _: None)
        cls.trajectory = Collector('/robot_positions', Marker)
        cls.laser = NodeUnderTest('laserscan_to_points.py', 'tf1_points',
                                  params={'fixed_frame_id': '/map'},
                                  remaps={'scan': '/base_scan'})
        cls.robot = NodeUnderTest('trajectory_visualization.py', 'tf1_trajectory',
                                  params={'fixed_frame_id': '/map',
                                          'robot_frame_id': '/base_link'})
        graph.wait_for_subscriptions([cls.laser.name], ['/base_scan', '/tf', '/tf_static'])
        graph.wait_for_subscriptions([cls.robot.name], ['/tf', '/tf_static'])
        wait_for(lambda: cls.points.connected() and cls.trajectory.connected(),
                 'the nodes to publish')
        bags.play(cls.bag_path)
        # Sim time runs on: every lookup still waiting ends, and the trajectory's timer
        # ticks on the last transforms (the chain's latest common time is the end of tf).
        end = rospy.Time.from_sec(START + DURATION)

        def done():
            last = cls.trajectory.last()
            answers = cls.points.count() + len(contract.tf_exception_lines(
                cls.laser.stdout_lines()))
            return answers >= len(cls.scans) and last is not None and last.header.stamp == end
        SimClock().run_until(done, 'every scan answered and the trajectory at the end of tf',
                             start=bags.bag_span(cls.bag_path)[1])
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

    def test_every_scan_is_its_tf2_reference_or_a_tf_exception(self):
        by_stamp = {marker.header.stamp: marker for marker in self.points.messages()}
        lines = contract.tf_exception_lines(self.laser.stdout_lines())
        self.assertEqual(len(by_stamp) + len(lines), len(self.scans))
        placeable = [scan for scan in self.scans
                     if references.placeable(self.reference, 'map', scan)]
        unplaced = len(self.scans) - len(placeable)
        for scan in self.scans:
            if scan not in placeable:  # tf2 cannot place it either (before the chain, after tf)
                self.assertNotIn(scan.header.stamp, by_stamp)
        for scan in placeable:
            marker = by_stamp.get(scan.header.stamp)
            if marker is None:
                continue  # its transform came too late: one of the Tf exception lines
            expected, _ = references.reference_fixed_points(self.reference, 'map', scan)
            self.assertEqual(marker.header.frame_id, 'map')
            self.assertEqual(marker.type, Marker.POINTS)
            got = references.marker_xy(marker)
            self.assertEqual(got.shape, expected.shape)
            np.testing.assert_allclose(got, expected, atol=1e-6)
        print('%d scans: %d mapped, %d not placeable, %d timed out'
              % (len(self.scans), len(by_stamp), unplaced, len(lines) - unplaced))
        self.assertGreaterEqual(len(by_stamp), 0.8 * len(placeable))
        self.assertGreaterEqual(unplaced, 1, 'the last scan is stamped after the last tf')

    def test_trajectory_follows_base_link_in_map(self):
        last = self.trajectory.last()
        self.assertEqual(last.header.frame_id, 'map')
        self.assertGreater(len(last.points), 10)
        expected = self.reference.lookup_transform('map', 'base_link', last.header.stamp)
        self.assertAlmostEqual(last.points[-1].x, expected.transform.translation.x, places=9)
        self.assertAlmostEqual(last.points[-1].y, expected.transform.translation.y, places=9)
        # The chain's latest common time: all its dynamic links end at START + DURATION.
        self.assertAlmostEqual(last.header.stamp.to_sec(), START + DURATION, places=6)

    def test_startup_lines_and_no_traceback(self):
        self.assertEqual(contract.output_problems(
            self.robot.stdout_lines(), contract.trajectory_startup_lines('/map', '/base_link'),
            allowed=()), [])
        self.assertEqual(self.alive, (True, True))
        for node in (self.laser, self.robot):
            self.assertNotIn(TRACEBACK, node.stderr_text())


if __name__ == '__main__':
    rospy.init_node('robustness_tf1_bag_test')
    rostest.rosrun(PACKAGE, 'robustness_tf1_bag', TestTf1Bag)
