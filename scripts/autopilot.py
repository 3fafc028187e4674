#!/usr/bin/env python3
"""Drive the Stage robot on an exploration tour of its (known) world, then stop."""
import os
import threading

import rospkg
import rospy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.geometry import Pose2D, yaw_from_quaternion
from lab3_0036465831.ros_io.publish_gate import PublishGate
from lab3_0036465831.standins.stage.autopilot import PurePursuit, plan_tour
from lab3_0036465831.standins.stage.world import load_world

PACKAGE = 'lab3_0036465831'


class Autopilot:
    """Explore the world headless: a planned tour, pure pursuit, a stop after a set time.

    The node plans a closed tour of the world file's free space from the robot's start
    pose before it subscribes to anything (lattice points kept ``~clearance`` from every
    obstacle, the tour no longer than the robot drives in ``~duration``), so the robot
    stands still while it plans, however fast the simulator runs. Then it sends one
    velocity command per /clock tick (one per world step, at any sim speed, so the
    simulator's 0.2 s watchdog never stops the robot), steering the latest ground-truth
    pose along the tour. ``~duration`` seconds of sim time after its first command it
    publishes a zero Twist and stops commanding.

    ROS parameters:
        ~world (str, default: the package's worlds/simple_rps.world): the world file the
            simulator runs.
        ~duration (float, default 60.0): sim seconds to drive.
        ~speed (float, default 0.6): cruise speed, m/s.
        ~turn (float, default 1.0): largest turn rate, rad/s.
        ~clearance (float, default 0.55): least distance kept from obstacles, metres.
        ~spacing (float, default 1.5): pitch of the lattice of points to visit, metres.
        ~exit_when_done (bool, default false): shut the node down when done (a launch
            file marks the node required to end the whole run, e.g. a recording).

    Subscribes:
        base_pose_ground_truth (nav_msgs/Odometry): the pose in the world's coordinates.
        /clock (rosgraph_msgs/Clock): one command per tick.

    Publishes:
        cmd_vel (geometry_msgs/Twist): the commands.
    """

    def __init__(self):
        default_world = os.path.join(rospkg.RosPack().get_path(PACKAGE), 'worlds',
                                     'simple_rps.world')
        world_path = rospy.get_param('~world', default_world)
        self.duration = float(rospy.get_param('~duration', 60.0))
        self.speed = float(rospy.get_param('~speed', 0.6))
        self.turn = float(rospy.get_param('~turn', 1.0))
        clearance = float(rospy.get_param('~clearance', 0.55))
        spacing = float(rospy.get_param('~spacing', 1.5))
        self.exit_when_done = bool(rospy.get_param('~exit_when_done', False))
        try:
            world = load_world(world_path)
            plan = plan_tour(world, world.robot.pose, clearance, spacing,
                             budget=self.speed * self.duration)
        except Lab3Error as err:
            raise SystemExit('autopilot: %s' % err) from None
        self.follower = PurePursuit(plan.path, self.speed, self.turn)
        length = float(sum(((plan.path[1:] - plan.path[:-1]) ** 2).sum(axis=1) ** 0.5))
        rospy.loginfo('autopilot: exploring %s for %.1f s of sim time: a tour of %d points, '
                      '%.1f m', world_path, self.duration, len(plan.waypoints), length)
        self.lock = threading.Lock()
        self.pose = None
        self.start_time = None
        self.done = False
        self.cmd_publisher = rospy.Publisher('cmd_vel', Twist, queue_size=10)
        self.publish_gate = PublishGate()
        rospy.on_shutdown(self.publish_gate.close)
        self.pose_subscriber = rospy.Subscriber('base_pose_ground_truth', Odometry,
                                                self.pose_callback, queue_size=1)
        self.clock_subscriber = rospy.Subscriber('/clock', Clock, self.clock_callback,
                                                 queue_size=1)

    def pose_callback(self, msg):
        """Keep the latest ground-truth pose."""
        orientation = msg.pose.pose.orientation
        with self.lock:
            self.pose = Pose2D(msg.pose.pose.position.x, msg.pose.pose.position.y,
                               yaw_from_quaternion(orientation.z, orientation.w))

    def clock_callback(self, msg):
        """Command the next step of the tour, or stop once the time is up."""
        with self.lock:
            if self.done or self.pose is None:
                return
            if self.start_time is None:
                self.start_time = msg.clock
            elapsed = (msg.clock - self.start_time).to_sec()
            if elapsed >= self.duration:
                self.done = True
                linear, angular = 0.0, 0.0
            else:
                linear, angular = self.follower.command(self.pose)
        command = Twist()
        command.linear.x = linear
        command.angular.z = angular
        self.publish_gate.publish(self.cmd_publisher, command)
        if self.done:
            self.finish(elapsed)

    def finish(self, elapsed):
        """Stop commanding (and end the node if asked to)."""
        rospy.loginfo('autopilot: done after %.1f s of sim time', elapsed)
        self.pose_subscriber.unregister()
        self.clock_subscriber.unregister()
        if self.exit_when_done:
            rospy.signal_shutdown('autopilot done')


if __name__ == '__main__':
    rospy.init_node('autopilot')
    node = Autopilot()
    rospy.spin()
