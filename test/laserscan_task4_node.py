#!/usr/bin/env python3
"""rostest: laserscan_to_points.py puts each scan's points where tf2 says (Task 4 a)-f)).

The bag written here has a tf chain map -> odom -> base_link -> laser of three transforms
(two on /tf at different rates, one on /tf_static) and 40 Hz scans whose stamps fall
between the tf ticks; its scans carry the tf1-era frame id '/laser'. The node under test
runs with its default parameters. Every scan must give one marker in 'map' whose points
are the independent projection of the scan transformed with tf2_geometry_msgs by tf2's own
lookup_transform at the scan stamp, within 1e-6 m, or, if its transform did not come
within the 0.2 s (sim time) lookup timeout (a busy machine), one 'Tf exception:' line naming
its stamp and no marker. Its stdout must be the startup lines and nothing else but those.
"""
import unittest

import numpy as np
import rospy
import rostest
from visualization_msgs.msg import Marker

from lab3_testing import bags, contract, references, scenarios
from lab3_testing.laser_runs import ChainBagRun
from lab3_testing.paths import PACKAGE

# On an idle machine every scan is placed; a scan whose transform came too late for the
# lookup timeout is a busy machine, allowed by the rule, but not for most scans.
MIN_PLACED_SHARE = 0.8


class TestTask4PerScan(ChainBagRun, unittest.TestCase):
    """The Task 4 node, not accumulating, against tf2 and tf2_geometry_msgs."""

    @classmethod
    def setUpClass(cls):
        cls.set_up('laserscan_task4_', 'task4_under_test', duration=3.0, scan_frame='/laser')
        bags.play(cls.bag_path)
        # Sim time runs on past the bag, so that a lookup still waiting ends as the rule
        # says; every scan is then answered, by a marker or a 'Tf exception:' line.
        cls.clock.run_until(
            lambda: cls.collector.count() + len(contract.tf_exception_lines(
                cls.node.stdout_lines())) >= len(cls.scans),
            'a marker or a Tf exception for every scan', start=bags.bag_span(cls.bag_path)[1])
        cls.markers = cls.collector.messages()
        cls.stdout = cls.node.stdout_lines()
        cls.failed = contract.failed_stamps(cls.stdout, cls.scans)

    def placed_scans(self):
        return [scan for scan in self.scans
                if not contract.stamp_in(scan.header.stamp, self.failed)]

    def test_stdout_is_the_startup_lines_and_tf_exceptions(self):
        self.assertEqual(contract.output_problems(self.stdout, contract.laser_startup_lines(),
                                                  allowed=()), [])

    def test_each_scan_gives_a_marker_or_one_tf_exception(self):
        placed = self.placed_scans()
        print('%d of %d scans placed, %d lookups timed out'
              % (len(placed), len(self.scans), len(self.failed)))
        self.assertEqual(len(set(self.failed)), len(self.failed), 'one line per failed scan')
        self.assertEqual([m.header.stamp for m in self.markers],
                         [scan.header.stamp for scan in placed])
        self.assertGreaterEqual(len(placed), MIN_PLACED_SHARE * len(self.scans))
        self.assertGreater(len(self.scans), 100)
        for marker in self.markers:
            self.assertEqual(marker.header.frame_id, 'map')
            self.assertEqual(marker.type, Marker.POINTS)

    def test_points_equal_tf2_transform_at_the_scan_stamp(self):
        yaws = set()
        for index, (marker, scan) in enumerate(zip(self.markers, self.placed_scans())):
            expected, pose = references.reference_fixed_points(self.reference, 'map', scan)
            got = references.marker_xy(marker)
            self.assertEqual(got.shape, expected.shape, 'scan %d' % index)
            self.assertGreater(got.shape[0], 800)
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6,
                                       err_msg='scan %d' % index)
            yaws.add(round(pose[5], 3))
        self.assertGreater(len(yaws), 50, 'the robot should turn during the bag')

    def test_stamps_between_tf_ticks(self):
        # The reference lookups interpolate: no scan stamp is on a 50 Hz tf tick.
        offsets = [(scan.header.stamp.to_sec() - scenarios.CHAIN_START) / 0.02
                   for scan in self.scans]
        self.assertTrue(all(abs(o - round(o)) > 0.05 for o in offsets))


if __name__ == '__main__':
    rospy.init_node('laserscan_task4_test')
    rostest.rosrun(PACKAGE, 'laserscan_task4', TestTask4PerScan)
