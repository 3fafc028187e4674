#!/usr/bin/env python3
"""rostest: scripts/stage_sim.py speaks stage_ros's interface, in a world this test writes.

The simulator runs at speed-up 5 on a 6 m x 4 m room (test/lab3_testing/stage_world.py). Checked:
topics and types, the node's name /stageros, frames and the tf chain (three /tf messages a
step, no /tf_static), the LaserScan and Odometry field conventions, sim time at the set
speed-up, scan ranges against ray casting on the room's wall segments, odometry in Stage's
world frame one step behind the ground truth, cmd_vel moving the robot by forward Euler
steps, one command moving it for the 0.2 s watchdog's two steps only, and reset_positions
back to the world pose. What is counted is what the robot did (steps moved, steps at
rest), never how many commands were sent in some wall time: a busy machine only delays.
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
from lab3_testing.waiting import wait_for

PACKAGE = 'lab3_0036465831'
SIMULATOR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                         'scripts', 'stage_sim.py')
SPEEDUP = 5.0
COMMAND = (0.3, 0.4)
DRIVEN_STEPS = 25   # steps the robot is driven for
REST_STEPS = 10     # odometry messages without motion that show the robot at rest


def yaw_of(orientation):
    return 2.0 * math.atan2(orientation.z, orientation.w)


def moving_indices(odoms):
    """Return the indices of the odometry messages of steps the robot moved in."""
    return [i for i, msg in enumerate(odoms)
            if msg.twist.twist.linear.x != 0.0 or msg.twist.twist.angular.z != 0.0]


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
        cls.started = wait_for(lambda: len(cls.recorders['odom'].messages()) >= 10,
                               'the simulator to publish odometry')
        # Drive: one command per clock tick until the robot has moved for DRIVEN_STEPS
        # steps (each step a command was heard for), then nothing. Counting the steps the
        # robot moved, not the commands sent, holds on a busy machine: a command that came
        # late (after the watchdog stopped the robot) only makes the drive take longer.
        cls.commanding = True
        cls.command_stamps = []
        cls.clock_driver = rospy.Subscriber('/clock', Clock, cls.drive, queue_size=None)
        wait_for(lambda: len(moving_indices(cls.recorders['odom'].messages())) >= DRIVEN_STEPS,
                 'the robot to move for %d steps under cmd_vel' % DRIVEN_STEPS)
        cls.commanding = False
        cls.clock_driver.unregister()
        cls.drive_end = cls.wait_for_rest(cls.command_stamps[-1])
        # The watchdog, by one command on a robot at rest: however late it arrives, it
        # moves the robot for the watchdog's span of sim time, then the robot stops.
        twist = Twist()
        twist.linear.x, twist.angular.z = COMMAND
        cls.single_stamp = cls.recorders['clock'].messages()[-1].clock
        cls.cmd_publisher.publish(twist)
        wait_for(lambda: moving_indices(cls.recorders['odom'].messages()[cls.drive_end:]),
                 'the one command to move the robot')
        cls.single_end = cls.wait_for_rest(cls.single_stamp)
        rospy.wait_for_service('reset_positions', 10.0)
        cls.reset_stamp = cls.recorders['odom'].messages()[-1].header.stamp
        rospy.ServiceProxy('reset_positions', Empty)()
        wait_for(lambda: len([msg for msg in cls.recorders['odom'].messages()
                              if msg.header.stamp > cls.reset_stamp]) >= 3,
                 'odometry after reset_positions')
        cls.master_topics = dict(rosgraph.Master('/stage_interface_test').getTopicTypes())
        cls.publications = rosgraph.Master('/stage_interface_test').getSystemState()[0]
        cls.use_sim_time = rospy.get_param('/use_sim_time', None)
        cls.stage = StageSimulation(load_world(cls.world_path))

    @classmethod
    def wait_for_rest(cls, since):
        """Wait until the robot has stood still for REST_STEPS odometry messages stamped
        after ``since``; return how many odometry messages had come by then."""
        def resting():
            odoms = cls.recorders['odom'].messages()
            tail = odoms[-REST_STEPS:]
            return (len(tail) == REST_STEPS and not moving_indices(tail)
                    and tail[0].header.stamp > since) and len(odoms)
        return wait_for(resting, 'the robot to stand still after the commands')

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

    def test_cmd_vel_moves_the_robot_by_forward_euler_steps(self):
        odoms = self.recorders['odom'].messages()[:self.drive_end]
        moving = moving_indices(odoms)
        self.assertGreaterEqual(len(moving), DRIVEN_STEPS)
        for i in moving:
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
        # Once the commands stop, the robot rests where it is, with a zero twist.
        resting = odoms[moving[-1] + 1:]
        self.assertGreaterEqual(len(resting), REST_STEPS)
        for msg in resting:
            self.assertEqual(pose_of(msg.pose.pose), pose_of(resting[0].pose.pose))

    def test_the_watchdog_ends_a_command_after_its_span_of_sim_time(self):
        # One command moves the robot in the steps within ~base_watchdog_timeout (0.2 s)
        # of sim time of its arrival: two 0.1 s steps, as the real stageros does.
        odoms = self.recorders['odom'].messages()[self.drive_end:self.single_end]
        moving = moving_indices(odoms)
        self.assertEqual(len(moving), 2, [msg.header.stamp.to_sec() for msg in odoms])
        self.assertEqual(moving[1], moving[0] + 1)
        self.assertGreater(odoms[moving[0]].header.stamp, self.single_stamp)
        start, end = pose_of(odoms[moving[0]].pose.pose), pose_of(odoms[-1].pose.pose)
        # Two forward Euler steps: chords of 0.03 m at the yaws before and after a turn
        # of 0.04 rad, so 2 * 0.03 * cos(0.02) apart.
        self.assertAlmostEqual(math.hypot(end[0] - start[0], end[1] - start[1]),
                               2 * COMMAND[0] * 0.1 * math.cos(COMMAND[1] * 0.1 / 2), places=9)
        self.assertAlmostEqual(math.remainder(end[2] - start[2], 2 * math.pi),
                               2 * COMMAND[1] * 0.1, places=9)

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
