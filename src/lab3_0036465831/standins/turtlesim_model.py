"""A faithful turtlesim: its world, its turtles' motion and the poses they publish.

turtlesim's ``Turtle::update`` runs every 16 ms (62.5 Hz): the turtle turns, then moves,
is clamped at the walls (0 .. 11.088889 on both axes) and publishes its pose, even when
still; it stops 1 s after its last ``cmd_vel``. Poses and velocities come out serialized as
turtlesim publishes them (turtlesim/Pose in float32, geometry_msgs/Twist in float64).
turtlesim is not packaged for Debian 12, so its Pose class is generated from the message
definition. No rospy.
"""
import math
import struct

import genpy
import genpy.dynamic

from lab3_0036465831.core.chase import TURTLESIM_WORLD_SIZE as WORLD_SIZE
from lab3_0036465831.geometry import wrap_angle

SPAWN_POSITION = (WORLD_SIZE / 2.0, WORLD_SIZE / 2.0)
UPDATE_PERIOD = 0.016
COMMAND_TIMEOUT = 1.0

POSE_TYPE = 'turtlesim/Pose'
POSE_MD5SUM = '863b248d5016ca62ea2e895ae5265cf9'
POSE_DEFINITION = ('float32 x\nfloat32 y\nfloat32 theta\n\n'
                   'float32 linear_velocity\nfloat32 angular_velocity\n')
POSE_LAYOUT = struct.Struct('<5f')
TWIST_LAYOUT = struct.Struct('<6d')

_pose_class = None


def pose_class() -> type:
    """Return the real turtlesim/Pose class, generated without the turtlesim package."""
    global _pose_class
    if _pose_class is None:
        _pose_class = genpy.dynamic.generate_dynamic(POSE_TYPE, POSE_DEFINITION)[POSE_TYPE]
    return _pose_class


class Turtle:
    """One turtle of turtlesim, in world coordinates (x right, y up)."""

    def __init__(self, x: float, y: float, theta: float) -> None:
        self.x = x
        self.y = y
        self.theta = theta
        self.linear = 0.0
        self.angular = 0.0
        self._last_command_time = -math.inf

    def command(self, linear: float, angular: float, now: float) -> None:
        """Take a cmd_vel (linear.x, angular.z) received at ``now``."""
        self.linear = linear
        self.angular = angular
        self._last_command_time = now

    def update(self, now: float, dt: float) -> bool:
        """Advance by ``dt`` as turtlesim's Turtle::update; return whether it hit a wall."""
        if now - self._last_command_time > COMMAND_TIMEOUT:
            self.linear = 0.0
            self.angular = 0.0
        self.theta = wrap_angle(self.theta + self.angular * dt)
        x = self.x + math.cos(self.theta) * self.linear * dt
        y = self.y + math.sin(self.theta) * self.linear * dt
        hit_wall = x < 0.0 or x > WORLD_SIZE or y < 0.0 or y > WORLD_SIZE
        self.x = min(max(x, 0.0), WORLD_SIZE)
        self.y = min(max(y, 0.0), WORLD_SIZE)
        return hit_wall

    def pose_bytes(self) -> bytes:
        """Serialize the turtlesim/Pose it publishes (float32 fields)."""
        return POSE_LAYOUT.pack(self.x, self.y, self.theta, abs(self.linear), self.angular)


def twist_bytes(linear: float, angular: float) -> bytes:
    """Serialize a geometry_msgs/Twist with linear.x and angular.z set."""
    return TWIST_LAYOUT.pack(linear, 0.0, 0.0, 0.0, 0.0, angular)
