"""Bags written by the tests, read back, and played with rosbag play."""
import math

import genpy
import rosbag
import rospy
from tf2_msgs.msg import TFMessage

from lab3_0036465831.ros_io.msgs import connection_header, laser_scan, planar_transform
from lab3_testing import bagsurgery, graph
from lab3_testing.processes import ChildProcess

SCAN_TOPIC = '/scan_front'


def as_time(stamp):
    """Return ``stamp`` (seconds, or a genpy Time) as a rospy.Time."""
    if isinstance(stamp, genpy.Time):
        return rospy.Time(stamp.secs, stamp.nsecs)
    return rospy.Time.from_sec(stamp)


def make_transform(stamp, parent, child, x, y, z, yaw):
    """Return a TransformStamped of a yaw-only pose; ``stamp`` in seconds or a Time."""
    return planar_transform(as_time(stamp), parent, child, x, y, z, yaw)


def make_scan(stamp, frame_id, ranges, angle_min=-3 * math.pi / 4,
              angle_increment=math.radians(0.25), range_min=0.05, range_max=30.0):
    """Return a LaserScan with the given ranges and geometry; ``stamp`` in seconds or a Time."""
    return laser_scan(as_time(stamp), frame_id, [float(r) for r in ranges], angle_min,
                      angle_increment, range_min, range_max, scan_time=0.025)


def latched_header(topic, message_class):
    """Return the full connection header rosbag play needs to re-latch a topic."""
    return connection_header(topic, message_class, '/test_writer', latching=True)


def write_bag(path, tf_messages=(), static_transforms=(), scans=(), scan_topic=SCAN_TOPIC,
              tf_class=TFMessage, record_offset=0.0, extra=()):
    """Write a bag: /tf_static (latched) first, then /tf and scans at their stamps.

    Args:
        path: bag file to write.
        tf_messages: lists of TransformStamped, one /tf message each, recorded at the
            stamp of its first transform.
        static_transforms: TransformStamped of one latched /tf_static message.
        scans: LaserScan messages, recorded at their stamps.
        scan_topic: the scan topic.
        tf_class: message class of /tf (tf/tfMessage for tf1-era bags).
        record_offset: seconds added to the stamps to give the record times (the clock).
        extra: (topic, message, stamp) records of other topics.
    """
    offset = rospy.Duration.from_sec(record_offset)
    records = [(transforms[0].header.stamp, '/tf', tf_class(transforms=list(transforms)))
               for transforms in tf_messages]
    records += [(scan.header.stamp, scan_topic, scan) for scan in scans]
    records += [(as_time(stamp), topic, message) for topic, message, stamp in extra]
    records.sort(key=lambda record: (record[0], record[1] != '/tf'))
    with rosbag.Bag(path, 'w') as bag:
        if static_transforms:
            first = records[0][0] if records else static_transforms[0].header.stamp
            bag.write('/tf_static', TFMessage(transforms=list(static_transforms)),
                      first + offset, connection_header=latched_header('/tf_static', TFMessage))
        for stamp, topic, message in records:
            bag.write(topic, message, stamp + offset)


def read_messages(path, topics):
    """Return [(topic, message, record time)] of some topics of a bag."""
    with rosbag.Bag(path) as bag:
        return list(bag.read_messages(topics=list(topics)))


def read_scans(path, topic=SCAN_TOPIC):
    """Return the scans of a bag as read back (float32 ranges, as the node gets them)."""
    return [message for _, message, _ in read_messages(path, [topic])]


def bag_span(path):
    """Return the (first, last) record times of a bag as rospy.Time."""
    with rosbag.Bag(path) as bag:
        return (rospy.Time.from_sec(bag.get_start_time()),
                rospy.Time.from_sec(bag.get_end_time()))


def drop_index(path):
    """Leave the bag at ``path`` as a killed recorder does: its chunks, no index; ``path``.

    Every command must then refuse it in one line that names bag_recover.py.
    """
    bag_layout = bagsurgery.layout(path)
    with open(path, 'rb') as stream:
        cut = bagsurgery.drop_index(bytearray(stream.read()), bag_layout)
    with open(path, 'wb') as stream:
        stream.write(cut)
    return path


def play(path, *options, timeout=300.0, wait_for_subscribers=True):
    """Play a bag with --clock to its end (stdin closed: rosbag reads keys from it).

    With ``wait_for_subscribers`` the playback begins once every node that subscribes to
    one of the bag's topics (or /clock) is connected to the player (see ``player``).
    """
    child = player(path, *options, wait_for_subscribers=wait_for_subscribers)
    try:
        status = child.wait(timeout)
        if status != 0:
            raise AssertionError('rosbag play %s ended with %s: %s'
                                 % (path, status, child.stderr_text()[-500:]))
    finally:
        child.stop()


def player(path, *options, wait_for_subscribers=True):
    """Start ``rosbag play --clock`` (e.g. with --loop) as a child process; return it.

    With ``wait_for_subscribers`` it starts paused and goes on once every node that
    subscribes to one of the bag's topics (or /clock) is connected to it, so that the
    nodes under test hear everything (graph.resume_when_connected).
    """
    command = ['rosbag', 'play', '--clock', '--quiet']
    if wait_for_subscribers:
        command.append('--pause')
    child = ChildProcess(command + list(options) + [path])
    if wait_for_subscribers:
        with rosbag.Bag(path) as bag:
            topics = sorted(bag.get_type_and_topic_info()[1]) + ['/clock']
        try:
            graph.resume_when_connected(child, topics)
        except BaseException:
            child.stop()
            raise
    return child
