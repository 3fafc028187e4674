"""Tests of the teleop_twist_keyboard key logic used by scripts/teleop_keyboard.py."""
import pytest

from lab3_0036465831.standins.stage.teleop import (QUIT_KEY, TeleopState, handle_key, speeds_line,
                                                   twist_components)

START = TeleopState(0.5, 1.0)


@pytest.mark.parametrize('key, twist', [
    ('i', (0.5, 0.0, 0.0, 0.0)), ('o', (0.5, 0.0, 0.0, -1.0)), ('u', (0.5, 0.0, 0.0, 1.0)),
    ('j', (0.0, 0.0, 0.0, 1.0)), ('l', (0.0, 0.0, 0.0, -1.0)), ('k', (0.0, 0.0, 0.0, 0.0)),
    (',', (-0.5, 0.0, 0.0, 0.0)), ('.', (-0.5, 0.0, 0.0, 1.0)), ('m', (-0.5, 0.0, 0.0, -1.0)),
    ('I', (0.5, 0.0, 0.0, 0.0)), ('J', (0.0, 0.5, 0.0, 0.0)), ('L', (0.0, -0.5, 0.0, 0.0)),
    ('U', (0.5, 0.5, 0.0, 0.0)), ('O', (0.5, -0.5, 0.0, 0.0)), ('M', (-0.5, 0.5, 0.0, 0.0)),
    ('<', (-0.5, 0.0, 0.0, 0.0)), ('>', (-0.5, -0.5, 0.0, 0.0)),
    ('t', (0.0, 0.0, 0.5, 0.0)), ('b', (0.0, 0.0, -0.5, 0.0)), ('p', (0.0, 0.0, 0.0, 0.0)),
])
def test_move_keys(key, twist):
    moving = handle_key(START, 'i').state
    result = handle_key(moving, key)
    assert result.publish and not result.quit
    assert twist_components(result.state) == pytest.approx(twist)


@pytest.mark.parametrize('key, speed, turn', [
    ('q', 0.55, 1.1), ('z', 0.45, 0.9), ('w', 0.55, 1.0), ('x', 0.45, 1.0),
    ('e', 0.5, 1.1), ('c', 0.5, 0.9)])
def test_speed_keys_scale_and_keep_the_direction(key, speed, turn):
    moving = handle_key(START, 'u').state
    result = handle_key(moving, key)
    assert result.speeds_changed and result.publish
    assert (result.state.speed, result.state.turn) == pytest.approx((speed, turn))
    assert result.state.direction == (1, 0, 0, 1)
    assert speeds_line(result.state).startswith('currently:\tspeed ')


def test_speed_limits():
    state = TeleopState(0.95, 1.95)
    state = handle_key(state, 'q', speed_limit=1.0, turn_limit=2.0).state
    assert (state.speed, state.turn) == (1.0, 2.0)


def test_other_keys_and_timeout_stop():
    moving = handle_key(START, 'i').state
    assert twist_components(handle_key(moving, 'a').state) == (0.0, 0.0, 0.0, 0.0)
    timed_out = handle_key(moving, None)
    assert timed_out.publish and timed_out.state.direction == (0, 0, 0, 0)
    # A timeout while already stopped publishes nothing (teleop_twist_keyboard skips it).
    assert not handle_key(timed_out.state, None).publish


def test_ctrl_c_quits_stopped():
    result = handle_key(handle_key(START, 'i').state, QUIT_KEY)
    assert result.quit and result.state.direction == (0, 0, 0, 0)
