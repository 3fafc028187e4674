#!/usr/bin/env python3
"""rostest: each node stopped with SIGINT (Ctrl-C) while it publishes ends without a traceback.

On shutdown rospy runs the on_shutdown hooks, then closes every publisher, then raises its
shutdown flag. A publish in between raises "publish() to a closed topic", which rospy
prints with a traceback (a scan callback) or which kills the trajectory node's timer thread
with one. The window is a few milliseconds, so a node stopped by hand hits it now and then
(3 of 40 stops of the scan nodes, measured). Here the nodes under test run with a
sitecustomize that widens it: every publish first waits 0.3 s (so one is under way when
the signal comes) and closing the publishers is followed by 1.5 s before the flag. Each
node must then exit with status 0 and write no traceback.
"""
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import rospy
import rostest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import laserscan_testing as lt  # noqa: E402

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

NODES = {
    'task4': ('laserscan_to_points.py', ['scan:=/scan_front'], '/points'),
    'task4_map': ('laserscan_to_points.py', ['scan:=/scan_front', '_accumulate_points:=true',
                                             '_accumulate_every_n:=1', '_publish_cloud:=true',
                                             '_grid_resolution:=0.1'], '/points'),
    'task3': ('laserscan_to_points_task3.py', ['scan:=/scan_front'], '/points'),
    'trajectory': ('trajectory_visualization.py', [], '/robot_positions'),
}


class TestQuietShutdown(unittest.TestCase):
    """SIGINT during a publish: exit 0, no traceback."""

    @classmethod
    def setUpClass(cls):
        cls.directory = tempfile.mkdtemp(prefix='review_shutdown_')
        cls.bag_path = os.path.join(cls.directory, 'chain.bag')
        lt.chain_bag(cls.bag_path, duration=30.0)
        site = os.path.join(cls.directory, 'site')
        os.makedirs(site)
        with open(os.path.join(site, 'sitecustomize.py'), 'w') as stream:
            stream.write(WIDEN_THE_WINDOW)
        # The nodes under test inherit this environment (not this process: it has started).
        os.environ['PYTHONPATH'] = site + os.pathsep + os.environ.get('PYTHONPATH', '')

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.directory, ignore_errors=True)

    def _stop_while_publishing(self, name):
        script, args, topic = NODES[name]
        collector = lt.MarkerCollector(topic)
        node = lt.NodeUnderTest(script, 'shutdown_' + name, args)
        player = None
        try:
            lt.wait_for(lambda: lt.subscribed(node.name, ['/tf'] if name == 'trajectory'
                                              else ['/scan_front']), 30, 'the subscriptions')
            player = subprocess.Popen(['rosbag', 'play', '--clock', '--quiet', self.bag_path],
                                      stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
            # Publishing without pause now: each publish waits 0.3 s, scans keep coming.
            lt.wait_for(lambda: len(collector.markers()) >= 3, 60, 'three markers')
            node.stop()
        finally:
            node.stop()
            collector.subscriber.unregister()
            if player is not None and player.poll() is None:
                player.terminate()
                player.wait()
        stderr = node.stderr_text()
        self.assertEqual(node.process.returncode, 0, stderr[-3000:])
        self.assertNotIn('Traceback', stderr)
        self.assertNotIn('closed topic', stderr)

    def test_scan_node_stopped_while_publishing(self):
        self._stop_while_publishing('task4')

    def test_scan_node_with_map_cloud_and_grid_stopped_while_publishing(self):
        self._stop_while_publishing('task4_map')

    def test_task3_node_stopped_while_publishing(self):
        self._stop_while_publishing('task3')

    def test_trajectory_node_stopped_while_publishing(self):
        self._stop_while_publishing('trajectory')


if __name__ == '__main__':
    rospy.init_node('review_shutdown_test')
    rostest.rosrun(lt.PACKAGE, 'review_shutdown', TestQuietShutdown)
