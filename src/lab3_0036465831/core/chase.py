"""Turtle chase statistics (Task 1): covered distance, session duration, distance to target.

Plain Python and genpy message classes in, numbers out; no rospy, no bag I/O.
"""
import math
import struct
from typing import Callable, List, Optional, Sequence, Tuple

import genpy

from lab3_0036465831.errors import Lab3Error

#: Fields that lead from a message to the one holding ``x`` and ``y``: PoseStamped.pose,
#: Odometry.pose.pose, Pose.position, PointStamped.point.
_POSE_FIELDS = ('pose', 'position', 'point')
_NUMERIC_TYPES = {'float32': 'f', 'float64': 'd', 'int8': 'b', 'uint8': 'B', 'int16': 'h',
                  'uint16': 'H', 'int32': 'i', 'uint32': 'I', 'int64': 'q', 'uint64': 'Q'}

PositionReader = Callable[[bytes], Tuple[float, float]]


def _position_path(msg_class: type) -> Optional[Tuple[List[str], str, bool]]:
    """Find the fields leading to x and y: (path, x's primitive type, x and y lead the bytes)."""
    path: List[str] = []
    leading = True
    sub_class = msg_class
    while True:
        slots = list(sub_class.__slots__)
        types = list(sub_class._slot_types)
        if 'x' in slots and 'y' in slots:
            x_type = types[slots.index('x')]
            if x_type not in _NUMERIC_TYPES or types[slots.index('y')] != x_type:
                return None
            return path, x_type, leading and slots[:2] == ['x', 'y']
        field = next((name for name in _POSE_FIELDS if name in slots), None)
        if field is None:
            return None
        leading = leading and slots[0] == field
        sub_class = type(getattr(sub_class(), field))
        if not issubclass(sub_class, genpy.Message):
            return None
        path.append(field)


def position_reader(msg_class: type, topic: str) -> PositionReader:
    """Return a function that takes a serialized message and returns its planar position.

    A message has a position when it has numeric fields ``x`` and ``y`` (turtlesim/Pose,
    geometry_msgs/Point, Pose2D), or holds such a message under ``pose``, ``position`` or
    ``point`` (geometry_msgs/Pose, PoseStamped, PointStamped, nav_msgs/Odometry).

    Args:
        msg_class: the genpy class of the messages.
        topic: their topic, for the error message.

    Raises:
        Lab3Error: the type has no position.
    """
    found = _position_path(msg_class)
    if found is None:
        raise Lab3Error('topic %s carries %s, which has no x and y position (nor a pose '
                        'with one)' % (topic, msg_class._type))
    path, x_type, leading = found
    if leading:
        # x and y are the first bytes of the message: read them without deserializing.
        unpack_xy = struct.Struct('<2' + _NUMERIC_TYPES[x_type]).unpack_from

        def read_leading(data: bytes) -> Tuple[float, float]:
            try:
                x, y = unpack_xy(data)
            except struct.error as err:
                raise Lab3Error('a message on %s is too short to be a %s'
                                % (topic, msg_class._type)) from err
            return float(x), float(y)
        return read_leading

    def read_deserialized(data: bytes) -> Tuple[float, float]:
        try:
            message = msg_class().deserialize(data)
        except (genpy.DeserializationError, struct.error, ValueError) as err:
            raise Lab3Error('cannot decode a %s message on %s: %s'
                            % (msg_class._type, topic, err)) from err
        for field in path:
            message = getattr(message, field)
        return float(message.x), float(message.y)
    return read_deserialized


class ChaseTracker:
    """Follow a chase message by message: the chaser's covered distance and its target.

    Task 1 i): the distance starts from no position (None), never from (0, 0), so there is
    no jump from the origin to the first pose.

    A pose with a non-finite x or y (NaN or inf: a damaged recording) is no position: a
    chaser pose adds no step (the next step is measured from the last finite position) and
    has no distance to the target (-1), though its record time still counts for the
    session; a target pose is ignored (the previous target stays). Both are counted.
    """

    def __init__(self) -> None:
        self.distance_travelled = 0.0
        self.pose_count = 0
        self._last_position: Optional[Tuple[float, float]] = None
        self._target: Optional[Tuple[float, float]] = None
        self._first_time_ns: Optional[int] = None
        self._last_time_ns: Optional[int] = None
        self.unusable_chaser_poses = 0
        self.unusable_targets = 0

    def add_target(self, x: float, y: float) -> None:
        """Take the latest target position (one with a non-finite x or y is ignored)."""
        if not (math.isfinite(x) and math.isfinite(y)):
            self.unusable_targets += 1
            return
        self._target = (x, y)

    def add_chaser(self, x: float, y: float, time_ns: int) -> Tuple[float, float]:
        """Take a chaser pose recorded at ``time_ns``.

        Returns:
            (distance travelled so far, distance to the last target or -1 if none yet).
        """
        if self._first_time_ns is None:
            self._first_time_ns = time_ns
        self._last_time_ns = time_ns
        self.pose_count += 1
        if not (math.isfinite(x) and math.isfinite(y)):
            self.unusable_chaser_poses += 1
            return self.distance_travelled, -1.0
        if self._last_position is not None:
            self.distance_travelled += math.hypot(x - self._last_position[0],
                                                  y - self._last_position[1])
        self._last_position = (x, y)
        if self._target is None:
            return self.distance_travelled, -1.0
        return self.distance_travelled, math.hypot(self._target[0] - x, self._target[1] - y)

    @property
    def duration(self) -> float:
        """Seconds between the record times of the first and last chaser pose (0 if none)."""
        if self._first_time_ns is None:
            return 0.0
        return (self._last_time_ns - self._first_time_ns) * 1e-9

    @property
    def average_velocity(self) -> Optional[float]:
        """Covered distance over the session duration; None when the duration is 0."""
        duration = self.duration
        if duration <= 0.0:
            return None
        return self.distance_travelled / duration


def processed_bag_path(path: str) -> str:
    """Name the output bag: ``<input without .bag>_processed.bag`` beside the input.

    A recording that ``rosbag record`` did not get to close is ``NAME.bag.active``; its
    processed bag is ``NAME_processed.bag`` too.
    """
    for suffix in ('.bag.active', '.bag'):
        if path.endswith(suffix):
            return path[:-len(suffix)] + '_processed.bag'
    return path + '_processed.bag'


def report_lines(bag_arg: str, target_topic: str, distance: float, duration: float,
                 average_velocity: Optional[float], written: int,
                 output_path: str) -> Sequence[str]:
    """Return the lines process_turtle_chase.py prints, in the assignment's exact format.

    An undefined average velocity (a zero-length session) is shown as 0.00.
    """
    velocity = 0.0 if average_velocity is None else average_velocity
    return (
        'Processing input bag: %s' % bag_arg,
        'Target pose topic: %s' % target_topic,
        'Chaser turtle statistics:',
        'Covered distance: %.2f TurtleSim units' % distance,
        'Average velocity: %.2f TurtleSim units/s' % velocity,
        'Chase session duration: %.2f s' % duration,
        'Wrote %d messages to %s' % (written, output_path),
    )
