#!/usr/bin/env python3
"""A stand-in for stage_ros's stageros: one robot with a laser in a Stage world file.

Speaks stageros's interface (topics, types, frames, rates and field conventions), so the
assignment's Stage command lines work against it unchanged.
"""
import math
import os
import threading

import rospkg
import rospy
import tf2_ros
from geometry_msgs.msg import Quaternion, TransformStamped, Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from std_srvs.srv import Empty, EmptyResponse

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.geometry import quaternion_from_yaw
from lab3_0036465831.standins.stage.sim import StageSimulation
from lab3_0036465831.standins.stage.world import load_world, world_argument
from lab3_0036465831.standins.stage.wall_timer import WallTimer

PACKAGE = 'lab3_0036465831'
ODOM_FRAME = 'odom'
FOOTPRINT_FRAME = 'base_footprint'
BASE_FRAME = 'base_link'
LASER_FRAME = 'base_laser_link'


class StageSim:
    """Simulate the world file's robot and publish what stageros publishes.

    The world advances in fixed steps of the file's ``interval_sim`` (100 ms) of sim time;
    after each step the node publishes the scan, the three transforms (each its own /tf
    message, stamped with the step's time), odometry, ground truth and then /clock.

    Pacing: a wall-clock timer (``WallTimer``) runs one step every ``interval_sim /
    speedup`` wall seconds. rospy.Timer cannot drive it: this node sets ``/use_sim_time``
    and publishes ``/clock`` itself, so a sim-time timer would wait on a clock that only it
    advances.

    Command line: ``stage_sim.py [-g] [-c] [-u] [WORLD_FILE]``, as stageros (the options
    are accepted and ignored); a world file given there wins over ~world.

    ROS parameters:
        ~world (str, default: the package's worlds/simple_rps.world): the Stage world file.
        ~speedup (float, default 1.0): sim seconds per wall second.

    Sets ``/use_sim_time`` to true.

    Publishes:
        /clock (rosgraph_msgs/Clock): sim time, one tick per step.
        base_scan (sensor_msgs/LaserScan): frame ``base_laser_link``; no return = exactly
            range_max; intensities 1.0 on a hit, else 0; time_increment and scan_time 0.
        odom (nav_msgs/Odometry): frame ``odom``, empty child_frame_id, pose relative to
            the start pose (perfect odometry), twist = the commanded body velocity in
            effect (zero once the watchdog has stopped the robot).
        base_pose_ground_truth (nav_msgs/Odometry): the pose in the world's coordinates,
            twist from the pose change over the step (world frame).
        /tf (tf2_msgs/TFMessage): ``odom -> base_footprint``, ``base_footprint ->
            base_link`` (identity), ``base_link -> base_laser_link`` (the laser mount).

    Subscribes:
        cmd_vel (geometry_msgs/Twist): linear.x and angular.z, held for 0.2 s of sim time.

    Services:
        reset_positions (std_srvs/Empty): put the robot back at its start pose, stopped.
    """

    def __init__(self):
        default_world = os.path.join(rospkg.RosPack().get_path(PACKAGE), 'worlds',
                                     'simple_rps.world')
        try:
            # As stageros: `stage_sim.py [-g] WORLD_FILE`; else the ~world parameter.
            world_path = world_argument(rospy.myargv()[1:])
        except Lab3Error as err:
            raise SystemExit('stage_sim: %s' % err) from None
        if world_path is None:
            world_path = rospy.get_param('~world', default_world)
        self.speedup = float(rospy.get_param('~speedup', 1.0))
        if not self.speedup > 0.0:
            raise SystemExit('stage_sim: ~speedup must be positive, got %r' % self.speedup)
        try:
            world = load_world(world_path)
        except Lab3Error as err:
            raise SystemExit('stage_sim: %s' % err) from None
        for warning in world.warnings:
            rospy.logwarn(warning)
        self.sim = StageSimulation(world)
        self.step_ns = int(round(world.interval_sim * 1e9))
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
        self.laser_mount = TransformStamped()
        self.laser_mount.header.frame_id = BASE_FRAME
        self.laser_mount.child_frame_id = LASER_FRAME
        self.laser_mount.transform.translation.x = laser.pose.x
        self.laser_mount.transform.translation.y = laser.pose.y
        self.laser_mount.transform.translation.z = laser.z
        self.laser_mount.transform.rotation = _quaternion(laser.pose.yaw)
        self.footprint_to_base = TransformStamped()
        self.footprint_to_base.header.frame_id = FOOTPRINT_FRAME
        self.footprint_to_base.child_frame_id = BASE_FRAME
        self.footprint_to_base.transform.rotation.w = 1.0

        self.clock_publisher = rospy.Publisher('/clock', Clock, queue_size=10)
        self.scan_publisher = rospy.Publisher('base_scan', LaserScan, queue_size=10)
        self.odom_publisher = rospy.Publisher('odom', Odometry, queue_size=10)
        self.ground_truth_publisher = rospy.Publisher('base_pose_ground_truth', Odometry,
                                                      queue_size=10)
        self.tf_broadcaster = tf2_ros.TransformBroadcaster()
        rospy.loginfo('stage_sim: world %s, step %.0f ms, speedup %g, %d beams over %.2f deg',
                      world_path, world.interval_sim * 1000.0, self.speedup, laser.samples,
                      math.degrees(laser.fov))
        self.cmd_subscriber = rospy.Subscriber('cmd_vel', Twist, self.cmd_vel_callback,
                                               queue_size=10)
        self.reset_service = rospy.Service('reset_positions', Empty, self.reset_callback)
        self.timer = WallTimer(world.interval_sim / self.speedup, self.step_callback,
                               name='stage_sim_step')
        rospy.on_shutdown(self.timer.shutdown)

    def cmd_vel_callback(self, msg):
        """Take the commanded body velocity (stage_ros uses linear.x and angular.z)."""
        with self.lock:
            self.sim.command(msg.linear.x, msg.angular.z)

    def reset_callback(self, _request):
        """Put the robot back at its start pose."""
        with self.lock:
            self.sim.reset()
        return EmptyResponse()

    def step_callback(self):
        """Advance the world one step and publish everything stageros publishes."""
        if rospy.is_shutdown():
            return
        with self.lock:
            step = self.sim.step()
            step_count = self.sim.steps
        time_ns = step_count * self.step_ns
        stamp = rospy.Time(time_ns // 1000000000, time_ns % 1000000000)
        try:
            self.publish(step, stamp)
        except rospy.ROSException:
            pass  # shutting down: the publishers are closed

    def publish(self, step, stamp):
        """Publish one step's messages in stageros's order, the clock last."""
        self.scan.header.stamp = stamp
        self.scan.ranges = step.ranges.tolist()
        self.scan.intensities = step.intensities.tolist()
        self.scan_publisher.publish(self.scan)
        self.laser_mount.header.stamp = stamp
        self.tf_broadcaster.sendTransform(self.laser_mount)
        self.footprint_to_base.header.stamp = stamp
        self.tf_broadcaster.sendTransform(self.footprint_to_base)

        odom = _odometry(stamp, step.odom)
        odom.twist.twist.linear.x = step.linear
        odom.twist.twist.angular.z = step.angular
        self.odom_publisher.publish(odom)
        odom_to_footprint = TransformStamped()
        odom_to_footprint.header.stamp = stamp
        odom_to_footprint.header.frame_id = ODOM_FRAME
        odom_to_footprint.child_frame_id = FOOTPRINT_FRAME
        odom_to_footprint.transform.translation.x = step.odom.x
        odom_to_footprint.transform.translation.y = step.odom.y
        odom_to_footprint.transform.rotation = _quaternion(step.odom.yaw)
        self.tf_broadcaster.sendTransform(odom_to_footprint)

        ground_truth = _odometry(stamp, step.pose)
        velocity = step.ground_truth_velocity
        ground_truth.twist.twist.linear.x = velocity[0]
        ground_truth.twist.twist.linear.y = velocity[1]
        ground_truth.twist.twist.angular.z = velocity[2]
        self.ground_truth_publisher.publish(ground_truth)
        self.clock_publisher.publish(Clock(clock=stamp))


def _odometry(stamp, pose):
    """Return an Odometry in the odom frame with ``pose``'s position and yaw, twist zero."""
    odom = Odometry()
    odom.header.stamp = stamp
    odom.header.frame_id = ODOM_FRAME
    odom.pose.pose.position.x = pose.x
    odom.pose.pose.position.y = pose.y
    odom.pose.pose.orientation = _quaternion(pose.yaw)
    return odom


def _quaternion(yaw):
    """Return the quaternion of a rotation by ``yaw`` about z."""
    return Quaternion(*quaternion_from_yaw(yaw))


if __name__ == '__main__':
    rospy.init_node('stage')
    node = StageSim()
    rospy.spin()
