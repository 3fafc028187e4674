#!/usr/bin/env python3
"""rostest: laserscan_to_points.py reports tf failures and survives any scan (Task 4 c)).

First the node runs with a fixed frame that no transform reaches: every processed scan
must print 'Tf exception: <the exception>' and publish nothing, and the node must keep
running. Then a node with the default parameters gets scans of every awkward kind (NaN
and inf ranges, no-return zeros, a negative angle_increment, ranges that disagree with
angle_max, an empty scan, non-finite angles, a '/laser' frame id): one marker each, equal
to the tf2 reference, and no traceback.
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

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import laserscan_testing as lt  # noqa: E402


def _run(script_args, bag_path, expected_markers, name):
    """Run the node on a bag; return (node, markers) with the node still running."""
    collector = lt.MarkerCollector('/points')
    node = lt.NodeUnderTest('laserscan_to_points.py', name, script_args)
    lt.wait_for(lambda: lt.subscribed(node.name, ['/scan_front', '/tf', '/tf_static']), 20,
                'the node to subscribe to /scan_front and tf')
    lt.wait_for(lambda: len(node.stdout_lines()) >= 4, 20, 'the startup lines')
    lt.play(bag_path)
    lt.wait_for(lambda: len(collector.markers()) >= expected_markers, 20, 'the markers')
    time.sleep(1.0)  # wall clock: the last lookups time out, late markers arrive
    markers = collector.markers()
    collector.subscriber.unregister()
    return node, markers


class TestRobustness(unittest.TestCase):
    """Tf failures are reported, bad scans are survived."""

    @classmethod
    def setUpClass(cls):
        cls.directory = tempfile.mkdtemp(prefix='laserscan_robustness_')
        cls.chain_path = os.path.join(cls.directory, 'chain.bag')
        cls.chain_scans = lt.chain_bag(cls.chain_path, duration=0.6)
        cls.lost_node, cls.lost_markers = _run(
            ['scan:=/scan_front', '_fixed_frame_id:=nowhere'], cls.chain_path, 0, 'lost')
        cls.lost_alive = cls.lost_node.alive()
        cls.lost_node.stop()
        cls.awkward_path = os.path.join(cls.directory, 'awkward.bag')
        scans = lt.awkward_scans()
        statics = [lt.make_transform(100.0, 'map', 'laser', 1.0, 2.0, 0.0, 0.7),
                   lt.make_transform(100.0, 'map', 'base_laser_link', -1.0, 0.5, 0.0, -2.0)]
        lt.write_bag(cls.awkward_path, [], statics, scans)
        cls.awkward_scans = lt.read_scans(cls.awkward_path)
        cls.core = lt.reference_buffer(cls.awkward_path)
        cls.node, cls.markers = _run(['scan:=/scan_front'], cls.awkward_path,
                                     len(cls.awkward_scans), 'awkward')

    @classmethod
    def tearDownClass(cls):
        cls.node.stop()
        shutil.rmtree(cls.directory, ignore_errors=True)

    def test_unknown_fixed_frame_prints_tf_exceptions(self):
        lines = self.lost_node.stdout_lines()
        self.assertEqual(lines[:4], lt.startup_lines('nowhere'))
        errors = lines[4:]
        self.assertGreaterEqual(len(errors), 2, lines)
        for line in errors:
            self.assertTrue(line.startswith('Tf exception: '), line)
            self.assertIn('nowhere', line)
        self.assertEqual(self.lost_markers, [])

    def test_node_keeps_running_after_tf_exceptions(self):
        self.assertTrue(self.lost_alive, self.lost_node.stderr_text())
        self.assertNotIn('Traceback', self.lost_node.stderr_text())

    def test_awkward_scans_each_give_the_reference_marker(self):
        self.assertEqual(self.node.stdout_lines(), lt.startup_lines())
        self.assertEqual(len(self.markers), len(self.awkward_scans))
        for index, (marker, scan) in enumerate(zip(self.markers, self.awkward_scans)):
            self.assertEqual(marker.header.stamp, scan.header.stamp)
            self.assertEqual(marker.header.frame_id, 'map')
            expected, _ = lt.reference_fixed_points(self.core, 'map', scan)
            got = lt.marker_xy(marker)
            self.assertEqual(got.shape, expected.shape, 'scan %d' % index)
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6,
                                       err_msg='scan %d' % index)

    def test_node_survives_awkward_scans(self):
        self.assertTrue(self.node.alive(), self.node.stderr_text())
        self.assertNotIn('Traceback', self.node.stderr_text())


if __name__ == '__main__':
    rospy.init_node('laserscan_robustness_test')
    rostest.rosrun(lt.PACKAGE, 'laserscan_robustness', TestRobustness)
