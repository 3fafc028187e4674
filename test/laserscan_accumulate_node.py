#!/usr/bin/env python3
"""rostest: laserscan_to_points.py accumulates a map as Task 4 e) and g) describe.

The node runs with accumulate_points true, accumulate_every_n 3 and the fixed frame
given as '/map' (tf1 style). The bag written here has the tf chain of the Task 4 test,
its /tf in the old tf/tfMessage type, and a robot that stands still for its first second
(identical poses). Asserted: the 1st, 4th, 7th ... scans are processed, except those whose
pose equals the previously processed scan's and those whose transform did not come within
the lookup timeout (one 'Tf exception:' line each); each marker is the previous one plus
exactly the new scan's points (tf2 reference, 1e-6 m). The bag is then played again: the
restart message is printed once and the map starts over from the second scan of the new
playback.
"""
import unittest

import numpy as np
import rospy
import rostest
import tf.msg

from lab3_testing import bags, contract, references
from lab3_testing.laser_runs import ChainBagRun, answered
from lab3_testing.paths import PACKAGE

EVERY_N = 3


class TestAccumulation(ChainBagRun, unittest.TestCase):
    """Accumulation, identical-pose skipping and the restart of the playback."""

    @classmethod
    def setUpClass(cls):
        cls.set_up('laserscan_accumulate_', 'accumulate_under_test',
                   {'accumulate_points': True, 'accumulate_every_n': EVERY_N,
                    'fixed_frame_id': '/map'},
                   duration=2.5, still=1.0, tf_class=tf.msg.tfMessage)
        cls.first_play, cls.first_stdout = cls.play(first=0, since_line=0)
        cls.collector.clear()
        cls.second_play, cls.second_stdout = cls.play(first=1,
                                                      since_line=len(cls.first_stdout))
        cls.schedules = {first: contract.ScheduledScans(
            cls.reference, 'map', cls.scans,
            contract.accumulation_schedule(len(cls.scans), EVERY_N, first))
            for first in (0, 1)}

    @classmethod
    def play(cls, first, since_line):
        """Play the bag; return (markers, stdout lines) once its last scheduled scan is
        answered (the last scheduled scan is a moving one: a marker or a Tf exception)."""
        bags.play(cls.bag_path)
        last = cls.scans[contract.accumulation_schedule(len(cls.scans), EVERY_N, first)[-1]]
        stamp = last.header.stamp
        cls.clock.run_until(
            lambda: answered(cls.collector, cls.node.stdout_lines()[since_line:], stamp,
                             cls.scans),
            'the last scheduled scan to be answered', start=bags.bag_span(cls.bag_path)[1])
        return cls.collector.messages(), cls.node.stdout_lines()[since_line:]

    def assert_map_grows_by_one_scan(self, markers, expected):
        """Each marker is the previous one plus the next expected scan's points."""
        self.assertEqual([m.header.stamp for m in markers],
                         [self.scans[index].header.stamp for index, _ in expected])
        points = np.empty((0, 2))
        for marker, (index, scan_points) in zip(markers, expected):
            points = np.vstack((points, scan_points))
            self.assertEqual(marker.header.frame_id, 'map')
            got = references.marker_xy(marker)
            self.assertEqual(got.shape, points.shape, 'scan %d' % index)
            np.testing.assert_allclose(got, points, rtol=0, atol=1e-6,
                                       err_msg='scan %d' % index)

    def account(self, markers, stdout, first):
        return self.schedules[first].account([m.header.stamp for m in markers],
                                             contract.tf_exception_lines(stdout))

    def test_startup_lines(self):
        startup = contract.laser_startup_lines('/map', True, EVERY_N)
        self.assertEqual(contract.output_problems(self.first_stdout, startup, allowed=()), [])

    def test_every_nth_scan_is_accumulated(self):
        processed, failed = self.account(self.first_play, self.first_stdout, 0)
        print('first play: %d scans mapped, %d lookups timed out' % (len(processed), len(failed)))
        self.assert_map_grows_by_one_scan(self.first_play, processed)
        # A busy machine may time a lookup out; most of them must succeed all the same.
        self.assertGreater(len(processed), 0.8 * (len(processed) + len(failed)))

    def test_identical_poses_are_skipped(self):
        processed, failed = self.account(self.first_play, self.first_stdout, 0)
        schedule = self.schedules[0]
        skipped = [i for i in schedule.indices if i not in dict(processed) and i not in failed]
        # The robot stands still for 1 s: 1 processed, then about 11 skipped.
        self.assertGreaterEqual(len(skipped), 8)
        self.assertTrue(all(schedule.poses[i] == schedule.poses[0] for i in skipped))

    def test_restart_prints_and_starts_the_map_over(self):
        self.assertEqual(self.second_stdout[:1], [contract.LASER_RESTART])
        self.assertEqual(contract.output_problems(self.second_stdout[1:], [], allowed=()), [])
        # The first scan of the new playback is the one that reveals the jump; counting
        # starts over with the next one. Right after tf_buffer.clear() a lookup may lack
        # the transform just before its stamp: such scans print 'Tf exception:'.
        processed, failed = self.account(self.second_play, self.second_stdout[1:], 1)
        print('second play: %d scans mapped, %d lookups timed out'
              % (len(processed), len(failed)))
        first, _ = self.account(self.first_play, self.first_stdout, 0)
        self.assertGreater(len(processed), len(first) - 3)
        self.assert_map_grows_by_one_scan(self.second_play, processed)


if __name__ == '__main__':
    rospy.init_node('laserscan_accumulate_test')
    rostest.rosrun(PACKAGE, 'laserscan_accumulate', TestAccumulation)
