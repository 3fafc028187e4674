"""Building visualization_msgs/Marker messages of points quickly (no rospy needed).

Making the geometry_msgs/Point objects is the only per-point Python work of the laser
nodes. ``Point(x, y, z)`` goes through genpy's generic keyword/positional constructor;
making the object with ``Point.__new__`` and setting its three slots directly gives the
same message several times faster (see bench/bench_laserscan.py).
"""
from typing import List, Sequence

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker


def points_from_xy(x: np.ndarray, y: np.ndarray) -> List[Point]:
    """Return a new geometry_msgs/Point (z = 0) for each pair of coordinates.

    Every Point is a distinct object (Task 2 g)'s note on reusing messages applies here).

    Args:
        x, y: equal-length float arrays or sequences (m).

    Returns:
        A list of Points, in order.
    """
    new_point = Point.__new__
    points = []
    append = points.append
    for point_x, point_y in zip(np.asarray(x, dtype=np.float64).tolist(),
                                np.asarray(y, dtype=np.float64).tolist()):
        point = new_point(Point)
        point.x = point_x
        point.y = point_y
        point.z = 0.0
        append(point)
    return points


def xy_from_points(points: Sequence[Point]) -> np.ndarray:
    """Return an (N, 2) float64 array of the x and y of the points (for tests and tools)."""
    return np.array([(point.x, point.y) for point in points], dtype=np.float64).reshape(-1, 2)


def make_points_marker(scale: float, color: Sequence[float], namespace: str = 'points',
                       marker_id: int = 0) -> Marker:
    """Return a POINTS marker with its constant fields set; header and points left empty.

    Args:
        scale: width and height of each point (m).
        color: (r, g, b, a) in 0..1.
        namespace: the marker namespace.
        marker_id: the marker id within the namespace.

    Returns:
        The Marker, pose identity, action ADD.
    """
    marker = Marker()
    marker.ns = namespace
    marker.id = marker_id
    marker.type = Marker.POINTS
    marker.action = Marker.ADD
    marker.pose.orientation.w = 1.0
    marker.scale.x = scale
    marker.scale.y = scale
    marker.color = ColorRGBA(*color)
    marker.points = []
    return marker
