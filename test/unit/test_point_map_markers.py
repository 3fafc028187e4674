"""ros_io.markers: the fast Point list is a real, distinct Point list."""
from io import BytesIO

import numpy as np
from geometry_msgs.msg import Point
from visualization_msgs.msg import Marker

from lab3_0036465831.ros_io.markers import make_points_marker, points_from_xy, xy_from_points


def test_points_are_distinct_real_points_that_serialise():
    points = points_from_xy(np.array([1.5, -2.0]), np.array([0.25, 3.0]))
    assert [type(p) for p in points] == [Point, Point]
    assert points[0] is not points[1]
    assert (points[1].x, points[1].y, points[1].z) == (-2.0, 3.0, 0.0)
    marker = make_points_marker(0.05, (1.0, 0.0, 0.0, 1.0))
    marker.points = points
    buffer = BytesIO()
    marker.serialize(buffer)
    decoded = Marker().deserialize(buffer.getvalue())
    assert decoded.type == Marker.POINTS and decoded.pose.orientation.w == 1.0
    assert decoded.points == [Point(1.5, 0.25, 0.0), Point(-2.0, 3.0, 0.0)]
    assert xy_from_points(decoded.points).tolist() == [[1.5, 0.25], [-2.0, 3.0]]


def test_empty():
    assert points_from_xy(np.empty(0), np.empty(0)) == []
    assert xy_from_points([]).shape == (0, 2)
