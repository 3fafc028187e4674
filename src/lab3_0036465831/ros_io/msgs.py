"""Building the messages and connection headers the package writes; reading raw markers.

The FER mission, the CARMEN import, the chase recordings and the tests' own bags all write
laser scans, planar transforms and latched topics; they build them here. No rospy: stamps
are ``genpy.Time`` (``rospy.Time`` is a subclass and works as well).

The live node's occupancy grid (:class:`LiveGrid`) is built here too: laserscan_to_points.py
adds its processed scans to it when ``~grid_resolution`` is set, and a nav_msgs/OccupancyGrid
is due at most every ``period`` of the scans' own stamps (sim time; no timer), so a replay
at any rate gives the same messages.

Tools that watch the nodes' markers subscribe with ``rospy.AnyMsg`` and read the few fields
they need straight from the serialized bytes: deserializing a map of 10^5 points in Python
on every update would take more CPU than the nodes they watch.
"""
from __future__ import annotations

import struct
from typing import Dict, Optional, Sequence, Tuple

import genpy
import numpy as np
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import LaserScan

from lab3_0036465831.core.occupancy_grid import (DEFAULT_CLEAR_RANGE, GridInfo,
                                                 OccupancyGridMap, crop_to_known)
from lab3_0036465831.core.planar import Pose
from lab3_0036465831.geometry import quaternion_from_yaw, wrap_angle


def connection_header(topic: str, message_class, callerid: str,
                      latching: bool = False) -> Dict[str, str]:
    """Return the full connection header ``rosbag record`` stores for a publisher of a topic.

    ``rosbag play`` re-latches a topic only when its connection header says
    ``latching: 1``, and then it needs the whole header (type, md5sum, message definition,
    caller id), not just that field: a header without them is played unlatched.

    Args:
        topic: the topic, as recorded (with its leading '/').
        message_class: the message class (``_type``, ``_md5sum``, ``_full_text``).
        callerid: the publishing node, as the recorder names it.
        latching: whether the publisher latches (``/tf_static``, a map).

    Returns:
        The header as rosbag's ``Bag.write(..., connection_header=...)`` takes it.
    """
    return {
        'topic': topic,
        'type': message_class._type,
        'md5sum': message_class._md5sum,
        'message_definition': message_class._full_text,
        'callerid': callerid,
        'latching': '1' if latching else '0',
    }


def planar_transform(stamp, parent: str, child: str, x: float, y: float, z: float,
                     yaw: float) -> TransformStamped:
    """Return a geometry_msgs/TransformStamped of a planar pose (yaw about z).

    The yaw is wrapped to [-pi, pi), so the quaternion's w is never negative.

    Args:
        stamp: the header stamp (a genpy or rospy Time).
        parent, child: the frame ids.
        x, y, z: the translation (m).
        yaw: the rotation about z (rad).
    """
    transform = TransformStamped()
    transform.header.stamp = stamp
    transform.header.frame_id = parent
    transform.child_frame_id = child
    translation = transform.transform.translation
    translation.x, translation.y, translation.z = x, y, z
    rotation = transform.transform.rotation
    rotation.x, rotation.y, rotation.z, rotation.w = quaternion_from_yaw(wrap_angle(yaw))
    return transform


def laser_scan(stamp, frame_id: str, ranges: Sequence[float], angle_min: float,
               angle_increment: float, range_min: float, range_max: float,
               time_increment: float = 0.0, scan_time: float = 0.0,
               seq: int = 0) -> LaserScan:
    """Return a sensor_msgs/LaserScan of the given beams; ``angle_max`` follows from them.

    Args:
        stamp: the header stamp (a genpy or rospy Time).
        frame_id: the laser's frame.
        ranges: the readings (m), a sequence or array; NaN and inf are kept as they are.
        angle_min, angle_increment: the first beam's angle and the spacing (rad).
        range_min, range_max: the valid range (m).
        time_increment, scan_time: the sensor's timing (s).
        seq: the header's sequence number.

    Returns:
        The scan, ``angle_max = angle_min + (len(ranges) - 1) * angle_increment``, no
        intensities.
    """
    values = np.asarray(ranges, dtype=np.float64).reshape(-1)
    scan = LaserScan()
    scan.header.seq = seq
    scan.header.stamp = stamp
    scan.header.frame_id = frame_id
    scan.angle_min = angle_min
    scan.angle_max = angle_min + (values.size - 1) * angle_increment
    scan.angle_increment = angle_increment
    scan.time_increment = time_increment
    scan.scan_time = scan_time
    scan.range_min = range_min
    scan.range_max = range_max
    scan.ranges = values.tolist()
    return scan


# At most two grids a second (of sim time): a grid can be megabytes.
DEFAULT_PERIOD = genpy.Duration(0, 500000000)


def grid_message(values: np.ndarray, info: GridInfo, frame_id: str, stamp,
                 message_class=OccupancyGrid):
    """Return an OccupancyGrid of occupancy values (row 0 the lowest y).

    Args:
        values: (rows, cols) int8 values, 0..100 and -1.
        info: the grid's placement (its origin has no rotation).
        frame_id: the grid's frame.
        stamp: the header stamp and map_load_time.
        message_class: OccupancyGrid, or its numpy variant (``rospy.numpy_msg``), whose
            ``data`` is then the int8 array itself (fast to serialize).
    """
    message = message_class()
    message.header.frame_id = frame_id
    message.header.stamp = stamp
    message.info.map_load_time = stamp
    message.info.resolution = info.resolution
    message.info.width = info.cols
    message.info.height = info.rows
    message.info.origin.position.x = info.x0
    message.info.origin.position.y = info.y0
    message.info.origin.orientation.w = 1.0
    data = np.ascontiguousarray(values, dtype=np.int8).ravel()
    message.data = data if message_class is not OccupancyGrid else data.tolist()
    return message


class LiveGrid:
    """The occupancy grid of a node's processed scans, published at most every ``period``.

    Attributes:
        grid: the map.
        frame_id: the fixed frame (the messages' frame).
    """

    def __init__(self, resolution: float, frame_id: str, message_class=OccupancyGrid,
                 period: genpy.Duration = DEFAULT_PERIOD,
                 clear_range: float = DEFAULT_CLEAR_RANGE) -> None:
        """Create an empty grid.

        Args:
            resolution: cell size (m).
            frame_id: the fixed frame.
            message_class: the message class built (see :func:`grid_message`).
            period: the least time between two messages, by the scans' stamps.
            clear_range: how far a beam without a return clears (m).
        """
        self.grid = OccupancyGridMap(resolution, clear_range)
        self.frame_id = frame_id
        self._message_class = message_class
        self._period = period
        self._last_stamp = None

    def clear(self) -> None:
        """Start over (the playback was restarted)."""
        self.grid.clear()
        self._last_stamp = None

    def add(self, scan, pose: Pose) -> Optional[object]:
        """Add a processed sensor_msgs/LaserScan taken at ``pose`` (the laser in the frame).

        Returns:
            The OccupancyGrid to publish when one is due, else None.
        """
        self.grid.add_scan(scan.ranges, scan.angle_min, scan.angle_increment,
                           scan.range_min, scan.range_max, pose)
        stamp = scan.header.stamp
        if self._last_stamp is not None and stamp - self._last_stamp < self._period:
            return None
        if self.grid.scans == 0:
            return None
        self._last_stamp = stamp
        values, info = crop_to_known(self.grid.occupancy(), self.grid.info())
        return grid_message(values, info, self.frame_id, stamp, self._message_class)


def header_stamp(buff: bytes) -> Tuple[int, int]:
    """Return (secs, nsecs) of the header stamp of a serialized message that starts with one.
    """
    return struct.unpack_from('<II', buff, 4)


def marker_points(buff: bytes) -> np.ndarray:
    """Return the (N, 3) float64 points of a serialized visualization_msgs/Marker."""
    offset = 12                                     # header seq, stamp
    for _ in range(2):                              # header.frame_id, ns
        (length,) = struct.unpack_from('<I', buff, offset)
        offset += 4 + length
    # id, type, action; pose and scale; color; lifetime; frame_locked
    offset += 3 * 4 + 10 * 8 + 4 * 4 + 2 * 4 + 1
    (count,) = struct.unpack_from('<I', buff, offset)
    offset += 4
    return np.frombuffer(buff, '<f8', count * 3, offset).reshape(count, 3)
