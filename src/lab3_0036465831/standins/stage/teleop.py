"""The key bindings and speed logic of teleop_twist_keyboard, without ROS or a terminal.

Keys (as in teleop_twist_keyboard): ``u i o / j k l / m , .`` move and turn (``k`` or any
other key stops); with Shift (``U I O J K L M < >``) the robot moves sideways instead of
turning (holonomic); ``t`` / ``b`` move up / down; ``q`` / ``z`` scale both speeds by 1.1 /
0.9, ``w`` / ``x`` only the linear speed, ``e`` / ``c`` only the turn rate.
"""
from typing import NamedTuple, Optional, Tuple

USAGE = """
Reading from the keyboard and publishing to Twist!
---------------------------
Moving around:
   u    i    o
   j    k    l
   m    ,    .

For Holonomic mode (strafing), hold down the shift key:
---------------------------
   U    I    O
   J    K    L
   M    <    >

t : up (+z)
b : down (-z)

anything else : stop

q/z : increase/decrease max speeds by 10%
w/x : increase/decrease only linear speed by 10%
e/c : increase/decrease only angular speed by 10%

CTRL-C to quit
"""

# key: (x, y, z, th) directions
MOVE_BINDINGS = {
    'i': (1, 0, 0, 0), 'o': (1, 0, 0, -1), 'j': (0, 0, 0, 1), 'l': (0, 0, 0, -1),
    'u': (1, 0, 0, 1), ',': (-1, 0, 0, 0), '.': (-1, 0, 0, 1), 'm': (-1, 0, 0, -1),
    'O': (1, -1, 0, 0), 'I': (1, 0, 0, 0), 'J': (0, 1, 0, 0), 'L': (0, -1, 0, 0),
    'U': (1, 1, 0, 0), '<': (-1, 0, 0, 0), '>': (-1, -1, 0, 0), 'M': (-1, 1, 0, 0),
    't': (0, 0, 1, 0), 'b': (0, 0, -1, 0),
}
# key: (linear factor, angular factor)
SPEED_BINDINGS = {
    'q': (1.1, 1.1), 'z': (0.9, 0.9), 'w': (1.1, 1.0), 'x': (0.9, 1.0),
    'e': (1.0, 1.1), 'c': (1.0, 0.9),
}
QUIT_KEY = '\x03'  # Ctrl-C in raw mode


class TeleopState(NamedTuple):
    """Speeds and the current direction of motion."""

    speed: float
    turn: float
    direction: Tuple[int, int, int, int] = (0, 0, 0, 0)


class KeyResult(NamedTuple):
    """What one key did."""

    state: TeleopState
    publish: bool        # a Twist should be published now
    speeds_changed: bool
    quit: bool


def handle_key(state: TeleopState, key: Optional[str], speed_limit: float = 1000.0,
               turn_limit: float = 1000.0) -> KeyResult:
    """Apply one key press (``None``: the key timeout passed with no key) to the state.

    Args:
        state: the current speeds and direction.
        key: the character read, or None when no key came within the key timeout.
        speed_limit: the largest linear speed, m/s.
        turn_limit: the largest turn rate, rad/s.

    Returns:
        The new state and what to do: publish, report the speeds, or quit.
    """
    if key == QUIT_KEY:
        return KeyResult(state._replace(direction=(0, 0, 0, 0)), True, False, True)
    if key in MOVE_BINDINGS:
        return KeyResult(state._replace(direction=MOVE_BINDINGS[key]), True, False, False)
    if key in SPEED_BINDINGS:
        linear_factor, angular_factor = SPEED_BINDINGS[key]
        new_state = state._replace(speed=min(speed_limit, state.speed * linear_factor),
                                   turn=min(turn_limit, state.turn * angular_factor))
        return KeyResult(new_state, True, True, False)
    # Any other key, or the timeout, stops; a timeout while stopped publishes nothing.
    stopped = state._replace(direction=(0, 0, 0, 0))
    if key is None and state.direction == (0, 0, 0, 0):
        return KeyResult(stopped, False, False, False)
    return KeyResult(stopped, True, False, False)


def twist_components(state: TeleopState) -> Tuple[float, float, float, float]:
    """Return ``(linear.x, linear.y, linear.z, angular.z)`` of the Twist for the state."""
    x, y, z, th = state.direction
    return (x * state.speed, y * state.speed, z * state.speed, th * state.turn)


def speeds_line(state: TeleopState) -> str:
    """Return teleop_twist_keyboard's status line for the speeds."""
    return 'currently:\tspeed %s\tturn %s ' % (state.speed, state.turn)
