#!/usr/bin/env python3
"""rostest: scripts/stage_sim.py speaks stage_ros's interface, in a world this test writes.

The simulator runs at speed-up 5 on a 6 m x 4 m room (test/lab3_testing/stage_world.py). Checked:
topics and types, the node's name /stageros, frames and the tf chain (three /tf messages a
step, no /tf_static), the LaserScan and Odometry field conventions, sim time at the set
speed-up, scan ranges against ray casting on the room's wall segments, odometry in Stage's
world frame one step behind the ground truth, a cmd_vel moving the robot by forward Euler
steps, the 0.2 s watchdog stopping it, and reset_positions back to the world pose.
"""
import math
import os
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import numpy as np
import rosgraph
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from std_srvs.srv import Empty
from tf2_msgs.msg import TFMessage

from lab3_0036465831.geometry import Pose2D, compose
from lab3_0036465831.standins.fer.raycast import cast_scans
from lab3_0036465831.standins.stage.sim import StageSimulation
from lab3_0036465831.standins.stage.world import load_world

from lab3_testing import stage_world as stage_testworld
from lab3_testing.processes import interrupt_then_kill

PACKAGE = 'lab3_0036465831'
SIMULATOR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                         'scripts', 'stage_sim.py')
SPEEDUP = 5.0
COMMAND = (0.3, 0.4)


def yaw_of(orientation):
    return 2.0 * math.atan2(orientation.z, orientation.w)


def wait_until(condition, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.02)
    return condition()


class Recorder:
    """Keep every message of a topic with the wall time it arrived."""

    def __init__(self, topic, message_type):
        self.lock = threading.Lock()
        self.items = []
        self.subscriber = rospy.Subscriber(topic, message_type, self.callback, queue_size=1000)

    def callback(self, msg):
        with self.lock:
            self.items.append((time.monotonic(), msg))

    def messages(self):
        with self.lock:
            return [msg for _, msg in self.items]

    def timed(self):
        with self.lock:
            return list(self.items)


class TestStageInterface(unittest.TestCase):
    """One simulator run; each test reads a part of what it published."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('stage_interface_test')
        cls.workdir = tempfile.TemporaryDirectory(prefix='lab3_stage_')
        cls.world_path = stage_testworld.write_test_world(cls.workdir.name)
        cls.recorders = {
            'scan': Recorder('base_scan', LaserScan), 'odom': Recorder('odom', Odometry),
            'truth': Recorder('base_pose_ground_truth', Odometry),
            'clock': Recorder('/clock', Clock), 'tf': Recorder('/tf', TFMessage)}
        cls.tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(600))
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)
        cls.cmd_publisher = rospy.Publisher('cmd_vel', Twist, queue_size=10)
        # The script of this checkout, run by path (rosrun asks when it finds several).
        cls.sim = subprocess.Popen(
            [sys.executable, SIMULATOR, '_world:=%s' % cls.world_path,
             '_speedup:=%g' % SPEEDUP], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        cls.started = wait_until(lambda: len(cls.recorders['odom'].messages()) >= 10, 30.0)
        # Drive: one command per clock tick, for 3 s of sim time, then nothing.
        cls.commanding = True
        cls.command_stamps = []
        # Every tick answered (no queue drop): the watchdog must not stop the drive.
        cls.clock_driver = rospy.Subscriber('/clock', Clock, cls.drive, queue_size=None)
        wait_until(lambda: len(cls.command_stamps) >= 30, 60.0)
        cls.commanding = False
        # The watchdog's span (0.2 s of sim time) and more, by the odometry's stamps.
        wait_until(lambda: cls.recorders['odom'].messages()[-1].header.stamp
                   > cls.command_stamps[-1] + rospy.Duration(1.5), 60.0)
        rospy.wait_for_service('reset_positions', 10.0)
        cls.reset_stamp = cls.recorders['odom'].messages()[-1].header.stamp
        rospy.ServiceProxy('reset_positions', Empty)()
        wait_until(lambda: len([msg for msg in cls.recorders['odom'].messages()
                                if msg.header.stamp > cls.reset_stamp]) >= 3, 60.0)
        cls.master_topics = dict(rosgraph.Master('/stage_interface_test').getTopicTypes())
        cls.publications = rosgraph.Master('/stage_interface_test').getSystemState()[0]
        cls.use_sim_time = rospy.get_param('/use_sim_time', None)
        cls.stage = StageSimulation(load_world(cls.world_path))

    @classmethod
    def drive(cls, msg):
        if cls.commanding:
            twist = Twist()
            twist.linear.x, twist.angular.z = COMMAND
            cls.cmd_publisher.publish(twist)
            cls.command_stamps.append(msg.clock)

    @classmethod
    def tearDownClass(cls):
        interrupt_then_kill(cls.sim)
        cls.workdir.cleanup()

    def test_topics_types_and_use_sim_time(self):
        self.assertTrue(self.started, 'the simulator published no odometry')
        expected = {'/base_scan': 'sensor_msgs/LaserScan', '/odom': 'nav_msgs/Odometry',
                    '/base_pose_ground_truth': 'nav_msgs/Odometry',
                    '/clock': 'rosgraph_msgs/Clock', '/tf': 'tf2_msgs/TFMessage'}
        for topic, message_type in expected.items():
            self.assertEqual(self.master_topics.get(topic), message_type, topic)
        published = {topic for topic, nodes in self.publications if '/stageros' in nodes}
        self.assertEqual(published, set(expected) | {'/rosout'})
        self.assertIs(self.use_sim_time, True)

    def test_tf_is_three_messages_a_step_with_the_step_stamp(self):
        messages = self.recorders['tf'].messages()
        self.assertGreater(len(messages), 30)
        by_stamp = {}
        for message in messages:
            self.assertEqual(len(message.transforms), 1)
            transform = message.transforms[0]
            by_stamp.setdefault(transform.header.stamp, set()).add(
                (transform.header.frame_id, transform.child_frame_id))
        chain = {('odom', 'base_footprint'), ('base_footprint', 'base_link'),
                 ('base_link', 'base_laser_link')}
        stamps = sorted(by_stamp)[1:-1]  # the first and last step may be cut
        for stamp in stamps:
            self.assertEqual(by_stamp[stamp], chain, stamp)
        mount = self.tf_buffer.lookup_transform('base_link', 'base_laser_link', rospy.Time())
        translation = mount.transform.translation
        self.assertAlmostEqual(translation.x, stage_testworld.LASER_POSE[0])
        self.assertAlmostEqual(translation.y, stage_testworld.LASER_POSE[1])
        self.assertAlmostEqual(translation.z, stage_testworld.ROBOT_HEIGHT)
        identity = self.tf_buffer.lookup_transform('base_footprint', 'base_link', rospy.Time())
        self.assertEqual(identity.transform.rotation.w, 1.0)

    def test_odometry_fields_and_tf_agree(self):
        for odom in self.recorders['odom'].messages()[5:]:
            self.assertEqual(odom.header.frame_id, 'odom')
            self.assertEqual(odom.child_frame_id, '')
        for truth in self.recorders['truth'].messages():
            self.assertEqual(truth.header.frame_id, 'odom')
            self.assertEqual(truth.child_frame_id, '')
        odom = self.recorders['odom'].messages()[20]
        transform = self.tf_buffer.lookup_transform('odom', 'base_footprint',
                                                    odom.header.stamp)
        self.assertAlmostEqual(transform.transform.translation.x, odom.pose.pose.position.x)
        self.assertAlmostEqual(transform.transform.translation.y, odom.pose.pose.position.y)
        self.assertAlmostEqual(yaw_of(transform.transform.rotation),
                               yaw_of(odom.pose.pose.orientation))

    def test_sim_time_steps_of_100_ms_at_the_speedup(self):
        timed = self.recorders['clock'].timed()
        clocks = [msg.clock.to_sec() for _, msg in timed]
        steps = np.diff(clocks)
        self.assertTrue(np.allclose(steps, 0.1, atol=1e-9), steps[:10])
        # Never faster than asked; a busy machine only makes it slower (a late step
        # restarts the timer's schedule), so no lower bound on the wall clock. Arrival
        # times carry delivery delays (never negative, long on a busy machine, the first
        # messages' too): the rate is taken between the least delayed clock of the first
        # third and that of the last third of the run (the least arrival - clock / SPEEDUP).
        arrivals = np.array([arrival for arrival, _ in timed])
        offsets = arrivals - np.array(clocks) / SPEEDUP
        third = len(offsets) // 3
        self.assertGreater(third, 5, 'too few clock messages')
        first = int(np.argmin(offsets[:third]))
        last = len(offsets) - third + int(np.argmin(offsets[-third:]))
        rate = (clocks[last] - clocks[first]) / (arrivals[last] - arrivals[first])
        print('sim time rate %.2f x wall (speedup %g; first to last arrival: %.2f x)'
              % (rate, SPEEDUP, (clocks[-1] - clocks[0]) / (arrivals[-1] - arrivals[0])))
        self.assertLess(rate, 1.1 * SPEEDUP)

    def test_scan_fields_and_ranges_equal_ray_casting(self):
        scans = {scan.header.stamp: scan for scan in self.recorders['scan'].messages()}
        odoms = {odom.header.stamp: odom for odom in self.recorders['odom'].messages()}
        truths = self.recorders['truth'].messages()
        compared = 0
        for truth in truths[::7]:
            scan = scans.get(truth.header.stamp)
            if scan is None:
                continue
            self.assertEqual(scan.header.frame_id, 'base_laser_link')
            self.assertEqual((scan.time_increment, scan.scan_time, scan.range_min), (0, 0, 0))
            self.assertAlmostEqual(scan.range_max, 8.0)
            self.assertAlmostEqual(scan.angle_min, -math.radians(135.0), places=6)
            self.assertAlmostEqual(scan.angle_increment, math.radians(1.0), places=6)
            self.assertEqual(len(scan.ranges), 271)
            self.assertEqual(len(scan.intensities), 271)
            # A scan is taken before the step's move: at the pose one step before.
            odom = odoms.get(truth.header.stamp)
            if odom is None:
                continue
            robot = Pose2D(odom.pose.pose.position.x, odom.pose.pose.position.y,
                           yaw_of(odom.pose.pose.orientation))
            laser = compose(robot, Pose2D(*stage_testworld.LASER_POSE[:2], 0.0))
            expected, _ = cast_scans(np.array([[laser.x, laser.y]]), np.array([laser.yaw]),
                                     scan.angle_min, scan.angle_increment, len(scan.ranges),
                                     stage_testworld.wall_segments())
            error = np.abs(np.array(scan.ranges) - np.minimum(expected[0], scan.range_max))
            # Stage's walk stops in the cell of the face, about a cell (here 0.05 m) off,
            # more at a slant: near the faces, and the ranges Stage's walk gives.
            self.assertGreaterEqual(np.mean(error <= 2 * stage_testworld.PIXEL), 0.75)
            stage, _ = self.stage.scan(robot)
            self.assertGreaterEqual(np.mean(np.array(scan.ranges, dtype=np.float32) == stage),
                                    0.97)
            # No return is exactly range_max with intensity 0, a hit 1.0. Even in this
            # closed room some beams see nothing: Stage jumps over empty regions, and a
            # jump that lands a rounding error short of a region boundary skips the next
            # region, walls and all (the library's walk, compared below, does the same).
            ranges, intensities = np.array(scan.ranges), np.array(scan.intensities)
            self.assertTrue(np.all((intensities == 0.0) == (ranges == scan.range_max)))
            self.assertTrue(np.all((intensities == 1.0) | (intensities == 0.0)))
            compared += 1
        self.assertGreaterEqual(compared, 5)

    def test_odometry_is_the_world_pose_one_step_behind_the_ground_truth(self):
        odoms = {msg.header.stamp: msg for msg in self.recorders['odom'].messages()}
        truths = {msg.header.stamp: msg for msg in self.recorders['truth'].messages()}
        step = rospy.Duration(0, 100000000)
        compared = 0
        for stamp, odom in odoms.items():
            truth = truths.get(stamp - step)
            if truth is None or stamp > self.reset_stamp:
                continue
            # Stage 4.3 reports the world pose as odometry, read before the step's move.
            self.assertEqual(pose_of(odom.pose.pose)[:2], pose_of(truth.pose.pose)[:2], stamp)
            self.assertAlmostEqual(pose_of(odom.pose.pose)[2], pose_of(truth.pose.pose)[2],
                                   places=9)
            compared += 1
        self.assertGreater(compared, 30)
        first = odoms[min(odoms)].pose.pose
        self.assertAlmostEqual(first.position.x, stage_testworld.ROBOT_POSE[0], places=9)
        self.assertAlmostEqual(first.position.y, stage_testworld.ROBOT_POSE[1], places=9)

    def test_cmd_vel_moves_the_robot_by_euler_steps_and_the_watchdog_stops_it(self):
        odoms = [msg for msg in self.recorders['odom'].messages()
                 if msg.header.stamp <= self.reset_stamp]
        moving = [i for i, msg in enumerate(odoms) if msg.twist.twist.linear.x != 0.0]
        self.assertGreaterEqual(len(moving), 25)
        for i in moving[:-1]:
            if i + 1 >= len(odoms):
                continue
            # The twist at stamp t is the velocity of step t; the next odometry (read after
            # that step's move) is one forward Euler step on: position along the old yaw.
            self.assertAlmostEqual(odoms[i].twist.twist.linear.x, COMMAND[0])
            self.assertAlmostEqual(odoms[i].twist.twist.angular.z, COMMAND[1])
            x, y, yaw = pose_of(odoms[i].pose.pose)
            expected = (x + COMMAND[0] * math.cos(yaw) * 0.1,
                        y + COMMAND[0] * math.sin(yaw) * 0.1, yaw + COMMAND[1] * 0.1)
            got = pose_of(odoms[i + 1].pose.pose)
            self.assertAlmostEqual(got[0], expected[0], places=9)
            self.assertAlmostEqual(got[1], expected[1], places=9)
            self.assertAlmostEqual(math.remainder(got[2] - expected[2], 2 * math.pi), 0.0,
                                   places=9)
        # The watchdog: a command holds until 0.2 s of sim time after the clock it came
        # on, then the robot stands still with a zero twist.
        last_command = self.command_stamps[-1]
        after = [msg for msg in odoms if msg.header.stamp > last_command]
        still = [msg for msg in after
                 if (msg.header.stamp - last_command).to_sec() > 0.2 + 0.1 + 1e-6]
        self.assertGreater(len(still), 5)
        resting = still[0].pose.pose.position
        for msg in still:
            self.assertEqual(msg.twist.twist.linear.x, 0.0)
            self.assertEqual(msg.twist.twist.angular.z, 0.0)
            self.assertEqual((msg.pose.pose.position.x, msg.pose.pose.position.y),
                             (resting.x, resting.y))
        moved_after = [msg for msg in after if msg.twist.twist.linear.x != 0.0]
        self.assertLessEqual(len(moved_after), 3)

    def test_reset_positions_returns_to_the_world_pose(self):
        after = [msg for msg in self.recorders['odom'].messages()
                 if msg.header.stamp > self.reset_stamp]
        self.assertTrue(after)
        before = [msg for msg in self.recorders['odom'].messages()
                  if msg.header.stamp <= self.reset_stamp]
        start = stage_testworld.ROBOT_POSE
        self.assertGreater(abs(before[-1].pose.pose.position.x - start[0]), 0.3)
        for final in (after[-1].pose.pose, self.recorders['truth'].messages()[-1].pose.pose):
            self.assertAlmostEqual(final.position.x, start[0], places=9)
            self.assertAlmostEqual(final.position.y, start[1], places=9)
            self.assertAlmostEqual(yaw_of(final.orientation), math.radians(start[2]), places=9)


def pose_of(pose):
    return (pose.position.x, pose.position.y, yaw_of(pose.orientation))


if __name__ == '__main__':
    rostest.rosrun(PACKAGE, 'stage_interface', TestStageInterface)
