#!/usr/bin/env python3
"""rostest: Ctrl-C while the nodes publish prints no traceback.

rospy closes a node's topics before it marks the node as shut down; a callback publishing
in between gets 'topic was closed during publish()' (or 'publish() to a closed topic'),
which rospy prints as a 'bad callback' traceback (a timer's thread dies with one). The
nodes must end quietly however the interrupt falls:
- both Task 2-4 nodes on a looping bag, accumulating every scan (a map marker per scan),
  interrupted with SIGINT once their markers flow, several times over;
- launch/stage.launch (simulator, autopilot, both nodes) interrupted like Ctrl-C in its
  terminal, every node's output on roslaunch's screen.
"""
import os
import tempfile
import unittest

import rospy
import rostest
from visualization_msgs.msg import Marker

from lab3_testing import bags, graph, scenarios, stage_world
from lab3_testing.collectors import RawCollector
from lab3_testing.paths import PACKAGE
from lab3_testing.processes import TRACEBACK, NodeUnderTest, roslaunch
from lab3_testing.waiting import wait_for

TRIALS = 4
NOISE = (TRACEBACK, 'bad callback', 'Exception in thread', 'ROSException')


def noise(text):
    """Return the lines of ``text`` that show a traceback or an error report."""
    return [line for line in text.splitlines() if any(word in line for word in NOISE)]


class TestQuietShutdown(unittest.TestCase):
    """SIGINT while publishing."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('quiet_shutdown_test')
        cls.workdir = tempfile.TemporaryDirectory(prefix='lab3_quiet_')
        cls.bag_path = os.path.join(cls.workdir.name, 'chain.bag')
        scenarios.chain_bag(cls.bag_path, duration=3.0)
        cls.points = RawCollector('/points', Marker)
        cls.trajectory = RawCollector('/robot_positions', Marker)

    @classmethod
    def tearDownClass(cls):
        cls.workdir.cleanup()

    def wait_for_markers(self, points, positions):
        first_points, first_positions = self.points.count(), self.trajectory.count()
        wait_for(lambda: self.points.count() >= first_points + points
                 and self.trajectory.count() >= first_positions + positions,
                 'the nodes to publish')

    def test_nodes_interrupted_while_publishing(self):
        player = bags.player(self.bag_path, '--loop', '--rate=3')
        try:
            for trial in range(TRIALS):
                nodes = [NodeUnderTest('laserscan_to_points.py', 'quiet_points_%d' % trial,
                                       params={'accumulate_points': True,
                                               'accumulate_every_n': 1},
                                       remaps={'scan': '/scan_front'}),
                         NodeUnderTest('trajectory_visualization.py',
                                       'quiet_trajectory_%d' % trial)]
                graph.wait_for_subscriptions([node.name for node in nodes], ['/tf'])
                self.wait_for_markers(20, 10)
                for node in nodes:
                    node.interrupt()
                for node in nodes:
                    status = node.stop()
                    self.assertEqual(noise(node.stderr_text()), [], node.describe(40))
                    self.assertEqual(noise(node.stdout_text()), [], node.describe(40))
                    self.assertEqual(status, 0, node.describe())
        finally:
            player.stop()

    def test_stage_launch_interrupted(self):
        world = stage_world.write_test_world(self.workdir.name)
        for _ in range(2):
            launch = roslaunch('stage.launch', '--screen', 'world:=%s' % world, 'speedup:=5',
                               'duration:=600')
            try:
                self.wait_for_markers(20, 10)
            finally:
                launch.stop()
            output = launch.stdout_text() + launch.stderr_text()
            self.assertEqual(noise(output), [], launch.describe(60))


if __name__ == '__main__':
    rostest.rosrun(PACKAGE, 'quiet_shutdown', TestQuietShutdown)
