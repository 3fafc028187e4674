#!/usr/bin/env python3
"""rostest: trajectory_visualization.py on a recorded bag, played twice.

Private parameters:
    ~bag: path of the bag, or
    ~real_bag: a file name in <repo>/../shared/data/real (the suite skips if it is absent);
    ~fixed_frame_id, ~robot_frame_id: given to the node as they are;
    ~chain_robot_frame_id (optional): a second node traces this frame;
    ~start, ~duration: the played window (rosbag play -s, -u) of the first play;
    ~second_duration: the window of the second play (same start).

The reference is tf2 itself: a Buffer filled offline with the bag's transforms. Still and
moving spans come from that reference, sampled at the stamps of the robot's tf chain.
"""
import os
import time
import unittest

import rospy
import rostest
from visualization_msgs.msg import Marker

import trajectory_harness as harness
from bagfixtures_trajectory import read_tf, reference_buffer
from lab3_0036465831.ros_io.frames import normalize_frame_id

TOLERANCE = 1e-9
REAL_DATA = os.path.join(os.path.dirname(os.path.realpath(__file__)), os.pardir, os.pardir,
                         'shared', 'data', 'real')


def chain_of(frame, tf_messages):
    """Return the frame and its ancestors, from the parents named in the /tf messages."""
    parents = {}
    for _, transforms in tf_messages:
        for transform in transforms:
            parents[normalize_frame_id(transform.child_frame_id)] = \
                normalize_frame_id(transform.header.frame_id)
    chain = [frame]
    while chain[-1] in parents and parents[chain[-1]] not in chain:
        chain.append(parents[chain[-1]])
    return chain


class TestTrajectoryOnRecordedBag(unittest.TestCase):
    """The node on a recorded bag: output, trajectory against tf2, still and moving spans."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('trajectory_bag_test')
        bag_path = rospy.get_param('~bag', '')
        real_bag = rospy.get_param('~real_bag', '')
        if real_bag:
            bag_path = os.path.normpath(os.path.join(REAL_DATA, real_bag))
            if not os.path.isfile(bag_path):
                raise unittest.SkipTest('real recording %s is absent (only the project '
                                        'machine has ../shared/data/real)' % bag_path)
        cls.fixed_frame_id = rospy.get_param('~fixed_frame_id')
        cls.robot_frame_id = rospy.get_param('~robot_frame_id')
        cls.chain_robot_frame_id = rospy.get_param('~chain_robot_frame_id', '')
        start = float(rospy.get_param('~start', 0.0))
        duration = float(rospy.get_param('~duration'))
        second_duration = float(rospy.get_param('~second_duration', duration))

        with harness.open_bag_times(bag_path) as (bag_start, _):
            cls.window_start = bag_start + rospy.Duration(start)
        tf_messages, static_transforms = read_tf(
            bag_path, end_time=cls.window_start + rospy.Duration(duration + 1.0))
        cls.reference = reference_buffer(tf_messages, static_transforms)
        cls.fixed = normalize_frame_id(cls.fixed_frame_id)
        cls.robot = normalize_frame_id(cls.robot_frame_id)
        chain = chain_of(cls.robot, tf_messages)
        cls.samples = sorted({transform.header.stamp for when, transforms in tf_messages
                              for transform in transforms
                              if normalize_frame_id(transform.child_frame_id) in chain
                              and when >= cls.window_start})

        cls.markers = harness.Recorder('robot_positions', Marker)
        cls.chain_markers = harness.Recorder('chain/robot_positions', Marker)
        cls.nodes = {'robot': harness.start_trajectory_node(
            'trajectory_robot', {'fixed_frame_id': cls.fixed_frame_id,
                                 'robot_frame_id': cls.robot_frame_id})}
        recorders = [cls.markers]
        if cls.chain_robot_frame_id:
            cls.nodes['chain'] = harness.start_trajectory_node(
                'trajectory_chain', {'fixed_frame_id': cls.fixed_frame_id,
                                     'robot_frame_id': cls.chain_robot_frame_id},
                {'robot_positions': 'chain/robot_positions', 'robot_path': 'chain/robot_path'})
            recorders.append(cls.chain_markers)
        try:
            names = ['/' + name for name in ('trajectory_robot', 'trajectory_chain')
                     if name[len('trajectory_'):] in cls.nodes]
            cls.ready = harness.wait_until(
                lambda: harness.subscribed('/tf', names)
                and all(recorder.connected() for recorder in recorders), 40.0)
            if cls.ready:
                for window in (duration, second_duration):
                    harness.play_bag(bag_path, '--start=%f' % start, '--duration=%f' % window)
                    time.sleep(1.0)
            cls.alive_at_end = {name: node.alive() for name, node in cls.nodes.items()}
        finally:
            for node in cls.nodes.values():
                node.stop()

    def setUp(self):
        self.assertTrue(self.ready, 'the nodes did not come up:\n' + '\n'.join(
            node.describe() for node in self.nodes.values()))

    def reference_position(self, stamp, robot=None):
        return harness.xyz(self.reference.lookup_transform(
            self.fixed, robot or self.robot, stamp).transform.translation)

    def spans(self):
        """Return (still, moving) spans of the reference, as lists of (first, last) stamps."""
        positions = [self.reference_position(stamp) for stamp in self.samples]
        still, moving = [], []
        for index in range(1, len(self.samples)):
            spans = still if positions[index] == positions[index - 1] else moving
            if spans and spans[-1][1] == self.samples[index - 1]:
                spans[-1][1] = self.samples[index]
            else:
                spans.append([self.samples[index], self.samples[index]])
        return still, moving

    def test_printed_output_and_keeps_running(self):
        node = self.nodes['robot']
        self.assertEqual(harness.node_output_problems(node.stdout(), harness.startup_lines(
            self.fixed_frame_id, self.robot_frame_id)), [], node.describe())
        self.assertEqual(node.stdout().count(harness.JUMP_LINE), 1, node.describe())
        self.assertTrue(all(self.alive_at_end.values()), self.alive_at_end)

    def test_line_strip_in_fixed_frame_equal_to_tf2(self):
        recorders = [(self.markers, self.robot)]
        if self.chain_robot_frame_id:
            recorders.append((self.chain_markers, normalize_frame_id(self.chain_robot_frame_id)))
        for recorder, robot in recorders:
            runs = harness.split_at_restarts(recorder.messages())
            self.assertEqual(len(runs), 2)
            for run in runs:
                self.assertGreater(len(run), 30)
                self.assertEqual(len(run[0].points), 1)
                self.assertLess(run[0].header.stamp, self.window_start + rospy.Duration(0.5))
                for marker in run:
                    self.assertEqual(marker.type, harness.LINE_STRIP)
                    self.assertEqual(marker.header.frame_id, self.fixed)
                    self.assertEqual(marker.color.a, 1.0)
                    expected = self.reference_position(marker.header.stamp, robot)
                    for actual, wanted in zip(harness.xyz(marker.points[-1]), expected):
                        self.assertAlmostEqual(actual, wanted, delta=TOLERANCE)

    def test_no_point_while_still_about_30_per_second_while_moving(self):
        still, moving = self.spans()
        run = harness.split_at_restarts(self.markers.messages())[0]
        self.assertEqual(len(run[-1].points), len(run))  # one message per point
        stamps = [marker.header.stamp for marker in run]
        end = stamps[-1]
        for first, last in still:
            if first <= end:
                inside = [s for s in stamps if first <= s <= last]
                self.assertLessEqual(len(inside), 1, 'points while still %s..%s: %s'
                                     % (first.to_sec(), last.to_sec(), inside))
        seconds = sum(min(last, end).to_sec() - first.to_sec()
                      for first, last in moving if first <= end)
        count = sum(len([s for s in stamps if first <= s <= last]) for first, last in moving)
        self.assertGreater(seconds, 2.0, 'the window holds too little motion')
        rate = count / seconds
        print('points per second of motion: %.1f (%d in %.2f s)' % (rate, count, seconds))
        self.assertGreaterEqual(rate, 24.0)
        self.assertLessEqual(rate, 31.5)


if __name__ == '__main__':
    rostest.rosrun('lab3_0036465831', 'trajectory_bag', TestTrajectoryOnRecordedBag)
