"""ros_io.markers: ArrayMarker writes exactly genpy's bytes; PointArray behaves as the list."""
import copy
import pickle
from io import BytesIO

import genpy
import numpy as np
import pytest
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker

from lab3_0036465831.ros_io.markers import (ArrayMarker, PointArray, make_points_marker,
                                            xy_from_points)


def _serialized(message):
    buffer = BytesIO()
    message.serialize(buffer)
    return buffer.getvalue()


def _random_fields(marker, rng):
    """Fill every field but the points with random values of the right types."""
    marker.header.seq = int(rng.integers(0, 2**32))
    marker.header.stamp = genpy.Time(int(rng.integers(0, 2**32)), int(rng.integers(0, 10**9)))
    marker.header.frame_id = rng.choice(['map', '/odom', '', 'laser_\u00e9', 'x' * 300])
    marker.ns = rng.choice(['', 'points', 'ns/\u4e2d'])
    marker.id = int(rng.integers(-2**31, 2**31))
    marker.type = int(rng.integers(0, 12))
    marker.action = int(rng.integers(0, 4))
    for field in (marker.pose.position, marker.scale):
        field.x, field.y, field.z = rng.normal(size=3).tolist()
    q = rng.normal(size=4)
    (marker.pose.orientation.x, marker.pose.orientation.y, marker.pose.orientation.z,
     marker.pose.orientation.w) = q.tolist()
    marker.color = ColorRGBA(*rng.random(4).tolist())
    marker.lifetime = genpy.Duration(int(rng.integers(-100, 100)), int(rng.integers(0, 10**9)))
    marker.frame_locked = bool(rng.integers(0, 2))
    marker.colors = [ColorRGBA(*rng.random(4).tolist())
                     for _ in range(int(rng.integers(0, 3)))]
    marker.text = rng.choice(['', 'hello', '\u00fc\u00f1\u00ee'])
    marker.mesh_resource = rng.choice(['', 'package://x/mesh.dae'])
    marker.mesh_use_embedded_materials = bool(rng.integers(0, 2))


def _pair(xyz, rng):
    """Return a genpy Marker and an ArrayMarker with the same random fields and points."""
    reference, fast = Marker(), ArrayMarker()
    _random_fields(reference, np.random.default_rng(rng.integers(0, 2**32)))
    for name in Marker.__slots__:
        if name != 'points':
            setattr(fast, name, copy.deepcopy(getattr(reference, name)))
    reference.points = [Point(*row) for row in xyz.tolist()]
    fast.points.extend_xyz(xyz)
    return reference, fast


@pytest.mark.parametrize('count', [0, 1, 2, 3, 1042, 200000])
@pytest.mark.parametrize('seed', [1, 2, 3])
def test_bytes_equal_genpy_for_random_markers(count, seed):
    rng = np.random.default_rng(seed * 1000 + count)
    xyz = rng.normal(scale=50.0, size=(count, 3))
    reference, fast = _pair(xyz, rng)
    assert _serialized(fast) == _serialized(reference)


def test_bytes_equal_genpy_for_extreme_values():
    values = [0.0, -0.0, 1e-310, -1e308, 1.7976931348623157e308, float('inf'), -float('inf'),
              float('nan'), 2.0**-1074, 123456789.123456789]
    xyz = np.array(values * 3, dtype=np.float64).reshape(-1, 3)
    reference, fast = _pair(xyz, np.random.default_rng(7))
    assert _serialized(fast) == _serialized(reference)


def test_bytes_equal_genpy_for_default_and_points_marker():
    assert _serialized(ArrayMarker()) == _serialized(Marker())
    fast = make_points_marker(0.08, (0.0, 0.8, 0.3, 1.0))
    fast.points.extend_xy(np.array([1.0, 2.0]), np.array([-3.0, 4.5]))
    reference = Marker()
    for name in Marker.__slots__:
        setattr(reference, name, getattr(fast, name))
    reference.points = [Point(1.0, -3.0, 0.0), Point(2.0, 4.5, 0.0)]
    assert _serialized(fast) == _serialized(reference)
    assert reference.type == Marker.POINTS and reference.colors == []


def test_after_appends_deletes_and_clears_the_bytes_follow_the_list():
    rng = np.random.default_rng(11)
    fast, reference = ArrayMarker(), Marker()
    for step in range(60):
        xyz = rng.normal(size=(int(rng.integers(0, 400)), 3))
        fast.points.extend_xyz(xyz)
        reference.points.extend(Point(*row) for row in xyz.tolist())
        if step % 7 == 3:
            drop = int(rng.integers(0, len(reference.points) + 1))
            del fast.points[:drop]
            del reference.points[:drop]
        if step == 40:
            fast.points.clear()
            reference.points.clear()
        point = Point(*rng.normal(size=3).tolist())
        fast.points.append(point)
        reference.points.append(point)
        assert _serialized(fast) == _serialized(reference)
        assert len(fast.points) == len(reference.points)


def test_subscribers_read_a_normal_marker():
    fast = make_points_marker(0.05, (1.0, 0.0, 0.0, 1.0))
    fast.header.frame_id = 'map'
    fast.points.extend_xy(np.array([1.5, -2.0]), np.array([0.25, 3.0]))
    decoded = Marker().deserialize(_serialized(fast))
    assert type(decoded) is Marker and ArrayMarker._md5sum == Marker._md5sum
    assert ArrayMarker._type == 'visualization_msgs/Marker'
    assert decoded.points == [Point(1.5, 0.25, 0.0), Point(-2.0, 3.0, 0.0)]
    assert decoded.header.frame_id == 'map' and decoded.pose.orientation.w == 1.0
    assert xy_from_points(decoded.points).tolist() == [[1.5, 0.25], [-2.0, 3.0]]
    assert xy_from_points(fast.points).tolist() == [[1.5, 0.25], [-2.0, 3.0]]
    # Read back into an ArrayMarker too (genpy's own deserialize, through the adapter).
    again = ArrayMarker().deserialize(_serialized(fast))
    assert isinstance(again.points, PointArray) and again.points == fast.points
    assert again == decoded and decoded == again


def test_point_array_is_used_like_the_point_list():
    points = PointArray([Point(1.0, 2.0, 3.0)])
    assert len(points) == 1 and points
    points.append(Point(4.0, 5.0, 6.0))
    points.extend([Point(7.0, 8.0, 9.0)])
    assert points[-1] == Point(7.0, 8.0, 9.0) and points[0].x == 1.0
    assert points[1:] == [Point(4.0, 5.0, 6.0), Point(7.0, 8.0, 9.0)]
    assert list(points) == [Point(1.0, 2.0, 3.0), Point(4.0, 5.0, 6.0), Point(7.0, 8.0, 9.0)]
    assert points[0] is not points[0]  # a new Point on every read
    read = points[0]
    read.x = 99.0
    assert points[0].x == 1.0
    del points[1]
    assert points == [Point(1.0, 2.0, 3.0), Point(7.0, 8.0, 9.0)]
    assert points != [Point(1.0, 2.0, 3.0)]
    with pytest.raises(IndexError):
        points[5]
    with pytest.raises(ValueError, match='differ in length'):
        points.extend_xy(np.zeros(2), np.zeros(3))
    points.clear()
    assert len(points) == 0 and not points and points == []
    assert xy_from_points(points).shape == (0, 2) and xy_from_points([]).shape == (0, 2)


def test_assigning_a_list_copies_it_and_a_point_array_is_kept():
    marker = ArrayMarker()
    marker.points = [Point(1.0, 2.0, 0.0)]
    assert isinstance(marker.points, PointArray) and marker.points == [Point(1.0, 2.0, 0.0)]
    shared = PointArray()
    marker.points = shared
    assert marker.points is shared
    kwargs = ArrayMarker(points=[Point(0.0, 1.0, 2.0)], ns='n')
    assert kwargs.points == [Point(0.0, 1.0, 2.0)] and kwargs.ns == 'n'


def test_growth_is_amortised_and_front_deletion_is_cheap():
    points = PointArray()
    capacities = set()
    for _ in range(5000):
        points.extend_xy(np.ones(100), np.zeros(100))
        capacities.add(len(points._rows))
    assert len(points) == 500000
    assert len(capacities) <= 20  # doubling, not one allocation per append
    bounded = PointArray()
    for index in range(3000):
        bounded.extend_xy(np.full(100, float(index)), np.zeros(100))
        if len(bounded) > 10000:
            del bounded[:len(bounded) - 10000]
    assert len(bounded) == 10000 and len(bounded._rows) <= 4 * 10000
    assert bounded[0].x == 2900.0 and bounded[-1].x == 2999.0


def test_copy_and_pickle_keep_the_points():
    marker = make_points_marker(0.1, (0.0, 0.0, 1.0, 1.0))
    marker.points.extend_xy(np.arange(5.0), np.arange(5.0) * 2)
    for clone in (copy.deepcopy(marker), pickle.loads(pickle.dumps(marker))):
        assert clone.points == marker.points and clone.points is not marker.points
        assert _serialized(clone) == _serialized(marker)


def test_a_bad_field_is_a_serialization_error_as_with_genpy():
    for message in (Marker(), ArrayMarker()):
        message.id = 'not an int'
        with pytest.raises(genpy.SerializationError):
            _serialized(message)
