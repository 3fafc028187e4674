#!/usr/bin/env python3
"""rostest: Ctrl-C while the nodes publish prints no traceback.

rospy closes a node's topics before it marks the node as shut down; a callback publishing
in between gets 'topic was closed during publish()' (or 'publish() to a closed topic'),
which rospy prints as a 'bad callback' traceback (a timer's thread dies with one). The
nodes must end quietly however the interrupt falls:
- both Task 2-4 nodes on a looping bag, accumulating every scan (a map marker per scan),
  interrupted with SIGINT once their markers flow, several times over;
- launch/stage.launch (simulator, autopilot, both nodes) interrupted like Ctrl-C in its
  terminal, every node's output on roslaunch's screen;
- each node stopped while a publish is under way, in the window made wide: rospy runs
  the on_shutdown hooks, closes every publisher, then raises its shutdown flag; the window
  is a few milliseconds (3 of 40 hand stops of the scan nodes hit it). The nodes run with a
  sitecustomize that makes every publish wait 0.3 s first (one is under way when the
  signal comes) and puts 1.5 s between closing the publishers and the flag.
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
NOISE = (TRACEBACK, 'bad callback', 'Exception in thread', 'ROSException', 'closed topic')
WIDEN_THE_WINDOW = '''
import time
import rospy.topics
_close_all = rospy.topics._TopicManager.close_all
_publish = rospy.topics.Publisher.publish
def _close_all_then_wait(self):
    _close_all(self)
    time.sleep(1.5)
def _wait_then_publish(self, *args, **kwargs):
    time.sleep(0.3)
    return _publish(self, *args, **kwargs)
rospy.topics._TopicManager.close_all = _close_all_then_wait
rospy.topics.Publisher.publish = _wait_then_publish
'''
# name: (script, private parameters, the topic its markers come on, its input topic)
WIDE_WINDOW_NODES = {
    'task4': ('laserscan_to_points.py', {}, '/points', '/scan_front'),
    'task4_map': ('laserscan_to_points.py',
                  {'accumulate_points': True, 'accumulate_every_n': 1, 'publish_cloud': True,
                   'grid_resolution': 0.1}, '/points', '/scan_front'),
    'task3': ('laserscan_to_points_task3.py', {}, '/points', '/scan_front'),
    'trajectory': ('trajectory_visualization.py', {}, '/robot_positions', '/tf'),
}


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

        site = os.path.join(cls.workdir.name, 'site')
        os.makedirs(site)
        with open(os.path.join(site, 'sitecustomize.py'), 'w') as stream:
            stream.write(WIDEN_THE_WINDOW)
        cls.wide_window_env = dict(os.environ)
        cls.wide_window_env['PYTHONPATH'] = site + os.pathsep + os.environ.get('PYTHONPATH', '')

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

    def stop_while_publishing(self, name):
        script, params, topic, source = WIDE_WINDOW_NODES[name]
        collector = RawCollector(topic, Marker)
        node = NodeUnderTest(script, 'wide_window_' + name, params=params,
                             remaps={'scan': '/scan_front'}, env=self.wide_window_env)
        player = None
        try:
            graph.wait_for_subscriptions([node.name], [source])
            # Not every node subscribes to every topic of the bag (Task 3 needs no tf).
            player = bags.player(self.bag_path, '--loop', wait_for_subscribers=False)
            # Publishing without pause now: each publish waits 0.3 s, scans keep coming.
            wait_for(lambda: collector.count() >= 3, 'three markers from %s' % name)
            node.interrupt()
            status = node.stop()
        finally:
            node.stop()
            collector.unregister()
            if player is not None:
                player.stop()
        self.assertEqual(noise(node.stderr_text()), [], node.describe(40))
        self.assertEqual(status, 0, node.describe())

    def test_scan_node_stopped_while_publishing(self):
        self.stop_while_publishing('task4')

    def test_scan_node_with_map_cloud_and_grid_stopped_while_publishing(self):
        self.stop_while_publishing('task4_map')

    def test_task3_node_stopped_while_publishing(self):
        self.stop_while_publishing('task3')

    def test_trajectory_node_stopped_while_publishing(self):
        self.stop_while_publishing('trajectory')


if __name__ == '__main__':
    rostest.rosrun(PACKAGE, 'quiet_shutdown', TestQuietShutdown)
