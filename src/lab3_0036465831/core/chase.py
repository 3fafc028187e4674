"""Turtle chase statistics (Task 1): covered distance, session duration, distance to target.

genpy messages and plain numbers in, numbers out; no rospy, no bag I/O.
"""
import math
from typing import Dict, List, Optional, Sequence, Tuple

import genpy

from lab3_0036465831.errors import Lab3Error

#: turtlesim's world: a 500-pixel canvas at 45 pixels per unit, (500 - 1) / 45 wide.
TURTLESIM_WORLD_SIZE = 499.0 / 45.0
#: Fields that lead from a message to the one holding ``x`` and ``y``: PoseStamped.pose,
#: Odometry.pose.pose, Pose.position, PointStamped.point.
_POSE_FIELDS = ('pose', 'position', 'point')
_NUMBERS = {'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16', 'int32', 'uint32',
            'int64', 'uint64'}


class PoseReader:
    """Read the planar position (x, y) of the pose messages on one topic of a bag.

    A message has a position when it has numeric fields ``x`` and ``y`` (turtlesim/Pose,
    geometry_msgs/Point, Pose2D), or holds such a message under ``pose``, ``position`` or
    ``point`` (geometry_msgs/Pose, PoseStamped, PointStamped, nav_msgs/Odometry).
    """

    def __init__(self, bag: str, topic: str, one_type: bool = False) -> None:
        """Read the messages of ``topic``; with ``one_type``, refuse a second message type."""
        self._bag, self._topic, self._one_type = bag, topic, one_type
        self._paths: Dict[tuple, List[str]] = {}  # (type, md5sum) -> the fields to x and y

    def __call__(self, message) -> Tuple[float, float]:
        """Return the message's (x, y).

        Raises:
            Lab3Error: the message type has no position, its definition in the bag did not
                parse, or it is a second type on a topic that may carry one type only.
        """
        key = (message._type, message._md5sum)
        path = self._paths.get(key)
        if path is None:
            path = self._paths[key] = self._position_path(message)
        for field in path:
            message = getattr(message, field)
        return float(message.x), float(message.y)

    def _position_path(self, message) -> List[str]:
        if self._one_type and self._paths:
            raise Lab3Error('%s carries several message types on %s: %s' % (
                self._bag, self._topic, ', '.join(sorted({t for t, _ in self._paths}
                                                         | {message._type}))))
        if not message.__slots__:  # rosbag's stand-in for a definition it could not parse
            raise Lab3Error('%s: the definition of %s on %s in the bag does not parse'
                            % (self._bag, message._type, self._topic))
        path: List[str] = []
        inner = message
        while not all(dict(zip(inner.__slots__, inner._slot_types)).get(name) in _NUMBERS
                      for name in ('x', 'y')):
            field = next((name for name in _POSE_FIELDS
                          if isinstance(getattr(inner, name, None), genpy.Message)), None)
            if field is None:
                raise Lab3Error('topic %s carries %s, which has no x and y position (nor a '
                                'pose with one)' % (self._topic, message._type))
            path.append(field)
            inner = getattr(inner, field)
        return path


class ChaseTracker:
    """Follow a chase pose by pose: the chaser's covered distance and its target.

    A pose with a non-finite x or y (NaN or inf: a damaged recording) is no position: a
    chaser pose adds no step (the next step is measured from the last finite position) and
    has no distance to the target (-1), though its record time still counts for the
    session; a target pose is ignored (the previous target stays). Both are counted.
    """

    def __init__(self) -> None:
        # Task 1 i): no chaser pose read yet; never (0, 0), which would add a step from
        # the origin to the first pose.
        self.previous_position: Optional[Tuple[float, float]] = None
        self.target_position: Optional[Tuple[float, float]] = None
        self.distance_travelled = 0.0
        self.pose_count = 0
        self.unusable_chaser_poses = 0
        self.unusable_targets = 0
        self._first_time_ns: Optional[int] = None
        self._last_time_ns: Optional[int] = None

    def add_target(self, x: float, y: float) -> None:
        """Take the latest target position (one with a non-finite x or y is ignored)."""
        if not (math.isfinite(x) and math.isfinite(y)):
            self.unusable_targets += 1
            return
        self.target_position = (x, y)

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
        if self.previous_position is not None:
            self.distance_travelled += distance(self.previous_position, (x, y))
        self.previous_position = (x, y)
        if self.target_position is None:
            return self.distance_travelled, -1.0
        return self.distance_travelled, distance((x, y), self.target_position)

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

    def warnings(self) -> List[str]:
        """Say what of the chase the statistics could not use, one line each."""
        lines = []
        counts = [_poses(count, role) for count, role in (
            (self.unusable_chaser_poses, 'chaser'), (self.unusable_targets, 'target')) if count]
        if counts:
            total = self.unusable_chaser_poses + self.unusable_targets
            lines.append('%s with a non-finite x or y (NaN or inf) %s left out of the '
                         'statistics' % (' and '.join(counts), 'was' if total == 1 else 'were'))
        if self.average_velocity is None:
            lines.append('the chase session lasts 0 s (%s), so the average velocity is shown '
                         'as 0.00' % _poses(self.pose_count, 'chaser'))
        return lines


def distance(a: Tuple[float, float], b: Tuple[float, float]) -> float:
    """Return the Euclidean distance between two points.

    Written out rather than ``math.hypot``, whose last bit Python 3.10 changed: this gives
    the same bits on Noetic's Python 3.8 and on 3.11, and so the same processed bags.
    """
    dx, dy = b[0] - a[0], b[1] - a[1]
    return math.sqrt(dx * dx + dy * dy)


def _poses(count: int, role: str) -> str:
    """Return e.g. '2 chaser poses' or '1 target pose'."""
    return '%d %s pose%s' % (count, role, '' if count == 1 else 's')


def processed_bag_path(path: str) -> str:
    """Name the output bag: ``<input without .bag>_processed.bag`` beside the input."""
    return (path[:-len('.bag')] if path.endswith('.bag') else path) + '_processed.bag'


def report_lines(bag_arg: str, target_topic: str, distance: float, duration: float,
                 average_velocity: Optional[float], written: int,
                 output_path: str) -> Sequence[str]:
    """Return the lines process_turtle_chase.py prints, in the assignment's exact format.

    An undefined average velocity (a zero-length session) is shown as 0.00.
    """
    return (
        'Processing input bag: %s' % bag_arg,
        'Target pose topic: %s' % target_topic,
        'Chaser turtle statistics:',
        'Covered distance: %.2f TurtleSim units' % distance,
        'Average velocity: %.2f TurtleSim units/s' % (average_velocity or 0.0),
        'Chase session duration: %.2f s' % duration,
        'Wrote %d messages to %s' % (written, output_path),
    )
