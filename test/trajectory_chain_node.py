#!/usr/bin/env python3
"""rostest: trajectory_visualization.py on a written tf-chain bag, played twice.

The bag (scenarios.ChainScenario) has a four-link chain with tf1-style ids, a robot frame
that appears one second in, still and moving phases. Three nodes run on it at once: one
with the default parameters, one given '/map' and '/base_link', and one given a robot
frame that never exists. Each node's stdout is captured. After each play sim time runs on
(the test publishes /clock) until both trajectories reach the robot's final position.
"""
import unittest

import rospy
import rostest
from nav_msgs.msg import Path
from visualization_msgs.msg import Marker

from lab3_testing import bags, contract, graph, references
from lab3_testing.collectors import Collector, SimClock
from lab3_testing.paths import PACKAGE
from lab3_testing.processes import NodeUnderTest
from lab3_testing.scenarios import ChainScenario
from lab3_testing.waiting import wait_for

TOLERANCE = 1e-9
PLAYS = 2


class TestTrajectoryOnChainBag(unittest.TestCase):
    """The node's output and trajectory on a bag played twice, checked against tf2."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('trajectory_chain_test')
        cls.scenario = ChainScenario()
        cls.workdir, bag_path, cls.reference = cls.scenario.write_in_folder('chain.bag')
        cls.markers = Collector('robot_positions', Marker)
        cls.paths = Collector('robot_path', Path)
        cls.slash_markers = Collector('slash/robot_positions', Marker)
        cls.ghost_markers = Collector('ghost/robot_positions', Marker)
        cls.nodes = {
            'default': NodeUnderTest('trajectory_visualization.py', 'trajectory_default'),
            'slash': NodeUnderTest(
                'trajectory_visualization.py', 'trajectory_slash',
                params={'fixed_frame_id': '/map', 'robot_frame_id': '/base_link'},
                remaps={'robot_positions': 'slash/robot_positions',
                        'robot_path': 'slash/robot_path'}),
            'ghost': NodeUnderTest(
                'trajectory_visualization.py', 'trajectory_ghost',
                params={'robot_frame_id': 'ghost_link'},
                remaps={'robot_positions': 'ghost/robot_positions',
                        'robot_path': 'ghost/robot_path'}),
        }
        cls.clock = SimClock()
        final = cls.reference_position(cls.scenario.end())
        try:
            graph.wait_for_subscriptions([node.name for node in cls.nodes.values()], ['/tf'])
            wait_for(lambda: all(recorder.connected() for recorder in (
                cls.markers, cls.paths, cls.slash_markers, cls.ghost_markers)),
                'the nodes to publish')
            for play in range(PLAYS):
                bags.play(bag_path)

                def caught_up(play=play):
                    for recorder in (cls.markers, cls.slash_markers):
                        runs = contract.split_at_restarts(recorder.messages())
                        if len(runs) != play + 1 or any(
                                abs(a - b) > TOLERANCE
                                for a, b in zip(references.xyz(runs[-1][-1].points[-1]), final)):
                            return False
                    return True
                cls.clock.run_until(caught_up, 'the trajectories of play %d to reach the '
                                    'final position' % (play + 1), start=cls.scenario.end())
            cls.alive_at_end = {name: node.alive() for name, node in cls.nodes.items()}
        finally:
            for node in cls.nodes.values():
                node.stop()

    def assert_close(self, actual, expected, what):
        for a, e in zip(actual, expected):
            self.assertAlmostEqual(a, e, delta=TOLERANCE, msg='%s: %r != %r'
                                   % (what, actual, expected))

    @classmethod
    def reference_position(cls, stamp):
        return references.position(cls.reference, 'map', 'base_link', stamp)

    def runs(self, recorder):
        return contract.split_at_restarts(recorder.messages())

    def test_printed_output(self):
        expected = {'default': ('map', 'base_link'), 'slash': ('/map', '/base_link'),
                    'ghost': ('map', 'ghost_link')}
        for name, frames in expected.items():
            lines = self.nodes[name].stdout_lines()
            self.assertEqual(contract.output_problems(
                lines, contract.trajectory_startup_lines(*frames),
                allowed=(contract.TRAJECTORY_RESTART,)), [], self.nodes[name].describe())

    def test_nodes_keep_running(self):
        self.assertEqual(self.alive_at_end, {'default': True, 'slash': True, 'ghost': True})

    def test_late_robot_frame_gives_tf_exceptions_then_a_trajectory(self):
        lines = self.nodes['default'].stdout_lines()
        tf_lines = contract.tf_exception_lines(lines)
        # The first second of each play has no robot frame: about 30 lookups fail.
        self.assertGreaterEqual(len(tf_lines), 10 * PLAYS, self.nodes['default'].describe())
        self.assertTrue(self.markers.messages())

    def test_unknown_frame_prints_tf_exceptions_and_publishes_nothing(self):
        tf_lines = contract.tf_exception_lines(self.nodes['ghost'].stdout_lines())
        # One line per tick of the timer, over the plays and the clock run on after them.
        seconds = PLAYS * self.scenario.DURATION + self.clock.seconds_run_on()
        least, most = contract.timer_tick_bounds(seconds)
        print('ghost: %d Tf exception lines in %.1f s of sim time (a 30 Hz timer: %.0f to '
              '%.0f)' % (len(tf_lines), seconds, least, most))
        self.assertGreaterEqual(len(tf_lines), least, self.nodes['ghost'].describe())
        self.assertLessEqual(len(tf_lines), most + 3 * PLAYS)  # the restarts' catch-up ticks
        naming_frame = [line for line in tf_lines if 'ghost_link' in line]
        self.assertGreater(len(naming_frame), 0.9 * len(tf_lines))
        self.assertEqual(self.ghost_markers.messages(), [])

    def test_marker_form(self):
        markers = self.markers.messages() + self.slash_markers.messages()
        self.assertGreater(len(markers), 100)
        for marker in markers:
            self.assertEqual(marker.type, Marker.LINE_STRIP)
            self.assertEqual(marker.action, Marker.ADD)
            self.assertEqual(marker.header.frame_id, 'map')
            self.assertEqual(marker.color.a, 1.0)
            self.assertEqual(marker.pose.orientation.w, 1.0)
            self.assertGreaterEqual(marker.scale.x, 0.05)

    def test_points_equal_tf2_lookups(self):
        for recorder in (self.markers, self.slash_markers):
            for run in self.runs(recorder):
                previous = []
                for marker in run:
                    self.assert_close(references.xyz(marker.points[-1]),
                                      self.reference_position(marker.header.stamp),
                                      'last point at %s' % marker.header.stamp)
                    self.assertEqual(marker.points[:len(previous)], previous)
                    previous = marker.points

    def test_restart_prints_and_starts_over(self):
        for recorder in (self.markers, self.slash_markers):
            runs = self.runs(recorder)
            self.assertEqual(len(runs), PLAYS)
            for run in runs:
                first = run[0]
                self.assertEqual(len(first.points), 1)
                self.assertGreaterEqual(first.header.stamp, self.scenario.at(
                    self.scenario.APPEAR))
                self.assertLess(first.header.stamp, self.scenario.at(
                    self.scenario.APPEAR + 0.2))
        lines = self.nodes['default'].stdout_lines()
        self.assertEqual(lines.count(contract.TRAJECTORY_RESTART), PLAYS - 1)

    def test_no_point_while_still_one_per_timer_tick_while_moving(self):
        scenario = self.scenario
        for run in self.runs(self.markers):
            # One message per appended point, so the message stamps are the point stamps.
            self.assertEqual(len(run[-1].points), len(run))
            stamps = [marker.header.stamp for marker in run]
            points = [references.xyz(point) for point in run[-1].points]
            for before, after in zip(points, points[1:]):
                self.assertNotEqual(before, after)
            still_start = [s for s in stamps if s <= scenario.at(scenario.MOVE_START)]
            still_end = [s for s in stamps if s >= scenario.at(scenario.MOVE_END)]
            moving = [s for s in stamps if scenario.at(scenario.MOVE_START) < s
                      < scenario.at(scenario.MOVE_END)]
            self.assertEqual(len(still_start), 1)
            self.assertLessEqual(len(still_end), 1)
            least, most = contract.timer_tick_bounds(scenario.MOVE_END - scenario.MOVE_START)
            print('points per second of motion: %.1f (a 30 Hz timer: %.0f to %.0f in %.0f s)'
                  % (len(moving) / (scenario.MOVE_END - scenario.MOVE_START), least, most,
                     scenario.MOVE_END - scenario.MOVE_START))
            self.assertGreaterEqual(len(moving), least)
            self.assertLessEqual(len(moving), most)
            self.assert_close(points[-1], self.reference_position(scenario.end()),
                              'final position')

    def test_path_is_the_same_trajectory(self):
        marker_runs = self.runs(self.markers)
        path_runs = contract.split_at_restarts(self.paths.messages(), 'poses')
        self.assertEqual(len(path_runs), len(marker_runs))
        for marker_run, path_run in zip(marker_runs, path_runs):
            path = path_run[-1]
            self.assertEqual(path.header.frame_id, 'map')
            self.assertEqual([references.xyz(pose.pose.position) for pose in path.poses],
                             [references.xyz(point) for point in marker_run[-1].points])
            for pose in path.poses:
                self.assertEqual(pose.header.frame_id, 'map')
                expected = self.reference.lookup_transform('map', 'base_link',
                                                           pose.header.stamp).transform
                self.assert_close(references.xyz(pose.pose.position),
                                  references.xyz(expected.translation), 'path position')
                self.assert_close(
                    (pose.pose.orientation.x, pose.pose.orientation.y,
                     pose.pose.orientation.z, pose.pose.orientation.w),
                    (expected.rotation.x, expected.rotation.y, expected.rotation.z,
                     expected.rotation.w), 'path orientation')


if __name__ == '__main__':
    rostest.rosrun(PACKAGE, 'trajectory_chain', TestTrajectoryOnChainBag)
