#!/usr/bin/env python3
"""rostest: laserscan_to_points.py puts each scan's points where tf2 says (Task 4 a)-f)).

The bag written here has a tf chain map -> odom -> base_link -> laser of three transforms
(two on /tf at different rates, one on /tf_static) and 40 Hz scans whose stamps fall
between the tf ticks; its scans carry the tf1-era frame id '/laser'. The node under test
runs with its default parameters. Every scan must give one marker in 'map' whose points
are the independent projection of the scan transformed with tf2_geometry_msgs by tf2's own
lookup_transform at the scan stamp, within 1e-6 m. Its stdout must be exactly the four
startup lines the assignment prescribes.
"""
import os
import shutil
import sys
import tempfile
import time
import unittest

import numpy as np
import rospy
import rostest
from visualization_msgs.msg import Marker

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import laserscan_testing as lt  # noqa: E402


class TestTask4PerScan(unittest.TestCase):
    """The Task 4 node, not accumulating, against tf2 and tf2_geometry_msgs."""

    @classmethod
    def setUpClass(cls):
        cls.directory = tempfile.mkdtemp(prefix='laserscan_task4_')
        cls.bag_path = os.path.join(cls.directory, 'chain.bag')
        lt.chain_bag(cls.bag_path, duration=3.0, scan_frame='/laser')
        cls.scans = lt.read_scans(cls.bag_path)
        cls.core = lt.reference_buffer(cls.bag_path)
        cls.collector = lt.MarkerCollector('/points')
        cls.node = lt.NodeUnderTest('laserscan_to_points.py', 'task4_under_test',
                                    ['scan:=/scan_front'])
        lt.wait_for(lambda: lt.subscribed(cls.node.name, ['/scan_front', '/tf', '/tf_static']),
                    20, 'the node to subscribe to /scan_front and tf')
        lt.wait_for(cls.collector.connected, 20, 'the node to publish /points')
        lt.play(cls.bag_path)
        lt.wait_for(lambda: len(cls.collector.markers()) >= len(cls.scans), 20,
                    'one marker per scan')
        time.sleep(0.5)  # wall clock: let late extra markers (a defect) arrive too
        cls.markers = cls.collector.markers()

    @classmethod
    def tearDownClass(cls):
        cls.node.stop()
        shutil.rmtree(cls.directory, ignore_errors=True)

    def test_stdout_is_exactly_the_startup_lines(self):
        self.assertEqual(self.node.stdout_lines(), lt.startup_lines())

    def test_one_marker_per_scan_in_the_fixed_frame(self):
        self.assertEqual(len(self.markers), len(self.scans))
        self.assertGreater(len(self.scans), 100)
        for marker, scan in zip(self.markers, self.scans):
            self.assertEqual(marker.header.frame_id, 'map')
            self.assertEqual(marker.header.stamp, scan.header.stamp)
            self.assertEqual(marker.type, Marker.POINTS)

    def test_points_equal_tf2_transform_at_the_scan_stamp(self):
        yaws = set()
        for index, (marker, scan) in enumerate(zip(self.markers, self.scans)):
            expected, pose = lt.reference_fixed_points(self.core, 'map', scan)
            got = lt.marker_xy(marker)
            self.assertEqual(got.shape, expected.shape, 'scan %d' % index)
            self.assertGreater(got.shape[0], 800)
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6,
                                       err_msg='scan %d' % index)
            yaws.add(round(pose[5], 3))
        self.assertGreater(len(yaws), 50, 'the robot should turn during the bag')

    def test_stamps_between_tf_ticks(self):
        # The reference lookups interpolate: no scan stamp is on a 50 Hz tf tick.
        offsets = [(scan.header.stamp.to_sec() - lt.CHAIN_START) / 0.02 for scan in self.scans]
        self.assertTrue(all(abs(o - round(o)) > 0.05 for o in offsets))

    def test_node_alive_without_traceback(self):
        self.assertTrue(self.node.alive(), self.node.stderr_text())
        self.assertNotIn('Traceback', self.node.stderr_text())


if __name__ == '__main__':
    rospy.init_node('laserscan_task4_test')
    rostest.rosrun(lt.PACKAGE, 'laserscan_task4', TestTask4PerScan)
