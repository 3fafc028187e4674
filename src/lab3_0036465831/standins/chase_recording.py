"""Lab 2 chase recordings made without turtlesim: the chaser, the target, the recorder.

turtlesim is not packaged for Debian 12 and the Lab 2 bags are not at hand, so this module
simulates what ``rosbag record`` would have captured during a Lab 2 chase:

- turtlesim itself (:mod:`turtlesim_model`): its turtles move and publish their poses;
- the Lab 2 chaser: turtle1 steered towards the target by a proportional controller, one
  ``/turtle1/cmd_vel`` per received ``/turtle1/pose``;
- the target: turtle2 driven by scripted teleop_twist_keyboard key presses
  (``second_turtle``), or a mouse pointer position on its own pose topic (``mouse``).

Every message comes out serialized with its record time (publish time plus the recorder's
latency), in record order, so a writer streams them into a bag. No rospy, no bag I/O.
"""
import calendar
import heapq
import io
import math
import random
import time
from typing import Iterator, NamedTuple, Optional, Tuple

import genpy
from geometry_msgs.msg import Point, Pose2D, PoseStamped, Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Log
from std_msgs.msg import Header

from lab3_0036465831.geometry import wrap_angle
from lab3_0036465831.standins.turtlesim_model import (  # noqa: F401 (the recording's terms)
    POSE_DEFINITION, POSE_LAYOUT, POSE_MD5SUM, POSE_TYPE, SPAWN_POSITION,
    UPDATE_PERIOD, WORLD_SIZE, Turtle, pose_class, twist_bytes)

SESSION_KINDS = ('second_turtle', 'mouse')
#: Target topic of each session kind.
TARGET_TOPICS = {'second_turtle': '/turtle2/pose', 'mouse': '/mouse/pose'}
#: Message types the mouse target may be published as.
TARGET_TYPES = ('turtlesim/Pose', 'geometry_msgs/Point', 'geometry_msgs/Pose2D',
                'geometry_msgs/PoseStamped', 'nav_msgs/Odometry')

# Lab 2 chaser: proportional gains and limits.
CHASER_LINEAR_GAIN = 1.0
CHASER_ANGULAR_GAIN = 4.0
CHASER_MAX_LINEAR = 2.0
CHASER_MAX_ANGULAR = 4.0
CHASER_CATCH_DISTANCE = 0.1
# teleop_twist_keyboard as the student used it (speed raised from 0.5 with 'q').
TELEOP_SPEED = 1.0
TELEOP_TURN = 1.0
TELEOP_KEYS = {'i': (1, 0), 'u': (1, 1), 'o': (1, -1), 'j': (0, 1), 'l': (0, -1), 'k': (0, 0)}
TELEOP_REPEAT_PERIOD = 1.0 / 30.0  # keyboard auto-repeat while a key is held
MOUSE_EVENT_PERIOD = 1.0 / 60.0

_EPOCH_2023_11_05_14 = calendar.timegm((2023, 11, 5, 14, 0, 0))
_TURTLESIM_SOURCE = '/tmp/binarydeb/ros-noetic-turtlesim-0.10.2/src/turtlesim/'


class Record(NamedTuple):
    """One message as the recorder writes it."""

    time_ns: int
    topic: str
    datatype: str
    md5sum: str
    data: bytes
    pytype: type


def session_start(kind: str, seed: int) -> int:
    """Return the recording's start (whole seconds since the epoch), derived from the seed."""
    offset = (seed * 7919 + SESSION_KINDS.index(kind) * 1800) % (30 * 86400)
    return _EPOCH_2023_11_05_14 + offset


def bag_name(kind: str, seed: int) -> str:
    """Name the raw recording as ``rosbag record -o chase_<kind>`` does (in UTC)."""
    stamp = time.strftime('%Y-%m-%d-%H-%M-%S', time.gmtime(session_start(kind, seed)))
    return 'chase_%s_%s.bag' % (kind, stamp)


def chaser_command(chaser: Tuple[float, float, float],
                   target: Tuple[float, float]) -> Tuple[float, float]:
    """Lab 2's proportional chaser: (linear, angular) velocity towards the target.

    Args:
        chaser: (x, y, theta) of the chasing turtle.
        target: (x, y) of the target.
    """
    dx = target[0] - chaser[0]
    dy = target[1] - chaser[1]
    distance = math.hypot(dx, dy)
    if distance < CHASER_CATCH_DISTANCE:
        return 0.0, 0.0
    heading_error = wrap_angle(math.atan2(dy, dx) - chaser[2])
    linear = min(CHASER_LINEAR_GAIN * distance, CHASER_MAX_LINEAR)
    angular = max(-CHASER_MAX_ANGULAR, min(CHASER_ANGULAR_GAIN * heading_error,
                                           CHASER_MAX_ANGULAR))
    return linear, angular


def teleop_key(turtle: Turtle, waypoint: Tuple[float, float]) -> str:
    """The key a person presses in teleop_twist_keyboard to drive the turtle to a waypoint."""
    error = wrap_angle(math.atan2(waypoint[1] - turtle.y, waypoint[0] - turtle.x)
                       - turtle.theta)
    if abs(error) > 0.8:
        return 'j' if error > 0 else 'l'
    if abs(error) > 0.15:
        return 'u' if error > 0 else 'o'
    return 'i'


def _serialize(message: genpy.Message) -> bytes:
    buffer = io.BytesIO()
    message.serialize(buffer)
    return buffer.getvalue()


def target_message(target_type: str, x: float, y: float, stamp: genpy.Time,
                   seq: int) -> genpy.Message:
    """Build the target position as a message of ``target_type`` (one of TARGET_TYPES)."""
    if target_type == POSE_TYPE:
        return pose_class()(x=x, y=y)
    if target_type == 'geometry_msgs/Point':
        return Point(x=x, y=y)
    if target_type == 'geometry_msgs/Pose2D':
        return Pose2D(x=x, y=y)
    if target_type == 'geometry_msgs/PoseStamped':
        message = PoseStamped()
    elif target_type == 'nav_msgs/Odometry':
        message = Odometry(child_frame_id='mouse')
    else:
        raise ValueError('unknown target type %s (one of %s)'
                         % (target_type, ', '.join(TARGET_TYPES)))
    message.header.seq = seq
    message.header.stamp = stamp
    message.header.frame_id = 'turtlesim'
    pose = message.pose.pose if target_type == 'nav_msgs/Odometry' else message.pose
    pose.position.x = x
    pose.position.y = y
    pose.orientation.w = 1.0
    return message


class _Mouse:
    """A mouse pointer over the turtlesim window: strokes between random points, pauses."""

    def __init__(self, rng: random.Random, start_time: float) -> None:
        self._rng = rng
        self.x, self.y = (rng.uniform(1.0, 10.0), rng.uniform(1.0, 10.0))
        self._stroke_start = start_time
        self._stroke_from = (self.x, self.y)
        self._stroke_to = (self.x, self.y)
        self._stroke_duration = 0.0
        self.next_event = start_time

    def advance(self) -> Tuple[float, float, float]:
        """Return the next motion event (time, x, y) and schedule the one after."""
        now = self.next_event
        progress = min((now - self._stroke_start) / self._stroke_duration, 1.0) \
            if self._stroke_duration > 0.0 else 1.0
        blend = progress ** 3 * (10.0 - 15.0 * progress + 6.0 * progress ** 2)  # minimum jerk
        self.x = self._stroke_from[0] + blend * (self._stroke_to[0] - self._stroke_from[0])
        self.y = self._stroke_from[1] + blend * (self._stroke_to[1] - self._stroke_from[1])
        if progress >= 1.0:
            pause = self._rng.uniform(0.2, 1.5)  # a still pointer sends no events
            self._stroke_start = now + pause
            self._stroke_from = (self.x, self.y)
            self._stroke_to = (self._rng.uniform(0.3, WORLD_SIZE - 0.3),
                               self._rng.uniform(0.3, WORLD_SIZE - 0.3))
            self._stroke_duration = self._rng.uniform(0.8, 2.5)
            self.next_event = self._stroke_start
        else:
            self.next_event = now + MOUSE_EVENT_PERIOD * self._rng.uniform(0.8, 1.2)
        return now, self.x, self.y


class _Teleop:
    """A person holding teleop_twist_keyboard keys to drive turtle2 between waypoints."""

    def __init__(self, rng: random.Random, start_time: float) -> None:
        self._rng = rng
        self._waypoint = self._new_waypoint()
        self._pause_until = start_time
        self.next_event = start_time

    def _new_waypoint(self) -> Tuple[float, float]:
        return self._rng.uniform(1.5, WORLD_SIZE - 1.5), self._rng.uniform(1.5, WORLD_SIZE - 1.5)

    def advance(self, turtle: Turtle) -> Tuple[float, str]:
        """Return the next key press (time, key) and schedule the one after."""
        now = self.next_event
        if math.hypot(self._waypoint[0] - turtle.x, self._waypoint[1] - turtle.y) < 0.4:
            self._waypoint = self._new_waypoint()
            if self._rng.random() < 0.3:  # lets go of the keyboard for a while
                self.next_event = now + self._rng.uniform(1.2, 3.0)
                return now, 'k'
        self.next_event = now + TELEOP_REPEAT_PERIOD * self._rng.uniform(0.9, 1.1)
        return now, teleop_key(turtle, self._waypoint)


def _log_record(stamp_s: float, seq: int, level: int, name: str, text: str, file: str,
                function: str, line: int, topics) -> Log:
    return Log(header=Header(seq=seq, stamp=genpy.Time.from_sec(stamp_s)), level=level,
               name=name, msg=text, file=file, function=function, line=line,
               topics=list(topics))


def simulate_chase(kind: str, seed: int, duration: float,
                   target_type: Optional[str] = None) -> Iterator[Record]:
    """Simulate one Lab 2 chase session and yield what a recorder captures, in record order.

    The recording starts with turtlesim running and turtle1 still at its spawn point; the
    chaser node starts, then the target appears (turtle2 is spawned, or the pointer enters
    the window) and the chase begins.

    Args:
        kind: 'second_turtle' or 'mouse'.
        seed: seeds every random choice and the recording's start time.
        duration: recording length in seconds.
        target_type: the mouse target's message type (default turtlesim/Pose); the
            second turtle always publishes turtlesim/Pose.
    """
    return _ChaseSession(kind, seed, duration, target_type or POSE_TYPE).records()


class _ChaseSession:
    """The processes of a Lab 2 chase: turtlesim, the chaser node, the target, the recorder."""

    def __init__(self, kind: str, seed: int, duration: float, target_type: str) -> None:
        if kind not in SESSION_KINDS:
            raise ValueError('unknown session kind %s (one of %s)'
                             % (kind, ', '.join(SESSION_KINDS)))
        if kind == 'second_turtle' and target_type != POSE_TYPE:
            raise ValueError('turtle2 publishes turtlesim/Pose only')
        self._kind = kind
        self._rng = random.Random(seed * 1000003 + SESSION_KINDS.index(kind))
        self._start = float(session_start(kind, seed))
        self._end = self._start + duration
        self._target_topic = TARGET_TOPICS[kind]
        self._target_type = target_type
        self._target_class = pose_class() if target_type == POSE_TYPE \
            else genpy.message.get_message_class(target_type)
        self._queue = []  # (record time ns, sequence, topic, pytype, data): the recorder
        self._sequence = 0
        self._log_seq = 0
        self._target_seq = 0
        rng = self._rng
        self._turtle1 = Turtle(SPAWN_POSITION[0], SPAWN_POSITION[1], 0.0)
        self._turtle2 = None
        self._chaser_start = self._start + rng.uniform(0.8, 1.5)
        self._target_start = self._chaser_start + rng.uniform(1.0, 2.0)
        self._teleop = _Teleop(rng, self._target_start + rng.uniform(1.0, 2.0)) \
            if kind == 'second_turtle' else None
        self._mouse = _Mouse(rng, self._target_start) if kind == 'mouse' else None
        self._chaser_started = False
        self._chaser_target = None  # the last target position the chaser node received
        self._turtle1_command = None  # the chaser's cmd_vel, on its way to turtlesim

    def records(self) -> Iterator[Record]:
        """Run the session tick by tick; yield each message once nothing can precede it."""
        self._log_recorder_start()
        tick_time = self._start + self._rng.uniform(0.0, UPDATE_PERIOD)
        while tick_time < self._end:
            self._run_events_before(tick_time)
            publish_time = self._update_turtlesim(tick_time)
            self._run_chaser(publish_time)
            # Whatever happens from now on is published at or after this tick.
            yield from self._recorded_before(int(round(tick_time * 1e9)))
            tick_time += UPDATE_PERIOD
        yield from self._recorded_before(int(round(self._end * 1e9)))

    def _recorded_topics(self):
        topics = ['/rosout', '/turtle1/cmd_vel', '/turtle1/pose', self._target_topic]
        if self._kind == 'second_turtle':
            topics.append('/turtle2/cmd_vel')
        return sorted(topics)

    def _log_recorder_start(self) -> None:
        """``rosbag record -o chase_<kind> TOPICS...`` logs each subscription, as it does."""
        recorder = '/record_%d' % int(self._start * 1e9 - 1e8)
        for index, topic in enumerate(self._recorded_topics()):
            self._log(self._start + 0.0002 * index, Log.INFO, recorder,
                      'Subscribing to %s' % topic, '/tmp/binarydeb/ros-noetic-rosbag-1.16.0/'
                      'src/recorder.cpp', 'Recorder::subscribe', 261, ['/rosout'])

    def _emit(self, publish_time: float, topic: str, pytype: type, data: bytes) -> None:
        record_time = publish_time + self._rng.uniform(0.0001, 0.0004)  # recorder latency
        self._sequence += 1
        heapq.heappush(self._queue, (int(round(record_time * 1e9)), self._sequence, topic,
                                     pytype, data))

    def _recorded_before(self, horizon_ns: int) -> Iterator[Record]:
        queue = self._queue
        while queue and queue[0][0] < horizon_ns:
            time_ns, _, topic, pytype, data = heapq.heappop(queue)
            yield Record(time_ns, topic, pytype._type, pytype._md5sum, data, pytype)

    def _log(self, now: float, level: int, name: str, text: str, file: str, function: str,
             line: int, topics) -> None:
        self._log_seq += 1
        record = _log_record(now, self._log_seq, level, name, text, file, function, line,
                             topics)
        self._emit(now, '/rosout', Log, _serialize(record))

    def _next_event(self, tick_time: float):
        """Return the earliest (time, handler) due before ``tick_time``, or None."""
        candidates = []
        if self._teleop is not None and self._turtle2 is not None \
                and self._teleop.next_event < tick_time:
            candidates.append((self._teleop.next_event, 0, self._press_key))
        if self._mouse is not None and self._mouse.next_event < tick_time:
            candidates.append((self._mouse.next_event, 1, self._move_mouse))
        if not self._chaser_started and self._chaser_start < tick_time:
            candidates.append((self._chaser_start, 2, self._start_chaser))
        if self._teleop is not None and self._turtle2 is None \
                and self._target_start < tick_time:
            candidates.append((self._target_start, 3, self._spawn_turtle2))
        return min(candidates) if candidates else None

    def _run_events_before(self, tick_time: float) -> None:
        """Run what happens between two turtlesim updates, in time order."""
        event = self._next_event(tick_time)
        while event is not None:
            event_time, _, handler = event
            handler(event_time)
            event = self._next_event(tick_time)

    def _press_key(self, _: float) -> None:
        now, key = self._teleop.advance(self._turtle2)
        linear, angular = TELEOP_KEYS[key]
        self._turtle2.command(linear * TELEOP_SPEED, angular * TELEOP_TURN, now)
        self._emit(now, '/turtle2/cmd_vel', Twist,
                   twist_bytes(linear * TELEOP_SPEED, angular * TELEOP_TURN))

    def _move_mouse(self, _: float) -> None:
        now, x, y = self._mouse.advance()
        self._target_seq += 1
        message = target_message(self._target_type, x, y, genpy.Time.from_sec(now),
                                 self._target_seq)
        self._emit(now, self._target_topic, self._target_class, _serialize(message))
        self._chaser_target = (x, y)

    def _start_chaser(self, now: float) -> None:
        self._chaser_started = True
        self._log(now, Log.INFO, '/turtle_chaser', 'Chasing the target on %s'
                  % self._target_topic, 'turtle_chaser.py', '__init__', 42,
                  ['/rosout', '/turtle1/cmd_vel'])

    def _spawn_turtle2(self, now: float) -> None:
        rng = self._rng
        theta = rng.uniform(-math.pi, math.pi)
        self._turtle2 = Turtle(rng.uniform(1.0, 10.0), rng.uniform(1.0, 10.0), theta)
        self._log(now, Log.INFO, '/turtlesim',
                  'Spawning turtle [turtle2] at x=[%f], y=[%f], theta=[%f]'
                  % (self._turtle2.x, self._turtle2.y, theta), _TURTLESIM_SOURCE
                  + 'turtle_frame.cpp', 'TurtleFrame::spawnTurtle', 189,
                  ['/rosout', '/turtle1/pose', '/turtle1/color_sensor', '/turtle2/pose',
                   '/turtle2/color_sensor'])

    def _update_turtlesim(self, tick_time: float) -> float:
        """Run turtlesim's update timer: move every turtle, publish its pose."""
        if self._turtle1_command is not None:
            self._turtle1.command(*self._turtle1_command)
            self._turtle1_command = None
        publish_time = tick_time + self._rng.uniform(0.00005, 0.00025)
        for name, turtle in (('turtle1', self._turtle1), ('turtle2', self._turtle2)):
            if turtle is None:
                continue
            old_x, old_y = turtle.x, turtle.y
            if turtle.update(tick_time, UPDATE_PERIOD):
                self._log(publish_time, Log.WARN, '/turtlesim',
                          'Oh no! I hit the wall! (Clamping from [x=%f, y=%f])'
                          % (old_x, old_y), _TURTLESIM_SOURCE + 'turtle.cpp',
                          'Turtle::update', 172, ['/rosout', '/%s/pose' % name])
            data = turtle.pose_bytes()
            self._emit(publish_time, '/%s/pose' % name, pose_class(), data)
            if name == 'turtle2':
                self._chaser_target = POSE_LAYOUT.unpack(data)[:2]
        return publish_time

    def _run_chaser(self, pose_time: float) -> None:
        """The chaser node's /turtle1/pose callback: one cmd_vel towards the target."""
        if not self._chaser_started or self._chaser_target is None:
            return
        x, y, theta = POSE_LAYOUT.unpack(self._turtle1.pose_bytes())[:3]
        linear, angular = chaser_command((x, y, theta), self._chaser_target)
        command_time = pose_time + self._rng.uniform(0.0003, 0.0012)
        self._emit(command_time, '/turtle1/cmd_vel', Twist, twist_bytes(linear, angular))
        # turtlesim applies it at its next update.
        self._turtle1_command = (linear, angular, command_time)
