#!/usr/bin/env python3
"""rostest: launch/stage.launch maps a world this test writes, and records the bag.

roslaunch runs stage.launch headless (``gui:=false``: unpaced, as fast as the machine
allows) with ``record:=true`` on the 6 m x 4 m room of
test/lab3_testing/stage_world.py: the simulator, the autopilot, trajectory_visualization.py (fixed
frame odom) and laserscan_to_points.py (scan:=base_scan, accumulating every scan), and
``rosbag record -o <tmp>/stage_exploration /tf /base_scan``. When the autopilot is done the
run ends by itself. Checked: the trajectory and the map are in ``odom`` (Stage's world
frame: the world file's coordinates), the trajectory stays clear of the walls, the map's
points lie on the walls (the share within 5 cm is printed), and the bag holds exactly /tf
and /base_scan.
"""
import glob
import os
import signal
import subprocess
import tempfile
import threading
import time
import unittest

import numpy as np
import rosbag
import rospy
import rostest
from visualization_msgs.msg import Marker

from lab3_testing import stage_world as stage_testworld

PACKAGE = 'lab3_0036465831'
DURATION = 25.0   # sim seconds of driving
ON_WALL = 0.05    # metres
# The run's end is the autopilot's (sim time); the wall clock only bounds a hung run.
LAUNCH_DEADLINE = 240.0


class Latest:
    """Keep the latest message of a topic and how many came."""

    def __init__(self, topic, message_type):
        self.lock = threading.Lock()
        self.message = None
        self.count = 0
        self.subscriber = rospy.Subscriber(topic, message_type, self.callback, queue_size=1)

    def callback(self, msg):
        with self.lock:
            self.message = msg
            self.count += 1


class TestStageMapping(unittest.TestCase):
    """One autopilot run of stage.launch with recording."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('stage_mapping_test')
        cls.workdir = tempfile.TemporaryDirectory(prefix='lab3_stage_map_')
        # On Stage's usual 0.02 m cells (a beam stops about a cell beyond the face).
        world = stage_testworld.write_test_world(cls.workdir.name, resolution=0.02)
        cls.points = Latest('points', Marker)
        cls.trajectory = Latest('robot_positions', Marker)
        command = ['roslaunch', PACKAGE, 'stage.launch', 'world:=%s' % world,
                   'gui:=false', 'duration:=%g' % DURATION, 'record:=true',
                   'bag_prefix:=%s' % os.path.join(cls.workdir.name, 'stage_exploration')]
        cls.log_path = os.path.join(cls.workdir.name, 'roslaunch.log')
        start = time.monotonic()
        with open(cls.log_path, 'w') as log:
            launch = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT,
                                      stdin=subprocess.DEVNULL)
            try:
                cls.returncode = launch.wait(LAUNCH_DEADLINE)
            except subprocess.TimeoutExpired:
                launch.send_signal(signal.SIGINT)
                launch.wait(20.0)
                cls.returncode = None
        print('stage.launch ran %.1f s wall' % (time.monotonic() - start))
        with open(cls.log_path) as log:
            cls.log = log.read()
        cls.bags = glob.glob(os.path.join(cls.workdir.name, 'stage_exploration_*.bag'))

    @classmethod
    def tearDownClass(cls):
        cls.workdir.cleanup()

    def test_run_ends_by_itself_when_the_autopilot_is_done(self):
        self.assertIsNotNone(self.returncode, 'roslaunch did not end:\n' + self.log[-3000:])
        self.assertIn('autopilot: done after', self.log)
        self.assertNotIn('Traceback', self.log, 'shutting down must be quiet')

    def test_trajectory_is_in_odom_and_clear_of_the_walls(self):
        marker = self.trajectory.message
        self.assertIsNotNone(marker, self.log[-3000:])
        self.assertEqual(marker.header.frame_id, 'odom')
        self.assertEqual(marker.type, Marker.LINE_STRIP)
        # odom is Stage's world frame: the points are in the world file's coordinates.
        points = np.array([[p.x, p.y] for p in marker.points])
        length = np.hypot(*np.diff(points, axis=0).T).sum()
        print('trajectory: %d points, %.1f m' % (len(points), length))
        self.assertGreater(length, 5.0)
        self.assertGreater(stage_testworld.distance_to_walls(points).min(), 0.2)

    def test_map_points_lie_on_the_walls(self):
        marker = self.points.message
        self.assertIsNotNone(marker, self.log[-3000:])
        self.assertEqual(marker.header.frame_id, 'odom')
        points = np.array([[p.x, p.y] for p in marker.points])
        self.assertGreater(len(points), 5000)
        share = float(np.mean(stage_testworld.distance_to_walls(points) <= ON_WALL))
        print('map: %d points, %.2f %% within %.0f cm of a wall'
              % (len(points), 100.0 * share, ON_WALL * 100))
        self.assertGreaterEqual(share, 0.99)

    def test_bag_holds_exactly_tf_and_base_scan(self):
        self.assertEqual(len(self.bags), 1, self.log[-3000:])
        with rosbag.Bag(self.bags[0]) as bag:
            info = bag.get_type_and_topic_info()
            self.assertEqual(set(info.topics), {'/tf', '/base_scan'})
            self.assertEqual(info.topics['/tf'].msg_type, 'tf2_msgs/TFMessage')
            self.assertEqual(info.topics['/base_scan'].msg_type, 'sensor_msgs/LaserScan')
            self.assertGreater(info.topics['/base_scan'].message_count, 0.5 * DURATION * 10)
            frames = {(m.transforms[0].header.frame_id, m.transforms[0].child_frame_id)
                      for _, m, _ in bag.read_messages(topics=['/tf'])}
            self.assertEqual(frames, {('odom', 'base_footprint'), ('base_footprint', 'base_link'),
                                      ('base_link', 'base_laser_link')})


if __name__ == '__main__':
    rostest.rosrun(PACKAGE, 'stage_mapping', TestStageMapping)
