#!/usr/bin/env python3
"""rostest: trajectory_visualization.py on a recorded bag, played twice.

Private parameters:
    ~bag: path of the bag, or
    ~fer_bag (bool): the FER stand-in bag of `make data` (the suite fails when it is
        missing: make test makes it first), or
    ~real_bag: a file name in <repo>/../shared/data/real (the suite skips if it is absent);
    ~fixed_frame_id, ~robot_frame_id: given to the node as they are;
    ~chain_robot_frame_id (optional): a second node traces this frame;
    ~start, ~duration: the played window (rosbag play -s, -u) of the first play;
    ~second_duration: the window of the second play (same start).

The reference is tf2 itself: a Buffer filled offline with the bag's transforms. Still and
moving spans come from that reference, sampled at the stamps of the robot's tf chain.
After each play, sim time runs on (the test publishes /clock) until the trajectory has
caught up with the last transforms played, so no fixed wait decides what was received.
"""
import unittest

import rospy
import rostest
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker

from lab3_0036465831.ros_io.frames import normalize_frame_id
from lab3_testing import bags, contract, graph, paths, references
from lab3_testing.collectors import Collector, SimClock
from lab3_testing.processes import NodeUnderTest
from lab3_testing.waiting import wait_for

TOLERANCE = 1e-9


class TestTrajectoryOnRecordedBag(unittest.TestCase):
    """The node on a recorded bag: output, trajectory against tf2, still and moving spans."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('trajectory_bag_test')
        bag_path = rospy.get_param('~bag', '')
        if rospy.get_param('~fer_bag', False):
            bag_path = paths.fer_bag()
        real_bag = rospy.get_param('~real_bag', '')
        if real_bag:
            bag_path = paths.real_data(real_bag)
            if bag_path is None:
                raise unittest.SkipTest('real recording %s is absent from %s (only the '
                                        'project machine has it)' % (real_bag, paths.REAL_DATA))
        cls.fixed_frame_id = rospy.get_param('~fixed_frame_id')
        cls.robot_frame_id = rospy.get_param('~robot_frame_id')
        cls.chain_robot_frame_id = rospy.get_param('~chain_robot_frame_id', '')
        start = float(rospy.get_param('~start', 0.0))
        duration = float(rospy.get_param('~duration'))
        second_duration = float(rospy.get_param('~second_duration', duration))

        cls.window_start = bags.bag_span(bag_path)[0] + rospy.Duration.from_sec(start)
        reference_end = cls.window_start + rospy.Duration.from_sec(duration + 1.0)
        cls.reference = references.reference_buffer(bag_path, end=reference_end)
        cls.fixed = normalize_frame_id(cls.fixed_frame_id)
        cls.robot = normalize_frame_id(cls.robot_frame_id)
        chain = references.chain_of(cls.robot, bag_path)
        cls.samples = sorted({transform.header.stamp for _, message, when
                              in bags.read_messages(bag_path, ['/tf'])
                              for transform in message.transforms
                              if normalize_frame_id(transform.child_frame_id) in chain
                              and cls.window_start <= when <= reference_end})

        robots = {'robot': cls.robot}
        chains = {'robot': chain}
        cls.recorders = {'robot': Collector('robot_positions', Marker)}
        cls.nodes = {'robot': NodeUnderTest(
            'trajectory_visualization.py', 'trajectory_robot',
            params={'fixed_frame_id': cls.fixed_frame_id,
                    'robot_frame_id': cls.robot_frame_id})}
        if cls.chain_robot_frame_id:
            robots['chain'] = normalize_frame_id(cls.chain_robot_frame_id)
            chains['chain'] = references.chain_of(robots['chain'], bag_path)
            cls.recorders['chain'] = Collector('chain/robot_positions', Marker)
            cls.nodes['chain'] = NodeUnderTest(
                'trajectory_visualization.py', 'trajectory_chain',
                params={'fixed_frame_id': cls.fixed_frame_id,
                        'robot_frame_id': cls.chain_robot_frame_id},
                remaps={'robot_positions': 'chain/robot_positions',
                        'robot_path': 'chain/robot_path'})
        # What rosbag play sent: the trajectories must end at its last transforms.
        played = Collector('/tf', TFMessage)
        clock = SimClock()
        try:
            graph.wait_for_subscriptions([node.name for node in cls.nodes.values()], ['/tf'])
            wait_for(lambda: all(r.connected() for r in cls.recorders.values()),
                     'the nodes to publish robot_positions')
            for play, window in enumerate((duration, second_duration)):
                played.clear()
                bags.play(bag_path, '--start=%f' % start, '--duration=%f' % window)

                def caught_up(play=play):
                    for name, recorder in cls.recorders.items():
                        runs = contract.split_at_restarts(recorder.messages())
                        end = references.latest_common_time(played.messages(), chains[name])
                        if len(runs) != play + 1 or end is None:
                            return False
                        final = references.position(cls.reference, cls.fixed, robots[name], end)
                        if any(abs(a - b) > TOLERANCE for a, b in zip(
                                references.xyz(runs[-1][-1].points[-1]), final)):
                            return False
                    return True
                # Sim time runs on from the end of the window (never back), so the
                # nodes' timers tick on the last transforms played.
                clock.run_until(caught_up, 'the trajectories of play %d to reach the last '
                                'transforms played' % (play + 1),
                                start=cls.window_start + rospy.Duration.from_sec(window + 0.1))
            cls.alive_at_end = {name: node.alive() for name, node in cls.nodes.items()}
        finally:
            for node in cls.nodes.values():
                node.stop()

    def reference_position(self, stamp, robot=None):
        return references.position(self.reference, self.fixed, robot or self.robot, stamp)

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
        startup = contract.trajectory_startup_lines(self.fixed_frame_id, self.robot_frame_id)
        self.assertEqual(contract.output_problems(node.stdout_lines(), startup,
                                                  allowed=(contract.TRAJECTORY_RESTART,)),
                         [], node.describe())
        self.assertEqual(node.stdout_lines().count(contract.TRAJECTORY_RESTART), 1,
                         node.describe())
        self.assertTrue(all(self.alive_at_end.values()), self.alive_at_end)

    def test_line_strip_in_fixed_frame_equal_to_tf2(self):
        for name, recorder in self.recorders.items():
            robot = self.robot if name == 'robot' else normalize_frame_id(
                self.chain_robot_frame_id)
            runs = contract.split_at_restarts(recorder.messages())
            self.assertEqual(len(runs), 2)
            for run in runs:
                self.assertGreater(len(run), 30)
                self.assertEqual(len(run[0].points), 1)
                self.assertLess(run[0].header.stamp, self.window_start + rospy.Duration(0.5))
                for marker in run:
                    self.assertEqual(marker.type, Marker.LINE_STRIP)
                    self.assertEqual(marker.header.frame_id, self.fixed)
                    self.assertEqual(marker.color.a, 1.0)
                    expected = self.reference_position(marker.header.stamp, robot)
                    for actual, wanted in zip(references.xyz(marker.points[-1]), expected):
                        self.assertAlmostEqual(actual, wanted, delta=TOLERANCE)

    def test_no_point_while_still_one_per_timer_tick_while_moving(self):
        still, moving = self.spans()
        run = contract.split_at_restarts(self.recorders['robot'].messages())[0]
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
        least, most = contract.timer_tick_bounds(seconds)
        print('points per second of motion: %.1f (%d in %.2f s; a 30 Hz timer: %.0f to %.0f)'
              % (count / seconds, count, seconds, least, most))
        self.assertGreaterEqual(count, least)
        self.assertLessEqual(count, most)


if __name__ == '__main__':
    rostest.rosrun(paths.PACKAGE, 'trajectory_bag', TestTrajectoryOnRecordedBag)
