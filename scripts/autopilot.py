#!/usr/bin/env python3
"""Drive the Stage robot on an exploration tour of its (known) world, then stop."""
import os

import rospkg
import rospy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry

from lab3_0036465831.standins.stage.autopilot import PurePursuit, plan_tour
from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.core.planar import yaw_from_quaternion
from lab3_0036465831.standins.stage.world import Pose2D, load_world

PACKAGE = 'lab3_0036465831'


class Autopilot:
    """Explore the world headless: a planned tour, pure pursuit, a stop after a set time.

    On the first ground-truth pose the node plans a closed tour of the world file's free
    space from there (lattice points kept ``~clearance`` from every obstacle), then turns
    every pose into a velocity command. After ``~duration`` seconds of sim time it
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

    Publishes:
        cmd_vel (geometry_msgs/Twist): the commands, one per pose message.
    """

    def __init__(self):
        default_world = os.path.join(rospkg.RosPack().get_path(PACKAGE), 'worlds',
                                     'simple_rps.world')
        world_path = rospy.get_param('~world', default_world)
        self.duration = float(rospy.get_param('~duration', 60.0))
        self.speed = float(rospy.get_param('~speed', 0.6))
        self.turn = float(rospy.get_param('~turn', 1.0))
        self.clearance = float(rospy.get_param('~clearance', 0.55))
        self.spacing = float(rospy.get_param('~spacing', 1.5))
        self.exit_when_done = bool(rospy.get_param('~exit_when_done', False))
        try:
            self.world = load_world(world_path)
        except Lab3Error as err:
            raise SystemExit('autopilot: %s' % err) from None
        self.follower = None
        self.start_time = None
        self.done = False
        self.cmd_publisher = rospy.Publisher('cmd_vel', Twist, queue_size=10)
        rospy.loginfo('autopilot: exploring %s for %.1f s of sim time', world_path,
                      self.duration)
        self.pose_subscriber = rospy.Subscriber('base_pose_ground_truth', Odometry,
                                                self.pose_callback, queue_size=1)

    def pose_callback(self, msg):
        """Plan on the first pose; then command the next step of the tour."""
        if self.done:
            return
        orientation = msg.pose.pose.orientation
        pose = Pose2D(msg.pose.pose.position.x, msg.pose.pose.position.y,
                      yaw_from_quaternion(orientation.z, orientation.w))
        if self.follower is None:
            try:
                plan = plan_tour(self.world, pose, self.clearance, self.spacing)
            except Lab3Error as err:
                rospy.logerr('autopilot: cannot plan a tour: %s', err)
                self.finish()
                return
            self.follower = PurePursuit(plan.path, self.speed, self.turn)
            self.start_time = msg.header.stamp
            rospy.loginfo('autopilot: tour of %d points, %.1f m', len(plan.waypoints),
                          float(sum(((plan.path[1:] - plan.path[:-1]) ** 2).sum(axis=1)
                                    ** 0.5)))
        if (msg.header.stamp - self.start_time).to_sec() >= self.duration:
            rospy.loginfo('autopilot: done after %.1f s of sim time',
                          (msg.header.stamp - self.start_time).to_sec())
            self.finish()
            return
        linear, angular = self.follower.command(pose)
        command = Twist()
        command.linear.x = linear
        command.angular.z = angular
        self.publish(command)

    def finish(self):
        """Stop the robot and stop commanding (and end the node if asked to)."""
        self.done = True
        self.publish(Twist())
        self.pose_subscriber.unregister()
        if self.exit_when_done:
            rospy.signal_shutdown('autopilot done')

    def publish(self, command):
        """Publish a command; quietly nothing when shutting down closed the topic."""
        try:
            self.cmd_publisher.publish(command)
        except rospy.ROSException:
            if not rospy.core.is_shutdown_requested():
                raise


if __name__ == '__main__':
    rospy.init_node('autopilot')
    node = Autopilot()
    rospy.spin()
