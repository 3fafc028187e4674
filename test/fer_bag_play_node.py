#!/usr/bin/env python3
"""rostest: data/fer-bc-ground-floor.bag played with rosbag play --clock.

The test subscribes to the bag's topics, then plays the bag from 20 s (across the end of
the still start) at twice real time. After 2 s of bag time it creates a tf2 listener, a
late joiner: only a re-latched /tf_static can give it base_link -> laser. It then checks
the scans' frame, beam count and rate in bag time, and places scans in map with tf2 at
their stamps: the points must lie on the floor plan. The test's own lookups wait up to 2 s
of sim time (the 0.2 s of Task 4 c) is the nodes' rule; the test's listener may lag on a
busy machine).
"""
import math
import threading
import unittest

import numpy as np
import rosbag
import rospy
import rostest
import tf2_ros
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage

from lab3_0036465831.standins.fer import floorplan
from lab3_testing import bags, paths
from lab3_testing.waiting import wait_for

PLAY_FROM = 20.0
PLAY_FOR = 16.0
RATE = 2.0
PLACED = 20
LOOKUP_TIMEOUT = rospy.Duration(2.0)  # sim time


class TestFerBagPlayback(unittest.TestCase):
    """The bag as the assignment's nodes see it during playback."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('fer_bag_play_test')
        cls.bag_path = paths.fer_bag()
        with rosbag.Bag(cls.bag_path) as bag:
            cls.bag_start = bag.get_start_time()
            cls.static = next(bag.read_messages(topics=['/tf_static']))[1].transforms[0]
        cls.lock = threading.Lock()
        cls.scans = []
        # Subscribers on every topic: the playback starts once each is connected to it.
        cls.subscribers = [rospy.Subscriber('/scan_front', LaserScan, cls._on_scan,
                                            queue_size=None),
                           rospy.Subscriber('/tf', TFMessage, lambda _: None),
                           rospy.Subscriber('/tf_static', TFMessage, lambda _: None)]
        cls.player = bags.player(cls.bag_path, '--start', str(PLAY_FROM), '--duration',
                                 str(PLAY_FOR), '--rate', str(RATE))
        wait_for(lambda: rospy.get_time() > cls.bag_start + PLAY_FROM + 2.0,
                 'the bag clock to pass %.0f s' % (PLAY_FROM + 2.0))
        cls.buffer = tf2_ros.Buffer(cache_time=rospy.Duration(30))
        cls.listener = tf2_ros.TransformListener(cls.buffer)
        cls.placed = []
        wait_for(cls._place_next, '%d scans placed by tf2' % PLACED)
        if cls.player.wait(60.0) is None:
            raise AssertionError('rosbag play did not end: ' + cls.player.describe())

    @classmethod
    def _place_next(cls):
        """Place the next scan stamped after the listener joined; return whether all are."""
        with cls.lock:
            pending = [s for s in cls.scans
                       if s.header.stamp.to_sec() > cls.bag_start + PLAY_FROM + 3.0]
        for scan in pending[len(cls.placed):len(cls.placed) + 1]:
            try:
                transform = cls.buffer.lookup_transform('map', scan.header.frame_id,
                                                        scan.header.stamp, LOOKUP_TIMEOUT)
            except tf2_ros.TransformException as err:
                raise AssertionError('tf2 lookup map <- laser failed: %s' % err)
            cls.placed.append((scan, transform))
        return len(cls.placed) >= PLACED

    @classmethod
    def _on_scan(cls, scan):
        with cls.lock:
            cls.scans.append(scan)

    @classmethod
    def tearDownClass(cls):
        cls.player.stop()

    def test_late_listener_gets_the_latched_static_transform(self):
        mount = self.buffer.lookup_transform('base_link', 'laser', rospy.Time(0),
                                             rospy.Duration(1.0)).transform
        expected = self.static.transform
        self.assertAlmostEqual(mount.translation.x, expected.translation.x)
        self.assertAlmostEqual(mount.translation.y, expected.translation.y)
        self.assertAlmostEqual(mount.translation.z, expected.translation.z)
        self.assertAlmostEqual(mount.rotation.w, expected.rotation.w)
        self.assertGreater(math.hypot(mount.translation.x, mount.translation.y), 0.05)

    def test_scans_are_40_hz_in_frame_laser(self):
        with self.lock:
            scans = list(self.scans)
        self.assertGreater(len(scans), 200)
        stamps = np.array([s.header.stamp.to_sec() for s in scans])
        self.assertAlmostEqual((stamps.size - 1) / (stamps[-1] - stamps[0]), 40.0, delta=1.0)
        self.assertTrue(all(s.header.frame_id == 'laser' and len(s.ranges) == 1081
                            for s in scans))

    def test_scans_placed_by_tf2_lie_on_the_walls(self):
        self.assertEqual(len(self.placed), PLACED, 'too few scans placed in map')
        plan = floorplan.load_floorplan(self.bag_path)
        points = []
        for scan, transform in self.placed:
            ranges = np.array(scan.ranges)
            keep = ranges > 0.0
            rotation = transform.transform.rotation
            yaw = 2.0 * math.atan2(rotation.z, rotation.w)
            angles = yaw + scan.angle_min + np.arange(ranges.size) * scan.angle_increment
            origin = transform.transform.translation
            points.append(np.column_stack([origin.x + ranges[keep] * np.cos(angles[keep]),
                                           origin.y + ranges[keep] * np.sin(angles[keep])]))
        distances = plan.distance_to_walls(np.vstack(points))
        self.assertLess(np.percentile(distances, 99), 0.05)


if __name__ == '__main__':
    rostest.rosrun(paths.PACKAGE, 'fer_bag_play', TestFerBagPlayback)
