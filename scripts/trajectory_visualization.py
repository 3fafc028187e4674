#!/usr/bin/env python3
"""Task 2: draw the robot's trajectory, looked up in tf, as a LINE_STRIP marker."""
import threading
import time

import rospy
import tf2_ros
from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Path
from std_msgs.msg import Header
from visualization_msgs.msg import Marker

from lab3_0036465831.ros_io.frames import normalize_frame_id
from lab3_0036465831.ros_io.markers import ArrayMarker
from lab3_0036465831.ros_io.publish_gate import PublishGate
from lab3_0036465831.core.trajectory import (StampWatch, path_publish_due,
                                             plan_trajectory_step)

LOOKUP_RATE_HZ = 30.0  # Task 2 g)
LINE_WIDTH_M = 0.15
LINE_COLOR_RGB = (1.0, 0.4, 0.0)  # orange


class RestartingTransformListener(tf2_ros.TransformListener):
    """tf2_ros's TransformListener that also starts over when the stamps do.

    tf2_ros empties its buffer when ROS time moves backwards. When a frame's transforms
    go back in time while ROS time does not (a recording whose stamps start over, a
    second play without --clock), tf2 would keep the earlier run's newest transforms as
    the latest: the trajectory would stand still at the old run's end and never restart.
    Such transforms (core.trajectory.StampWatch says which) empty the buffer too; tf2's
    clear keeps the static transforms.
    """

    def __init__(self, buffer):
        self.stamp_watch = StampWatch()
        # /tf messages of several publishers come in on threads of their own.
        self.stamp_lock = threading.Lock()
        super().__init__(buffer)

    def callback(self, data):
        publisher = data._connection_header.get('callerid', '')
        child_stamps = [(t.child_frame_id, t.header.stamp.to_sec()) for t in data.transforms]
        wall = time.monotonic()
        with self.stamp_lock:
            if self.stamp_watch.restarts(publisher, wall, child_stamps):
                self.buffer.clear()
                self.stamp_watch.clear()
            self.stamp_watch.note(publisher, wall, child_stamps)
            super().callback(data)


class TrajectoryVisualization:
    """Publish the positions the robot frame has taken in the fixed frame.

    A 30 Hz timer looks up the latest pose of the robot frame in the fixed frame and
    appends the position to a persistent LINE_STRIP marker whenever it has changed.
    When the transform's time is older than the marker's, the bag or the simulation
    restarted and the trajectory starts over (also when only the stamps start over, not
    ROS time: see RestartingTransformListener).

    ROS parameters:
        ~fixed_frame_id (str, default 'map'): the world frame the trajectory is drawn in.
        ~robot_frame_id (str, default 'base_link'): the robot frame whose origin is traced.
        Either may carry a tf1-style leading '/'.

    Subscribes (through its tf2_ros.TransformListener):
        /tf, /tf_static (tf2_msgs/TFMessage).

    Publishes:
        robot_positions (visualization_msgs/Marker): the trajectory as a LINE_STRIP, with
            the header of the last looked-up transform.
        robot_path (nav_msgs/Path, latched): the same trajectory with orientations and a
            stamp for each pose, republished every few poses.
    """

    def __init__(self):
        # Task 2 d), e)
        self.fixed_frame_id = rospy.get_param('~fixed_frame_id', 'map')
        self.robot_frame_id = rospy.get_param('~robot_frame_id', 'base_link')
        print('Starting the trajectory visualization node.', flush=True)
        print('fixed_frame_id: %s' % self.fixed_frame_id, flush=True)
        print('robot_frame_id: %s' % self.robot_frame_id, flush=True)
        # tf2 rejects ids with a leading '/' in lookups, though tf1-era bags use them.
        self.lookup_fixed_frame = normalize_frame_id(self.fixed_frame_id)
        self.lookup_robot_frame = normalize_frame_id(self.robot_frame_id)

        # Task 2 f)
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = RestartingTransformListener(self.tf_buffer)

        # Task 2 j): the marker persists between timer callbacks; its stamp starts at
        # rospy.Time(0), earlier than any transform (Task 2 i). An ArrayMarker keeps its
        # points in one numpy array and publishes them in one block: the strip grows by a
        # point per lookup, and genpy would re-serialise it point by point every time.
        self.trajectory_marker = ArrayMarker()
        self.trajectory_marker.header.stamp = rospy.Time(0)
        self.trajectory_marker.ns = 'robot_trajectory'
        self.trajectory_marker.id = 0
        self.trajectory_marker.type = Marker.LINE_STRIP
        self.trajectory_marker.action = Marker.ADD
        self.trajectory_marker.pose.orientation.w = 1.0
        self.trajectory_marker.scale.x = LINE_WIDTH_M
        self.trajectory_marker.color.r = LINE_COLOR_RGB[0]
        self.trajectory_marker.color.g = LINE_COLOR_RGB[1]
        self.trajectory_marker.color.b = LINE_COLOR_RGB[2]
        self.trajectory_marker.color.a = 1.0
        self.path_poses = []
        self.unpublished_path_poses = 0

        # rospy closes its publishers on shutdown before is_shutdown() turns true; publishing
        # through the gate, closed first by this hook, keeps Ctrl-C free of tracebacks.
        self.publish_gate = PublishGate()
        rospy.on_shutdown(self.publish_gate.close)
        self.marker_publisher = rospy.Publisher('robot_positions', Marker, queue_size=10)
        self.path_publisher = rospy.Publisher('robot_path', Path, queue_size=1, latch=True)
        # Task 2 g): reset=True keeps the timer alive when the clock jumps back.
        self.lookup_timer = rospy.Timer(rospy.Duration(1.0 / LOOKUP_RATE_HZ),
                                        self.timer_callback, reset=True)

    def timer_callback(self, _event):
        """Look up the robot pose; extend, clear and publish the trajectory accordingly."""
        try:
            transform = self.tf_buffer.lookup_transform(
                self.lookup_fixed_frame, self.lookup_robot_frame, rospy.Time())
        except tf2_ros.TransformException as err:
            print('Tf exception: %s' % err, flush=True)
            return
        translation = transform.transform.translation
        position = (translation.x, translation.y, translation.z)
        points = self.trajectory_marker.points
        last_position = (points[-1].x, points[-1].y, points[-1].z) if points else None
        step = plan_trajectory_step(transform.header.stamp, self.trajectory_marker.header.stamp,
                                    position, last_position)
        if step.clear:
            # Task 2 i)
            print('Timestamp has jumped backwards. Clearing the trajectory marker.', flush=True)
            points.clear()
            self.path_poses = []
        if step.append:
            # Task 2 g), h): a new Point object for every position.
            points.append(Point(*position))
            self.trajectory_marker.header = transform.header
            self.publish_gate.publish(self.marker_publisher, self.trajectory_marker)
            self.path_poses.append(self._pose_of(transform))
            self.unpublished_path_poses += 1
        if path_publish_due(self.unpublished_path_poses, step):
            self._publish_path()

    @staticmethod
    def _pose_of(transform):
        """Return the robot pose of a TransformStamped as a PoseStamped."""
        pose = PoseStamped()
        pose.header = Header(stamp=transform.header.stamp, frame_id=transform.header.frame_id)
        pose.pose.position.x = transform.transform.translation.x
        pose.pose.position.y = transform.transform.translation.y
        pose.pose.position.z = transform.transform.translation.z
        pose.pose.orientation = transform.transform.rotation
        return pose

    def _publish_path(self):
        """Publish the trajectory as a new Path (a latched message must not change later)."""
        path = Path()
        path.header = Header(stamp=self.trajectory_marker.header.stamp,
                             frame_id=self.trajectory_marker.header.frame_id)
        path.poses = list(self.path_poses)
        self.publish_gate.publish(self.path_publisher, path)
        self.unpublished_path_poses = 0


if __name__ == '__main__':
    rospy.init_node('trajectory_visualization')
    trajectory_visualization = TrajectoryVisualization()
    rospy.spin()
