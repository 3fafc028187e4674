"""nav_msgs/OccupancyGrid messages of an occupancy grid map, and the live node's grid.

:class:`LiveGrid` is what laserscan_to_points.py adds to its map of points when
``~grid_resolution`` is set: the processed scans go into an
:class:`~lab3_0036465831.core.occupancy_grid.OccupancyGridMap`, and a message is due at most
every ``period`` of the scans' own stamps (sim time; no timer), so a replay at any rate gives
the same messages.
"""
from __future__ import annotations

from typing import Optional

import genpy
import numpy as np
from nav_msgs.msg import OccupancyGrid

from lab3_0036465831.core.occupancy_grid import (DEFAULT_CLEAR_RANGE, GridInfo,
                                                 OccupancyGridMap, crop_to_known)
from lab3_0036465831.core.planar import Pose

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
