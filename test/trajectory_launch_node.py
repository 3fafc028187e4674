#!/usr/bin/env python3
"""rostest: launch/trajectory.launch with loop:=true on a written bag.

The launch file must set /use_sim_time itself (this suite's .test does not), play the bag
with --clock and --loop, and run the node, whose trajectory restarts on every loop.
"""
import unittest

import rospy
import rostest
from visualization_msgs.msg import Marker

from lab3_testing import contract, references
from lab3_testing.collectors import Collector
from lab3_testing.paths import PACKAGE
from lab3_testing.processes import roslaunch
from lab3_testing.scenarios import DirectScenario
from lab3_testing.waiting import wait_for

TOLERANCE = 1e-9
RESTARTS = 2


class TestTrajectoryLaunchLoop(unittest.TestCase):
    """The launch file on a looping bag, the node's output read from roslaunch's screen."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('trajectory_launch_test')
        cls.scenario = DirectScenario()
        cls.workdir, bag_path, cls.reference = cls.scenario.write_in_folder('direct.bag')
        cls.markers = Collector('robot_positions', Marker)
        cls.launch = roslaunch('trajectory.launch', 'bag:=%s' % bag_path, 'start:=0',
                               'loop:=true')
        try:
            # RESTARTS restarts printed and their trajectories begun: the loops between
            # them are complete.
            wait_for(lambda: cls.launch.stdout_lines().count(contract.TRAJECTORY_RESTART)
                     >= RESTARTS and len(contract.split_at_restarts(cls.markers.messages()))
                     >= RESTARTS + 1, '%d restarts of the trajectory' % RESTARTS)
            cls.use_sim_time = rospy.get_param('/use_sim_time', None)
            cls.alive = cls.launch.alive()
        finally:
            cls.launch.stop()

    def test_sets_use_sim_time(self):
        self.assertIs(self.use_sim_time, True)

    def test_prints_startup_lines_then_restarts_on_every_loop(self):
        lines = self.launch.stdout_lines()
        startup = contract.trajectory_startup_lines('map', 'base_link')
        first = lines.index(startup[0])
        self.assertEqual(lines[first:first + 3], startup)
        self.assertTrue(self.alive, self.launch.describe())

    def test_trajectory_starts_over_on_every_loop_and_follows_tf2(self):
        runs = contract.split_at_restarts(self.markers.messages())
        self.assertGreaterEqual(len(runs), RESTARTS + 1)
        for run in runs[1:]:
            self.assertEqual(len(run[0].points), 1)
            self.assertLess(run[0].header.stamp, self.scenario.at(self.scenario.MOVE_START))
        for run in runs:
            for marker in run:
                self.assertEqual(marker.type, Marker.LINE_STRIP)
                self.assertEqual(marker.header.frame_id, 'map')
                expected = references.position(self.reference, 'map', 'base_link',
                                               marker.header.stamp)
                for actual, wanted in zip(references.xyz(marker.points[-1]), expected):
                    self.assertAlmostEqual(actual, wanted, delta=TOLERANCE)
        seconds = self.scenario.MOVE_END - self.scenario.MOVE_START
        least, most = contract.timer_tick_bounds(seconds)
        for run in runs[1:-1]:  # complete loops: the whole drive, one point at each rest
            stamps = [marker.header.stamp for marker in run]
            moving = [s for s in stamps if self.scenario.at(self.scenario.MOVE_START) < s
                      < self.scenario.at(self.scenario.MOVE_END)]
            print('points per second of motion: %.1f' % (len(moving) / seconds))
            self.assertGreaterEqual(len(moving), least)
            self.assertLessEqual(len(moving), most)


if __name__ == '__main__':
    rostest.rosrun(PACKAGE, 'trajectory_launch', TestTrajectoryLaunchLoop)
