#!/usr/bin/env python3
"""rostest: laserscan_to_points.py reports tf failures and survives any scan (Task 4 c)).

First the node runs with a fixed frame that no transform reaches: every scan must print
exactly one 'Tf exception: <the exception>' line (once its lookup has waited out the 0.2 s
sim-time timeout) and publish nothing, and the node must keep running. Then a node with
the default parameters gets scans of every awkward kind (NaN and inf ranges, no-return
zeros, a negative angle_increment, ranges that disagree with angle_max, an empty scan,
non-finite angles, a '/laser' frame id): one marker each, equal to the tf2 reference (or,
for a scan whose transform came too late on a busy machine, a 'Tf exception:' line), and
no traceback.
"""
import os
import shutil
import tempfile
import unittest

import numpy as np
import rospy
import rostest
from visualization_msgs.msg import Marker

from lab3_testing import bags, contract, references, scenarios
from lab3_testing.collectors import Collector, SimClock
from lab3_testing.laser_runs import assert_alive_without_traceback, start_node
from lab3_testing.paths import PACKAGE
from lab3_testing.processes import TRACEBACK


def _run(params, bag_path, scan_count, name):
    """Run the node on a bag until it answered every scan; return (node, markers) with
    the node still running."""
    collector = Collector('/points', Marker)
    node = start_node(name, params)
    bags.play(bag_path)
    SimClock().run_until(
        lambda: collector.count() + len(contract.tf_exception_lines(node.stdout_lines()))
        >= scan_count, 'a marker or a Tf exception for each of %d scans' % scan_count,
        start=bags.bag_span(bag_path)[1])
    markers = collector.messages()
    collector.unregister()
    return node, markers


class TestRobustness(unittest.TestCase):
    """Tf failures are reported, bad scans are survived."""

    @classmethod
    def setUpClass(cls):
        cls.directory = tempfile.mkdtemp(prefix='laserscan_robustness_')
        cls.chain_path = os.path.join(cls.directory, 'chain.bag')
        cls.chain_scans = scenarios.chain_bag(cls.chain_path, duration=0.6)
        cls.lost_node, cls.lost_markers = _run({'fixed_frame_id': 'nowhere'}, cls.chain_path,
                                               len(cls.chain_scans), 'lost')
        cls.lost_alive = cls.lost_node.alive()
        cls.lost_node.stop()
        cls.awkward_path = os.path.join(cls.directory, 'awkward.bag')
        statics = [bags.make_transform(100.0, 'map', 'laser', 1.0, 2.0, 0.0, 0.7),
                   bags.make_transform(100.0, 'map', 'base_laser_link', -1.0, 0.5, 0.0, -2.0)]
        bags.write_bag(cls.awkward_path, static_transforms=statics,
                       scans=scenarios.awkward_scans())
        cls.awkward_scans = bags.read_scans(cls.awkward_path)
        cls.reference = references.reference_buffer(cls.awkward_path)
        cls.node, cls.markers = _run({}, cls.awkward_path, len(cls.awkward_scans), 'awkward')

    @classmethod
    def tearDownClass(cls):
        cls.node.stop()
        shutil.rmtree(cls.directory, ignore_errors=True)

    def test_unknown_fixed_frame_prints_one_tf_exception_per_scan(self):
        lines = self.lost_node.stdout_lines()
        self.assertEqual(lines[:4], contract.laser_startup_lines('nowhere'))
        errors = lines[4:]
        self.assertEqual(len(errors), len(self.chain_scans), lines)
        for line in errors:
            self.assertTrue(line.startswith(contract.TF_EXCEPTION), line)
            self.assertIn('nowhere', line)
        self.assertEqual(self.lost_markers, [])

    def test_node_keeps_running_after_tf_exceptions(self):
        self.assertTrue(self.lost_alive, self.lost_node.stderr_text())
        self.assertNotIn(TRACEBACK, self.lost_node.stderr_text())

    def test_awkward_scans_each_give_the_reference_marker(self):
        stdout = self.node.stdout_lines()
        self.assertEqual(contract.output_problems(stdout, contract.laser_startup_lines(),
                                                  allowed=()), [])
        failed = contract.failed_stamps(stdout, self.awkward_scans)
        placed = [scan for scan in self.awkward_scans
                  if not contract.stamp_in(scan.header.stamp, failed)]
        self.assertLessEqual(len(failed), 2, 'static transforms only: lookups seldom wait')
        self.assertEqual([m.header.stamp for m in self.markers],
                         [scan.header.stamp for scan in placed])
        for index, (marker, scan) in enumerate(zip(self.markers, placed)):
            self.assertEqual(marker.header.frame_id, 'map')
            expected, _ = references.reference_fixed_points(self.reference, 'map', scan)
            got = references.marker_xy(marker)
            self.assertEqual(got.shape, expected.shape, 'scan %d' % index)
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6,
                                       err_msg='scan %d' % index)

    def test_node_survives_awkward_scans(self):
        assert_alive_without_traceback(self, self.node)


if __name__ == '__main__':
    rospy.init_node('laserscan_robustness_test')
    rostest.rosrun(PACKAGE, 'laserscan_robustness', TestRobustness)
