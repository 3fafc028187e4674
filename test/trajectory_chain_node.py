#!/usr/bin/env python3
"""rostest: trajectory_visualization.py on a written tf-chain bag, played twice.

The bag (bagfixtures_trajectory.ChainScenario) has a four-link chain with tf1-style ids,
a robot frame that appears one second in, still and moving phases. Three nodes run on it
at once: one with the default parameters, one given '/map' and '/base_link', and one
given a robot frame that never exists. Each node's stdout is captured.
"""
import os
import tempfile
import time
import unittest

import rospy
import rostest
from nav_msgs.msg import Path
from visualization_msgs.msg import Marker

import trajectory_harness as harness
from bagfixtures_trajectory import ChainScenario

TOLERANCE = 1e-9
PLAYS = 2


class TestTrajectoryOnChainBag(unittest.TestCase):
    """The node's output and trajectory on a bag played twice, checked against tf2."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('trajectory_chain_test')
        cls.scenario = ChainScenario()
        cls.reference = cls.scenario.reference()
        cls.workdir = tempfile.TemporaryDirectory(prefix='lab3_trajectory_')
        bag_path = os.path.join(cls.workdir.name, 'chain.bag')
        cls.scenario.write(bag_path)
        cls.markers = harness.Recorder('robot_positions', Marker)
        cls.paths = harness.Recorder('robot_path', Path)
        cls.slash_markers = harness.Recorder('slash/robot_positions', Marker)
        cls.ghost_markers = harness.Recorder('ghost/robot_positions', Marker)
        cls.nodes = {
            'default': harness.start_trajectory_node('trajectory_default'),
            'slash': harness.start_trajectory_node(
                'trajectory_slash', {'fixed_frame_id': '/map', 'robot_frame_id': '/base_link'},
                {'robot_positions': 'slash/robot_positions', 'robot_path': 'slash/robot_path'}),
            'ghost': harness.start_trajectory_node(
                'trajectory_ghost', {'robot_frame_id': 'ghost_link'},
                {'robot_positions': 'ghost/robot_positions', 'robot_path': 'ghost/robot_path'}),
        }
        try:
            node_names = ['/trajectory_default', '/trajectory_slash', '/trajectory_ghost']
            recorders = (cls.markers, cls.paths, cls.slash_markers, cls.ghost_markers)
            cls.ready = harness.wait_until(
                lambda: harness.subscribed('/tf', node_names)
                and all(recorder.connected() for recorder in recorders), 40.0)
            if cls.ready:
                for _ in range(PLAYS):
                    harness.play_bag(bag_path)
                    time.sleep(1.0)  # the clock stands still; the last messages arrive
            cls.alive_at_end = {name: node.alive() for name, node in cls.nodes.items()}
        finally:
            for node in cls.nodes.values():
                node.stop()

    def setUp(self):
        self.assertTrue(self.ready, 'the nodes did not come up:\n' + '\n'.join(
            node.describe() for node in self.nodes.values()))

    def assert_close(self, actual, expected, what):
        for a, e in zip(actual, expected):
            self.assertAlmostEqual(a, e, delta=TOLERANCE, msg='%s: %r != %r'
                                   % (what, actual, expected))

    def reference_position(self, stamp):
        return harness.xyz(self.reference.lookup_transform(
            'map', 'base_link', stamp).transform.translation)

    def runs(self, recorder):
        return harness.split_at_restarts(recorder.messages())

    def test_printed_output(self):
        expected = {'default': ('map', 'base_link'), 'slash': ('/map', '/base_link'),
                    'ghost': ('map', 'ghost_link')}
        for name, frames in expected.items():
            lines = self.nodes[name].stdout()
            self.assertEqual(harness.node_output_problems(
                lines, harness.startup_lines(*frames)), [], self.nodes[name].describe())

    def test_nodes_keep_running(self):
        self.assertEqual(self.alive_at_end, {'default': True, 'slash': True, 'ghost': True})

    def test_late_robot_frame_gives_tf_exceptions_then_a_trajectory(self):
        lines = self.nodes['default'].stdout()
        tf_lines = [line for line in lines if line.startswith(harness.TF_EXCEPTION_PREFIX)]
        # The first second of each play has no robot frame: about 30 lookups fail.
        self.assertGreaterEqual(len(tf_lines), 10 * PLAYS, self.nodes['default'].describe())
        self.assertTrue(self.markers.messages())

    def test_unknown_frame_prints_tf_exceptions_and_publishes_nothing(self):
        lines = self.nodes['ghost'].stdout()
        tf_lines = [line for line in lines if line.startswith(harness.TF_EXCEPTION_PREFIX)]
        duration = PLAYS * self.scenario.DURATION
        self.assertGreater(len(tf_lines), 0.5 * 30 * duration, self.nodes['ghost'].describe())
        naming_frame = [line for line in tf_lines if 'ghost_link' in line]
        self.assertGreater(len(naming_frame), 0.9 * len(tf_lines))
        self.assertEqual(self.ghost_markers.messages(), [])

    def test_marker_form(self):
        markers = self.markers.messages() + self.slash_markers.messages()
        self.assertGreater(len(markers), 100)
        for marker in markers:
            self.assertEqual(marker.type, harness.LINE_STRIP)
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
                    self.assert_close(harness.xyz(marker.points[-1]),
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
        lines = self.nodes['default'].stdout()
        self.assertEqual(lines.count(harness.JUMP_LINE), PLAYS - 1)

    def test_no_point_while_still_and_30_per_second_while_moving(self):
        scenario = self.scenario
        for run in self.runs(self.markers):
            # One message per appended point, so the message stamps are the point stamps.
            self.assertEqual(len(run[-1].points), len(run))
            stamps = [marker.header.stamp for marker in run]
            points = [harness.xyz(point) for point in run[-1].points]
            for before, after in zip(points, points[1:]):
                self.assertNotEqual(before, after)
            still_start = [s for s in stamps if s <= scenario.at(scenario.MOVE_START)]
            still_end = [s for s in stamps if s >= scenario.at(scenario.MOVE_END)]
            moving = [s for s in stamps if scenario.at(scenario.MOVE_START) < s
                      < scenario.at(scenario.MOVE_END)]
            self.assertEqual(len(still_start), 1)
            self.assertLessEqual(len(still_end), 1)
            rate = len(moving) / (scenario.MOVE_END - scenario.MOVE_START)
            print('points per second of motion: %.1f' % rate)
            self.assertGreaterEqual(rate, 24.0)
            self.assertLessEqual(rate, 31.0)
            self.assert_close(points[-1], self.reference_position(
                scenario.at(scenario.DURATION)), 'final position')

    def test_path_is_the_same_trajectory(self):
        marker_runs = self.runs(self.markers)
        path_runs = harness.split_at_restarts(self.paths.messages(), 'poses')
        self.assertEqual(len(path_runs), len(marker_runs))
        for marker_run, path_run in zip(marker_runs, path_runs):
            path = path_run[-1]
            self.assertEqual(path.header.frame_id, 'map')
            self.assertEqual([harness.xyz(pose.pose.position) for pose in path.poses],
                             [harness.xyz(point) for point in marker_run[-1].points])
            for pose in path.poses:
                self.assertEqual(pose.header.frame_id, 'map')
                expected = self.reference.lookup_transform('map', 'base_link',
                                                           pose.header.stamp).transform
                self.assert_close(harness.xyz(pose.pose.position),
                                  harness.xyz(expected.translation), 'path position')
                self.assert_close(
                    (pose.pose.orientation.x, pose.pose.orientation.y,
                     pose.pose.orientation.z, pose.pose.orientation.w),
                    (expected.rotation.x, expected.rotation.y, expected.rotation.z,
                     expected.rotation.w), 'path orientation')


if __name__ == '__main__':
    rostest.rosrun('lab3_0036465831', 'trajectory_chain', TestTrajectoryOnChainBag)
