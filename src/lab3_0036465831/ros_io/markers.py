"""visualization_msgs/Marker messages whose points are one numpy array (no rospy needed).

genpy's Marker keeps ``points`` as a list of geometry_msgs/Point and serialises it one
Python call per point; a scan of a thousand points then costs far more in messages than in
maths, and a map of a million points takes seconds to publish. ``ArrayMarker`` is a Marker
whose ``points`` is a ``PointArray``: the points held as one growing (N, 3) float64 array,
used like the list (``append``, ``extend``, ``clear``, ``len``, indexing, ``del [:k]``), and
written in one block by ``serialize``. The bytes are exactly those genpy writes for the same
fields, so every subscriber (RViz, ``rostopic echo``, a rospy node) receives a normal Marker.
"""
import struct
from typing import Iterable, Sequence

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker

from lab3_0036465831.ros_io.wire import (BOOL, LENGTH, check_fields, write_block, write_header,
                                         write_string)

# The wire layout of visualization_msgs/Marker, as genpy's generated serialize writes it.
_FIXED = struct.Struct('<3i10d4f2iB')  # id ... frame_locked
_COLOR = struct.Struct('<4f')
# One point is three little-endian float64 (geometry_msgs/Point).
_POINT_DTYPE = np.dtype('<f8')
_MIN_CAPACITY = 64

# The storage slot of Marker.points, under ArrayMarker's ``points`` property.
_POINTS_SLOT = Marker.__dict__['points']


class PointArray:
    """The points of a marker as one growing (N, 3) float64 array, used like a Point list.

    Appending is amortised O(1) per point (the array doubles when full) and so is deleting
    from the front (``del points[:k]`` moves a start index; the rows are compacted when
    the array is next grown). Reading an element makes a new geometry_msgs/Point: changing
    it does not change the array.
    """

    __slots__ = ('_rows', '_start', '_end')

    def __init__(self, points: Iterable = ()) -> None:
        """Create the array, holding copies of ``points`` (objects with x, y and z)."""
        self._rows = np.empty((0, 3), dtype=_POINT_DTYPE)
        self._start = 0
        self._end = 0
        self.extend(points)

    @property
    def xyz(self) -> np.ndarray:
        """The points as an (N, 3) float64 view; valid until the array next changes."""
        return self._rows[self._start:self._end]

    def __len__(self) -> int:
        """Return the number of points."""
        return self._end - self._start

    def _reserve(self, extra: int) -> None:
        """Make room for ``extra`` more rows after the last one."""
        size = self._end - self._start
        if self._end + extra <= len(self._rows):
            return
        if size + extra <= len(self._rows) // 2:
            # Mostly dead rows at the front (deleted points): move the live ones down.
            self._rows[:size] = self._rows[self._start:self._end]
        else:
            rows = np.empty((max(_MIN_CAPACITY, 2 * (size + extra)), 3), dtype=_POINT_DTYPE)
            rows[:size] = self._rows[self._start:self._end]
            self._rows = rows
        self._start = 0
        self._end = size

    def append(self, point) -> None:
        """Append one point (a geometry_msgs/Point or anything with x, y and z)."""
        self._reserve(1)
        self._rows[self._end] = (point.x, point.y, point.z)
        self._end += 1

    def extend(self, points: Iterable) -> None:
        """Append points: another PointArray or an iterable of Points."""
        if isinstance(points, PointArray):
            self.extend_xyz(points.xyz)
            return
        rows = [(point.x, point.y, point.z) for point in points]
        if rows:
            self.extend_xyz(np.array(rows, dtype=_POINT_DTYPE))

    def extend_xy(self, x: np.ndarray, y: np.ndarray) -> None:
        """Append the points (x[i], y[i], 0) of two equal-length arrays."""
        count = len(x)
        if len(y) != count:
            raise ValueError('x and y differ in length: %d and %d' % (count, len(y)))
        self._reserve(count)
        block = self._rows[self._end:self._end + count]
        block[:, 0] = x
        block[:, 1] = y
        block[:, 2] = 0.0
        self._end += count

    def extend_xyz(self, xyz: np.ndarray) -> None:
        """Append the rows of an (N, 3) array of coordinates."""
        xyz = np.asarray(xyz, dtype=_POINT_DTYPE).reshape(-1, 3)
        self._reserve(len(xyz))
        self._rows[self._end:self._end + len(xyz)] = xyz
        self._end += len(xyz)

    def clear(self) -> None:
        """Remove every point (the memory is kept for the next ones)."""
        self._start = 0
        self._end = 0

    def __getitem__(self, index):
        """Return the point at ``index`` as a new Point, or a list of Points for a slice."""
        if isinstance(index, slice):
            return [Point(*row) for row in self.xyz[index].tolist()]
        return Point(*self.xyz[index].tolist())

    def __delitem__(self, index) -> None:
        """Delete points; deleting a leading slice (``del points[:k]``) costs O(1)."""
        size = len(self)
        if isinstance(index, slice):
            start, stop, step = index.indices(size)
            if step == 1 and start == 0:
                self._start += max(0, stop)
                return
        kept = np.delete(self.xyz, index, axis=0)
        self.clear()
        self.extend_xyz(kept)

    def __iter__(self):
        """Yield every point as a new Point, in order."""
        for row in self.xyz.tolist():
            yield Point(*row)

    def __eq__(self, other) -> bool:
        """Compare with another PointArray or a sequence of Points, point by point."""
        if isinstance(other, PointArray):
            return np.array_equal(self.xyz, other.xyz)
        try:
            return len(other) == len(self) and all(
                (point.x, point.y, point.z) == row
                for point, row in zip(other, map(tuple, self.xyz.tolist())))
        except (TypeError, AttributeError):
            return NotImplemented

    def __ne__(self, other) -> bool:
        """Return the opposite of ``==``."""
        equal = self.__eq__(other)
        return equal if equal is NotImplemented else not equal

    __hash__ = None  # mutable, like a list

    def __repr__(self) -> str:
        """Return the points as the list of Points they stand for."""
        return repr(list(self))


def _field_equal(mine, theirs) -> bool:
    """Compare two field values as genpy does: lists and tuples alike."""
    if isinstance(mine, (list, tuple)) and isinstance(theirs, (list, tuple)):
        return tuple(mine) == tuple(theirs)
    return bool(mine == theirs)


class ArrayMarker(Marker):
    """A visualization_msgs/Marker whose ``points`` is a PointArray, serialised as one block.

    Assigning a list of Points to ``points`` copies it into a PointArray; assigning a
    PointArray keeps that very object. Everything else is the genpy Marker: same type
    name, md5sum and wire format, so publishers, bags and subscribers treat it as one.
    It compares equal to a Marker with the same fields and points.
    """

    # No __slots__ of its own: genpy reads the fields from ``self.__slots__``, which must
    # stay Marker's list (an empty tuple here would hide it).

    @property
    def points(self) -> PointArray:
        """The marker's points (a PointArray)."""
        return _POINTS_SLOT.__get__(self, Marker)

    @points.setter
    def points(self, value) -> None:
        if value is not None and not isinstance(value, PointArray):
            value = PointArray(value)
        _POINTS_SLOT.__set__(self, value)

    def __eq__(self, other) -> bool:
        """Return whether ``other`` is a Marker with equal fields (points compared as rows)."""
        if not isinstance(other, Marker):
            return False
        return all(_field_equal(getattr(self, name), getattr(other, name))
                   for name in Marker.__slots__)

    __hash__ = None  # mutable, like every genpy message

    def serialize(self, buff) -> None:
        """Write the message into ``buff`` exactly as genpy's Marker.serialize would."""
        try:
            write_header(buff, self.header)
            write_string(buff, self.ns)
            pose, scale, color = self.pose, self.scale, self.color
            buff.write(_FIXED.pack(
                self.id, self.type, self.action,
                pose.position.x, pose.position.y, pose.position.z,
                pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w,
                scale.x, scale.y, scale.z, color.r, color.g, color.b, color.a,
                self.lifetime.secs, self.lifetime.nsecs, self.frame_locked))
            xyz = self.points.xyz
            write_block(buff, xyz, len(xyz))  # every point in one write
            buff.write(LENGTH.pack(len(self.colors)))
            for each in self.colors:
                buff.write(_COLOR.pack(each.r, each.g, each.b, each.a))
            write_string(buff, self.text)
            write_string(buff, self.mesh_resource)
            buff.write(BOOL.pack(self.mesh_use_embedded_materials))
        except (struct.error, TypeError) as err:
            self._check_types(err)

    def _check_types(self, exc=None) -> None:
        """Diagnose a serialisation error field by field (genpy's check, points as a list)."""
        check_fields(self, exc, {'points': list(self.points)})


def xy_from_points(points: Sequence[Point]) -> np.ndarray:
    """Return an (N, 2) float64 array of the x and y of the points (for tests and tools)."""
    if isinstance(points, PointArray):
        return points.xyz[:, :2].copy()
    return np.array([(point.x, point.y) for point in points], dtype=np.float64).reshape(-1, 2)


def make_points_marker(scale: float, color: Sequence[float], namespace: str = 'points',
                       marker_id: int = 0) -> ArrayMarker:
    """Return a POINTS marker with its constant fields set; header and points left empty.

    Args:
        scale: width and height of each point (m).
        color: (r, g, b, a) in 0..1.
        namespace: the marker namespace.
        marker_id: the marker id within the namespace.

    Returns:
        The ArrayMarker, pose identity, action ADD.
    """
    marker = ArrayMarker()
    marker.ns = namespace
    marker.id = marker_id
    marker.type = Marker.POINTS
    marker.action = Marker.ADD
    marker.pose.orientation.w = 1.0
    marker.scale.x = scale
    marker.scale.y = scale
    marker.color = ColorRGBA(*color)
    return marker
