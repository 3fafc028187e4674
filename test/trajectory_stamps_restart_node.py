#!/usr/bin/env python3
"""rostest: trajectory_visualization.py restarts when the stamps start over, not the clock.

The bag written here holds two runs of the robot one after the other in record time (so
`rosbag play --clock` moves /clock forward all the way), but the second run's header stamps
start over at the first run's: what a recording of a replay without --clock, or of a
simulator restarted, looks like. tf2 alone would keep the first run's newest transforms as
the latest, and the trajectory would stand at the first run's end. The node must print the
restart line once and draw the second run afresh: its last marker holds only the second
run's positions (tf2's reference), ending where that run ends. The robot frame hangs from
base_link on /tf_static, which the restart must keep.
"""
import os
import shutil
import tempfile
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker

from lab3_testing import bags, contract, graph, references
from lab3_testing.collectors import RawCollector, SimClock
from lab3_testing.paths import PACKAGE
from lab3_testing.processes import NodeUnderTest
from lab3_testing.waiting import wait_for

START = 10.0
RUN = 3.0       # s of each run
RATE = 20.0     # Hz of /tf
SECOND_Y = 2.0  # the second run is 2 m to the side of the first


def run_transforms(y):
    """The /tf messages of one run: map -> base_link moving along x at 0.5 m/s."""
    return [[bags.make_transform(START + tick / RATE, 'map', 'base_link',
                                 0.5 * tick / RATE, y, 0.0, 0.1 * tick / RATE)]
            for tick in range(int(RUN * RATE) + 1)]


class TestStampsStartOver(unittest.TestCase):
    """Two runs with the same stamps, played once with a clock that only goes forward."""

    @classmethod
    def setUpClass(cls):
        cls.directory = tempfile.mkdtemp(prefix='trajectory_stamps_')
        cls.bag_path = os.path.join(cls.directory, 'two_runs.bag')
        first, second = run_transforms(0.0), run_transforms(SECOND_Y)
        gap = RUN + 1.0  # the second run is recorded this much later than its stamps say
        records = [('/tf', TFMessage(transforms=t), t[0].header.stamp.to_sec())
                   for t in first]
        records += [('/tf', TFMessage(transforms=t), t[0].header.stamp.to_sec() + gap)
                    for t in second]
        static = [bags.make_transform(START, 'base_link', 'robot', 0.2, 0.0, 0.0, 0.0)]
        bags.write_bag(cls.bag_path, static_transforms=static, extra=records)
        cls.reference = tf2_ros.Buffer(cache_time=rospy.Duration(1e6), debug=False)
        for transforms in second:
            cls.reference.set_transform(transforms[0], 'reference')
        cls.reference.set_transform_static(static[0], 'reference')
        cls.stamps = [transforms[0].header.stamp for transforms in second]
        cls.end = cls.reference.lookup_transform('map', 'robot', rospy.Time.from_sec(START + RUN))
        cls.markers = RawCollector('/robot_positions', Marker)
        cls.node = NodeUnderTest('trajectory_visualization.py', 'stamps_restart',
                                 params={'robot_frame_id': 'robot'})
        graph.wait_for_subscriptions([cls.node.name], ['/tf', '/tf_static'])
        wait_for(cls.markers.connected, 'the node to publish')
        bags.play(cls.bag_path)
        SimClock().run_until(cls.at_the_end, 'the trajectory to reach the second run\'s end',
                             start=bags.bag_span(cls.bag_path)[1])

    @classmethod
    def at_the_end(cls):
        points = cls.markers.last_points()
        if points is None or not len(points):
            return False
        target = cls.end.transform.translation
        return np.allclose(points[-1], (target.x, target.y), rtol=0, atol=1e-9)

    @classmethod
    def tearDownClass(cls):
        cls.node.stop()
        shutil.rmtree(cls.directory, ignore_errors=True)

    def test_the_restart_line_is_printed_once(self):
        lines = self.node.stdout_lines()
        self.assertEqual(lines.count(contract.TRAJECTORY_RESTART), 1, lines)
        self.assertEqual(contract.output_problems(
            lines, contract.trajectory_startup_lines('map', 'robot')), [])

    def test_the_last_marker_is_the_second_run_only(self):
        last = self.markers.last()
        self.assertEqual(last.header.frame_id, 'map')
        xy = references.marker_xy(last)
        self.assertGreater(len(xy), 5)
        # Every point is a position of the second run (2 m to the side of the first): tf2's
        # map -> robot at one of its /tf stamps (the node looks up the latest transform).
        second = np.array([(t.transform.translation.x, t.transform.translation.y)
                           for t in (self.reference.lookup_transform('map', 'robot', stamp)
                                     for stamp in self.stamps)])
        for point in xy:
            self.assertLess(np.min(np.hypot(*(second - point).T)), 1e-9, point)
        self.assertLessEqual(last.header.stamp.to_sec(), START + RUN + 1e-6)

    def test_the_static_mount_survives_the_restart(self):
        # The robot frame is 0.2 m ahead of base_link, whose yaw grows from 0: reached only
        # through the kept /tf_static, the last point is tf2's map -> robot at the run's end.
        target = self.end.transform.translation
        np.testing.assert_allclose(references.marker_xy(self.markers.last())[-1],
                                   (target.x, target.y), rtol=0, atol=1e-9)


if __name__ == '__main__':
    rospy.init_node('trajectory_stamps_restart_test')
    rostest.rosrun(PACKAGE, 'trajectory_stamps_restart', TestStampsStartOver)
