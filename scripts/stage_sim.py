#!/usr/bin/env python3
"""A stand-in for stage_ros's stageros: one robot with a laser in a Stage world file.

Speaks stageros's interface (topics, types, frames, rates and field conventions), so the
assignment's Stage command lines work against it unchanged.
"""
import math
import os
import threading
import time

import rospkg
import rospy
import tf2_ros
from geometry_msgs.msg import Quaternion, Transform, TransformStamped, Twist, Vector3
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Header, UInt32
from std_srvs.srv import Empty, EmptyResponse

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.geometry import quaternion_from_yaw
from lab3_0036465831.standins.stage.command_line import parse_stageros_args
from lab3_0036465831.standins.stage.lockstep import Lockstep
from lab3_0036465831.standins.stage.sim import WATCHDOG, StageSimulation, transform_quaternion
from lab3_0036465831.standins.stage.wall_timer import WallTimer
from lab3_0036465831.standins.stage.world import load_world

PACKAGE = 'lab3_0036465831'
ODOM_FRAME = 'odom'
FOOTPRINT_FRAME = 'base_footprint'
BASE_FRAME = 'base_link'
LASER_FRAME = 'base_laser_link'


class StageSim:
    """Simulate the world file's robot and publish what stageros publishes.

    The world advances in fixed steps of the file's ``interval_sim`` (100 ms) of sim time.
    After each step the node publishes, in stageros's order: the scan, the three transforms
    (each its own /tf message, stamped with the step's time), odometry, ground truth and
    then /clock. Everything that stageros reads from Stage before it moves the robot (the
    scan, odometry and its transform) is one step behind the ground truth.

    Pacing: as stageros with its window, one step every ``interval_sim / speedup`` wall
    seconds; headless (``-g``), as Stage 4.3 without its window, no pacing at all: the next
    step starts as soon as the last one is published. A wall-clock thread (``WallTimer``)
    drives it: this node sets ``/use_sim_time`` and publishes ``/clock`` itself, so a
    sim-time timer would wait for a clock that only it advances. The world is loaded before
    anything is published, so no node sees a clock without the transforms.

    Lockstep (``~lockstep``, the stand-in's own: Stage has nothing like it): each step waits
    until the driver has answered the last /clock on ``lockstep_ack`` and every cmd_vel it
    counted there has arrived (``Lockstep``), so a driver commanding once per /clock never
    falls behind, however busy the machine; the first step waits for the driver's first
    answer and for its /clock subscription.

    Command line: ``stage_sim.py [-g] [-u] [-c] [WORLD_FILE]``, as stageros (``-u`` and
    ``-c`` are accepted and change nothing); a world file given there wins over ~world.

    ROS parameters:
        ~world (str, default: the package's worlds/simple_rps.world): the Stage world file.
        ~speedup (float, default 1.0): sim seconds per wall second with the window.
        ~base_watchdog_timeout (float, default 0.2): sim seconds a cmd_vel lasts (0: forever).
        ~lockstep (bool, default false): step only once the driver has answered (above).

    Sets ``/use_sim_time`` to true.

    Publishes:
        /clock (rosgraph_msgs/Clock): sim time, one tick per step.
        base_scan (sensor_msgs/LaserScan): frame ``base_laser_link``; no return = exactly
            range_max; intensities the ranger_return of what was hit (1.0), else 0;
            time_increment and scan_time 0.
        odom (nav_msgs/Odometry): frame ``odom`` (Stage's world frame), empty
            child_frame_id, the pose in the world (perfect odometry), twist = the
            commanded body velocity in effect (zero once the watchdog has stopped the robot).
        base_pose_ground_truth (nav_msgs/Odometry): the same frames, the pose after the
            step's move, twist from the pose change over the step (world frame).
        /tf (tf2_msgs/TFMessage): ``base_link -> base_laser_link`` (the laser mount),
            ``base_footprint -> base_link`` (identity), ``odom -> base_footprint`` (as
            /odom). header.seq is the step number from 0 (stamp 0.1 s), as stageros's.

    Subscribes:
        cmd_vel (geometry_msgs/Twist): linear.x, linear.y (dropped by a differential drive)
            and angular.z, held for ~base_watchdog_timeout.
        lockstep_ack (std_msgs/UInt32), with ~lockstep only: the driver's answer to the last
            /clock (the first: that it is ready), the number of cmd_vel it has sent so far.

    Services:
        reset_positions (std_srvs/Empty): put the robot back at its start pose.
    """

    def __init__(self):
        default_world = os.path.join(rospkg.RosPack().get_path(PACKAGE), 'worlds',
                                     'simple_rps.world')
        try:
            args = parse_stageros_args(rospy.myargv()[1:])
        except Lab3Error as err:
            raise SystemExit('stage_sim: %s' % err) from None
        world_path = args.world or rospy.get_param('~world', default_world)
        self.speedup = float(rospy.get_param('~speedup', 1.0))
        watchdog = float(rospy.get_param('~base_watchdog_timeout', WATCHDOG))
        self.lockstep = Lockstep() if rospy.get_param('~lockstep', False) else None
        if not self.speedup > 0.0:
            raise SystemExit('stage_sim: ~speedup must be positive, got %r' % self.speedup)
        try:
            world = load_world(world_path)
        except Lab3Error as err:
            raise SystemExit('stage_sim: %s' % err) from None
        for warning in world.warnings:
            rospy.logwarn(warning)
        self.sim = StageSimulation(world, watchdog)
        self.lock = threading.Lock()
        rospy.set_param('/use_sim_time', True)

        laser = world.robot.laser
        geometry = self.sim.scan_geometry
        self.scan = LaserScan()
        self.scan.header.frame_id = LASER_FRAME
        self.scan.angle_min = geometry.angle_min
        self.scan.angle_max = geometry.angle_max
        self.scan.angle_increment = geometry.angle_increment
        self.scan.time_increment = 0.0
        self.scan.scan_time = 0.0
        self.scan.range_min = geometry.range_min
        self.scan.range_max = geometry.range_max
        self.laser_mount = _transform(BASE_FRAME, LASER_FRAME, laser.pose.x, laser.pose.y,
                                      laser.z, transform_quaternion(laser.pose.yaw))
        self.footprint_to_base = _transform(FOOTPRINT_FRAME, BASE_FRAME, 0.0, 0.0, 0.0,
                                            (0.0, 0.0, 0.0, 1.0))

        self.scan_publisher = rospy.Publisher('base_scan', LaserScan, queue_size=10)
        self.odom_publisher = rospy.Publisher('odom', Odometry, queue_size=10)
        self.ground_truth_publisher = rospy.Publisher('base_pose_ground_truth', Odometry,
                                                      queue_size=10)
        self.clock_publisher = rospy.Publisher('/clock', Clock, queue_size=10)
        self.tf_broadcaster = tf2_ros.TransformBroadcaster()
        rospy.loginfo('stage_sim: world %s, step %.0f ms, %s%s, %d beams over %.2f deg',
                      world_path, world.interval_sim * 1000.0,
                      'speedup %g' % self.speedup if args.gui else 'headless, unpaced',
                      ', in lockstep with its driver' if self.lockstep else '',
                      laser.samples, math.degrees(laser.fov))
        if self.lockstep:
            rospy.on_shutdown(self.lockstep.close)
            self.ack_subscriber = rospy.Subscriber(
                'lockstep_ack', UInt32, lambda msg: self.lockstep.answered(msg.data),
                queue_size=100)
        self.cmd_subscriber = rospy.Subscriber('cmd_vel', Twist, self.cmd_vel_callback,
                                               queue_size=10)
        self.reset_service = rospy.Service('reset_positions', Empty, self.reset_callback)
        period = world.interval_sim / self.speedup if args.gui else 0.0
        self.timer = WallTimer(period, self.step_callback, name='stage_sim_step')
        rospy.on_shutdown(self.timer.shutdown)

    def cmd_vel_callback(self, msg):
        """Take the commanded velocity (linear.x, linear.y, angular.z, as stageros)."""
        with self.lock:
            self.sim.command(msg.linear.x, msg.angular.z, msg.linear.y)
        if self.lockstep:
            self.lockstep.command_received()

    def reset_callback(self, _request):
        """Put the robot back at its start pose."""
        with self.lock:
            self.sim.reset()
        return EmptyResponse()

    def step_callback(self):
        """Advance the world one step and publish everything stageros publishes."""
        if rospy.is_shutdown() or (self.lockstep and not self.wait_for_the_driver()):
            return
        with self.lock:
            step = self.sim.step()
            time_ns = self.sim.time_ns
            number = self.sim.steps
        stamp = rospy.Time(time_ns // 1000000000, time_ns % 1000000000)
        try:
            self.publish(step, stamp, number - 1)
        except rospy.ROSException:
            if not rospy.core.is_shutdown_requested():
                raise  # not the shutdown closing the publishers under a step

    def wait_for_the_driver(self):
        """In lockstep: wait until the next step's turn; False when shutting down."""
        while not rospy.is_shutdown():
            rospy.loginfo_throttle(10.0, 'stage_sim.py: in lockstep (~lockstep), each step '
                                   'waits for the driver\'s answer on lockstep_ack')
            if self.lockstep.wait_turn(1.0):
                # The driver's ready answer says its /clock subscription is connected; the
                # publisher's side counts it a moment later, and the first /clock must not
                # go out before it does (the driver would wait for it for ever).
                if self.sim.steps or self.clock_publisher.get_num_connections():
                    self.lockstep.stepped()
                    return True
                time.sleep(0.01)
        return False

    def publish(self, step, stamp, seq):
        """Publish one step's messages in stageros's order, the clock last."""
        self.scan.header.stamp = stamp
        self.scan.ranges = step.ranges.tolist()
        self.scan.intensities = step.intensities.tolist()
        _publish_numbered(self.scan_publisher, self.scan, seq)
        self.laser_mount.header.stamp = stamp
        self.tf_broadcaster.sendTransform(self.laser_mount)
        self.footprint_to_base.header.stamp = stamp
        self.tf_broadcaster.sendTransform(self.footprint_to_base)

        odom = _odometry(stamp, step.odom, quaternion_from_yaw(step.odom.yaw))
        odom.twist.twist.linear.x = step.linear
        odom.twist.twist.angular.z = step.angular
        _publish_numbered(self.odom_publisher, odom, seq)
        self.tf_broadcaster.sendTransform(_transform(
            ODOM_FRAME, FOOTPRINT_FRAME, step.odom.x, step.odom.y, 0.0,
            transform_quaternion(step.odom.yaw), stamp))

        ground_truth = _odometry(stamp, step.pose, transform_quaternion(step.pose.yaw))
        velocity = step.ground_truth_velocity
        ground_truth.twist.twist.linear.x = velocity[0]
        ground_truth.twist.twist.linear.y = velocity[1]
        ground_truth.twist.twist.angular.z = velocity[2]
        _publish_numbered(self.ground_truth_publisher, ground_truth, seq)
        self.clock_publisher.publish(Clock(clock=stamp))


def _publish_numbered(publisher, msg, seq):
    """Publish a message with header.seq ``seq``, as stageros (roscpp) numbers them.

    roscpp counts every message of a topic from 0, sent to a subscriber or not, so seq is
    the step number minus one; rospy overwrites header.seq with its own count, from 1 and
    of sent messages only. Setting that count just before publishing gives stageros's.
    """
    publisher.impl.seq = seq - 1
    publisher.publish(msg)


def _odometry(stamp, pose, quaternion):
    """Return an Odometry in the odom frame with ``pose``'s position, twist zero."""
    odom = Odometry()
    odom.header.stamp = stamp
    odom.header.frame_id = ODOM_FRAME
    odom.pose.pose.position.x = pose.x
    odom.pose.pose.position.y = pose.y
    odom.pose.pose.orientation = Quaternion(*quaternion)
    return odom


def _transform(parent, child, x, y, z, quaternion, stamp=None):
    """Return a TransformStamped ``parent -> child`` (its quaternion as given: stageros's)."""
    header = Header(stamp=stamp or rospy.Time(), frame_id=parent)
    return TransformStamped(header=header, child_frame_id=child,
                            transform=Transform(Vector3(x, y, z), Quaternion(*quaternion)))


if __name__ == '__main__':
    rospy.init_node('stageros')
    node = StageSim()
    rospy.spin()
