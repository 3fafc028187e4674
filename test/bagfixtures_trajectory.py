"""Bags of tf trajectories for the trajectory tests, and tf2 buffers to check them against."""
import math

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped
from tf2_msgs.msg import TFMessage

from lab3_0036465831.ros_io.bagio import atomic_bag_writer, open_bag
from lab3_0036465831.ros_io.msgs import connection_header, planar_transform

TF_STATIC_CONNECTION_HEADER = connection_header('/tf_static', TFMessage,
                                                '/static_transform_publisher', latching=True)


def make_transform(stamp, parent, child, x, y, yaw, z=0.0):
    """Return a planar TransformStamped: translation (x, y, z), rotation yaw about z."""
    return planar_transform(stamp, parent, child, x, y, z, yaw)


def write_tf_bag(path, tf_messages, static_transforms=(), static_time=None):
    """Write ``/tf`` messages and one latched ``/tf_static`` message into a bag.

    Args:
        path: the bag to write.
        tf_messages: (rospy.Time, [TransformStamped]) pairs in time order; each pair
            becomes one TFMessage on /tf recorded at that time.
        static_transforms: transforms of the single /tf_static message.
        static_time: record time of the /tf_static message (default: the first /tf time).
    """
    with atomic_bag_writer(path) as bag:
        if static_transforms:
            when = static_time if static_time is not None else tf_messages[0][0]
            bag.write('/tf_static', TFMessage(transforms=list(static_transforms)), when,
                      connection_header=TF_STATIC_CONNECTION_HEADER)
        for when, transforms in tf_messages:
            bag.write('/tf', TFMessage(transforms=list(transforms)), when)


def reference_buffer(tf_messages, static_transforms=()):
    """Return a tf2_ros.Buffer holding every transform, for lookups to compare against."""
    buffer = tf2_ros.Buffer(cache_time=rospy.Duration(1e6), debug=False)
    for transform in static_transforms:
        buffer.set_transform_static(transform, 'reference')
    for _, transforms in tf_messages:
        for transform in transforms:
            buffer.set_transform(transform, 'reference')
    return buffer


def _as_transform_stamped(message):
    """Copy a transform read from a bag (maybe of a dynamic type) into a real one."""
    transform = TransformStamped()
    transform.header.stamp = rospy.Time(message.header.stamp.secs, message.header.stamp.nsecs)
    transform.header.frame_id = message.header.frame_id
    transform.child_frame_id = message.child_frame_id
    for axis in 'xyz':
        setattr(transform.transform.translation, axis,
                getattr(message.transform.translation, axis))
    for axis in 'xyzw':
        setattr(transform.transform.rotation, axis, getattr(message.transform.rotation, axis))
    return transform


def read_tf(path, end_time=None):
    """Read a bag's /tf and /tf_static as (tf_messages, static_transforms).

    Args:
        path: the bag.
        end_time: stop at this record time (rospy.Time), None for the whole bag.
    """
    tf_messages, static_transforms = [], []
    with open_bag(path) as bag:
        for topic, message, when in bag.read_messages(topics=['/tf', '/tf_static'],
                                                      end_time=end_time):
            transforms = [_as_transform_stamped(t) for t in message.transforms]
            if topic == '/tf_static':
                static_transforms.extend(transforms)
            else:
                tf_messages.append((when, transforms))
    return tf_messages, static_transforms


class ChainScenario:
    """A robot under a tf chain /map -> /odom -> /base_footprint -> base_link -> laser.

    Written the way tf1-era robots did: some ids carry a leading '/'. The robot frames
    appear only ``APPEAR`` seconds in (before that only map -> odom is known), the robot
    stands still until ``MOVE_START``, drives along a circle until ``MOVE_END`` and stands
    still again until ``DURATION``. /tf at 50 Hz, one message per link.
    """

    START = rospy.Time(1700000000, 250000000)
    TF_PERIOD = 0.02
    APPEAR = 1.0
    MOVE_START = 3.0
    MOVE_END = 7.0
    DURATION = 8.0
    RADIUS = 1.5
    TURN_RATE = 0.5  # rad/s, so 0.75 m/s along the circle

    def robot_in_odom(self, elapsed):
        """Return (x, y, yaw) of base_footprint in odom, ``elapsed`` s after START."""
        moving = min(max(elapsed, self.MOVE_START), self.MOVE_END) - self.MOVE_START
        angle = self.TURN_RATE * moving
        return (2.0 + self.RADIUS * math.sin(angle),
                -1.0 + self.RADIUS * (1.0 - math.cos(angle)), angle)

    def tf_messages(self):
        """Return the /tf messages as (record time, [transform]) pairs."""
        messages = []
        count = int(round(self.DURATION / self.TF_PERIOD)) + 1
        for index in range(count):
            elapsed = index * self.TF_PERIOD
            stamp = self.START + rospy.Duration(elapsed)
            messages.append((stamp, [make_transform(stamp, '/map', '/odom', 1.5, -2.0, 0.4)]))
            if elapsed >= self.APPEAR - 1e-9:
                x, y, yaw = self.robot_in_odom(elapsed)
                messages.append((stamp, [make_transform(stamp, 'odom', '/base_footprint',
                                                        x, y, yaw)]))
                messages.append((stamp, [make_transform(stamp, '/base_footprint',
                                                        'base_link', 0.0, 0.0, 0.0, 0.1)]))
        return messages

    def static_transforms(self):
        """Return the /tf_static transforms (the laser mount)."""
        return [make_transform(self.START, 'base_link', 'laser', 0.2, 0.0, 0.0, 0.15)]

    def write(self, path):
        """Write the scenario's bag to ``path``."""
        write_tf_bag(path, self.tf_messages(), self.static_transforms())

    def reference(self):
        """Return a tf2 buffer with all the scenario's transforms."""
        return reference_buffer(self.tf_messages(), self.static_transforms())

    def at(self, seconds):
        """Return the stamp ``seconds`` after START."""
        return self.START + rospy.Duration(seconds)


class DirectScenario(ChainScenario):
    """A short bag with the robot straight under the world frame: /map -> /base_link.

    Still for the first half second, a straight drive, still for the last half second.
    """

    APPEAR = 0.0
    MOVE_START = 0.5
    MOVE_END = 2.5
    DURATION = 3.0
    SPEED = 0.8

    def robot_in_map(self, elapsed):
        """Return (x, y, yaw) of base_link in map, ``elapsed`` s after START."""
        moving = min(max(elapsed, self.MOVE_START), self.MOVE_END) - self.MOVE_START
        return (-3.0 + self.SPEED * moving, 4.0 - 0.5 * self.SPEED * moving, -0.46)

    def tf_messages(self):
        """Return the /tf messages as (record time, [transform]) pairs."""
        messages = []
        for index in range(int(round(self.DURATION / self.TF_PERIOD)) + 1):
            elapsed = index * self.TF_PERIOD
            stamp = self.START + rospy.Duration(elapsed)
            x, y, yaw = self.robot_in_map(elapsed)
            messages.append((stamp, [make_transform(stamp, '/map', '/base_link', x, y, yaw)]))
        return messages
