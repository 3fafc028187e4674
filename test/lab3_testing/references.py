"""What the nodes must publish, computed independently of the package's library.

tf2 itself places things (a Buffer filled with the bag's transforms; tf2_geometry_msgs
transforms points), the projection of a scan is a per-beam loop, and laser_geometry gives
what RViz's LaserScan display draws.
"""
import math

import numpy as np
import rospy
import tf2_geometry_msgs
import tf2_ros
from geometry_msgs.msg import PointStamped, TransformStamped

from lab3_0036465831.ros_io.markers import xy_from_points
from lab3_testing.bags import read_messages


def clean_transform(transform):
    """Copy a transform read from a bag (maybe of a dynamic type, maybe with '/' ids)."""
    clean = TransformStamped()
    clean.header.stamp = rospy.Time(transform.header.stamp.secs, transform.header.stamp.nsecs)
    clean.header.frame_id = transform.header.frame_id.lstrip('/')
    clean.child_frame_id = transform.child_frame_id.lstrip('/')
    for axis in 'xyz':
        setattr(clean.transform.translation, axis,
                getattr(transform.transform.translation, axis))
    for axis in 'xyzw':
        setattr(clean.transform.rotation, axis, getattr(transform.transform.rotation, axis))
    return clean


def reference_buffer(path, start=None, end=None):
    """Return a tf2 Buffer holding every transform of a bag (/tf and /tf_static).

    Args:
        path: the bag.
        start, end: only /tf recorded in [start, end] (rospy.Time), e.g. a played window.
    """
    buffer = tf2_ros.Buffer(cache_time=rospy.Duration(1e6), debug=False)
    for topic, message, when in read_messages(path, ['/tf', '/tf_static']):
        static = topic == '/tf_static'
        if not static and ((start is not None and when < start)
                           or (end is not None and when > end)):
            continue
        for transform in message.transforms:
            if static:
                buffer.set_transform_static(clean_transform(transform), 'reference')
            else:
                buffer.set_transform(clean_transform(transform), 'reference')
    return buffer


def tf_parents(path):
    """Return {child: parent} of every transform in a bag's /tf and /tf_static."""
    parents = {}
    for _, message, _ in read_messages(path, ['/tf', '/tf_static']):
        for transform in message.transforms:
            parents[transform.child_frame_id.lstrip('/')] = transform.header.frame_id.lstrip('/')
    return parents


def chain_of(frame, path):
    """Return ``frame`` and its ancestors in a bag's tf tree, leaf first."""
    parents = tf_parents(path)
    chain = [frame]
    while chain[-1] in parents and parents[chain[-1]] not in chain:
        chain.append(parents[chain[-1]])
    return chain


def position(buffer, fixed_frame, frame, stamp):
    """Return (x, y, z) of ``frame``'s origin in ``fixed_frame`` at ``stamp``."""
    translation = buffer.lookup_transform(fixed_frame, frame, stamp).transform.translation
    return (translation.x, translation.y, translation.z)


def reference_projection(scan):
    """Return the (N, 2) laser-frame points of a scan, one beam at a time.

    A beam is kept when its range is finite, not 0, at least range_min and below range_max
    (what RViz's LaserScan display draws; the assignment drops the no-return zeros).
    """
    points = []
    for index, value in enumerate(scan.ranges):
        if math.isfinite(value) and value != 0.0 and scan.range_min <= value < scan.range_max:
            angle = scan.angle_min + index * scan.angle_increment
            if math.isfinite(angle):  # a NaN/inf angle makes a point nothing can draw
                points.append((value * math.cos(angle), value * math.sin(angle)))
    return np.array(points, dtype=np.float64).reshape(-1, 2)


def laser_geometry_projection(scan):
    """Return the (N, 2) points laser_geometry (RViz's LaserScan display rule) makes."""
    from laser_geometry import LaserProjection
    from sensor_msgs import point_cloud2
    cloud = LaserProjection().projectLaser(scan)
    return np.array([p[:2] for p in point_cloud2.read_points(cloud, ('x', 'y'))],
                    dtype=np.float64).reshape(-1, 2)


def laser_pose(buffer, fixed_frame, scan):
    """Return tf2's transform fixed_frame <- scan frame at the scan's stamp, as a tuple
    (x, y, z, qx, qy, qz, qw) and the TransformStamped itself."""
    transform = buffer.lookup_transform(fixed_frame, scan.header.frame_id.lstrip('/'),
                                        scan.header.stamp)
    t = transform.transform
    return (t.translation.x, t.translation.y, t.translation.z,
            t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w), transform


def reference_fixed_points(buffer, fixed_frame, scan):
    """Return the scan's (N, 2) points in the fixed frame, via tf2 at the scan stamp, and
    the laser's pose (see laser_pose)."""
    pose, transform = laser_pose(buffer, fixed_frame, scan)
    out = []
    for x, y in reference_projection(scan):
        point = PointStamped()
        point.header = scan.header
        point.point.x = x
        point.point.y = y
        result = tf2_geometry_msgs.do_transform_point(point, transform).point
        out.append((result.x, result.y))
    return np.array(out, dtype=np.float64).reshape(-1, 2), pose


def placeable(buffer, fixed_frame, scan):
    """Return whether tf2 can place the scan in the fixed frame at its stamp."""
    try:
        laser_pose(buffer, fixed_frame, scan)
    except tf2_ros.TransformException:
        return False
    return True


def marker_xy(marker):
    """Return the (N, 2) x, y of a marker's points."""
    return xy_from_points(marker.points)


def xyz(vector):
    """Return (x, y, z) of a Point or Vector3."""
    return (vector.x, vector.y, vector.z)


def latest_common_time(tf_messages, chain):
    """Return the stamp tf2 answers a Time() lookup along ``chain`` with, once it holds
    ``tf_messages`` (TFMessage-like): the oldest of the chain's links' latest stamps.

    Returns None while some dynamic link of the chain has not been heard.
    """
    latest = {}
    for message in tf_messages:
        for transform in message.transforms:
            child = transform.child_frame_id.lstrip('/')
            if child in chain[:-1]:
                stamp = rospy.Time(transform.header.stamp.secs, transform.header.stamp.nsecs)
                latest[child] = max(stamp, latest.get(child, stamp))
    return min(latest.values()) if latest else None
