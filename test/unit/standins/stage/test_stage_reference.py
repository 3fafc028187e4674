"""The simulation against recordings of the real stageros (Stage 4.3.0, stage_ros 1.8.0).

The recordings (in ../shared/data/real/stage_reference/, beside the repository; the tests
skip when it is absent) drove the real simulator with one cmd_vel per /clock: t = sim
seconds since the driver's first clock, 0 <= t < 8: (0.3, 0.2); < 16: (0.5, -0.3); < 20:
(0.0, 0.6); < 22: (0.4, 0.0); then nothing, and reset_positions at t = 26. A command sent
on clock c is applied in step c + 0.1. Here the same commands go into the same steps,
and every message of the recording must come out the same: poses, twists, quaternions,
scans (ranges and intensities, to the float32 bit), sequence numbers.
"""
import hashlib
import json
import math
import os

import numpy as np
import pytest

from lab3_0036465831.geometry import quaternion_from_yaw
from lab3_0036465831.standins.stage.sim import StageSimulation, transform_quaternion
from lab3_0036465831.standins.stage.world import load_world
from lab3_testing.paths import REPO
from lab3_testing.stage_recordings import (RUNS, SIMPLE_RPS_SHA256, available,
                                           read_recording, script, step_number)

_steps = step_number


def recording(name):
    if not available(name):
        pytest.skip('reference recording of %s absent' % name)
    return read_recording(name)


def replay(name):
    """Run the simulation with the recording's commands; return its Step per step number."""
    world_path, _, first_clock, lost_first, _ = RUNS[name]
    sim = StageSimulation(load_world(world_path))
    reset = _steps(first_clock) + 260
    steps = {}
    for number in range(1, 303):
        clock = number - 1            # the clock just before this step, in steps
        since = clock - _steps(first_clock)
        command = script(since / 10.0) if clock > 0 and since >= 0 else None
        if command is not None and not (lost_first and since == 0):
            sim.command(*command)
        if clock == reset:
            sim.reset()
        steps[number] = sim.step()
    return steps


@pytest.fixture(scope='module', params=sorted(RUNS))
def run(request):
    return request.param, recording(request.param), replay(request.param)


def test_every_pose_twist_and_quaternion_is_the_recordings(run):
    name, messages, steps = run
    compared = 0
    for (topic, number), msg in messages.items():
        step = steps[number]
        if topic == '/base_pose_ground_truth':
            pose, twist = msg.pose.pose, msg.twist.twist
            assert (pose.position.x, pose.position.y) == (step.pose.x, step.pose.y), number
            assert (pose.orientation.z, pose.orientation.w) == \
                transform_quaternion(step.pose.yaw)[2:], number
            assert (twist.linear.x, twist.linear.y, twist.angular.z) == \
                step.ground_truth_velocity, number
            assert msg.header.seq == number - 1      # stageros counts from 0 at 0.1 s
            compared += 1
        elif topic == '/odom':
            pose, twist = msg.pose.pose, msg.twist.twist
            assert (pose.position.x, pose.position.y) == (step.odom.x, step.odom.y), number
            assert (pose.orientation.z, pose.orientation.w) == \
                quaternion_from_yaw(step.odom.yaw)[2:], number
            assert (twist.linear.x, twist.angular.z) == (step.linear, step.angular), number
        elif topic == 'tf':
            assert (msg.transform.translation.x, msg.transform.translation.y) == \
                (step.odom.x, step.odom.y)
            assert (msg.transform.rotation.z, msg.transform.rotation.w) == \
                transform_quaternion(step.odom.yaw)[2:], number
    assert compared >= 299


def test_every_scan_is_the_recordings_to_the_bit(run):
    name, messages, steps = run
    scans = {number: msg for (topic, number), msg in messages.items() if topic == '/base_scan'}
    assert len(scans) >= 299
    for number, msg in scans.items():
        assert np.array_equal(np.array(msg.ranges, dtype=np.float32), steps[number].ranges), \
            number
        assert np.array_equal(np.array(msg.intensities, dtype=np.float32),
                              steps[number].intensities), number


def test_odometry_lags_one_step_and_the_reset_returns_to_the_world_pose(run):
    name, messages, steps = run
    start = load_world(RUNS[name][0]).robot.pose
    assert steps[1].odom == start                          # odom is Stage's world frame
    reset_step = _steps(RUNS[name][2]) + 261
    for number in range(2, 302):
        if number != reset_step:
            assert steps[number].odom == steps[number - 1].pose
    assert steps[reset_step].odom == start and steps[reset_step].pose == start


def test_stalls_and_the_watchdog(run):
    name, _, steps = run
    moving = [n for n in range(2, 260) if steps[n].pose != steps[n - 1].pose]
    commanded = [n for n in range(2, 260) if steps[n].linear or steps[n].angular]
    last_clock = _steps(RUNS[name][2]) + 219          # the clock of the last command
    # Commands hold 0.2 s after their clock: the twist shows them to the step after.
    assert commanded[-1] == last_clock + 2
    if name == 'open_field':                          # no contact: every command moves
        assert moving == commanded and len(moving) == 221
        assert tuple(steps[last_clock + 2].pose) == pytest.approx((4.333408, 3.621072, 1.6),
                                                                  abs=1e-6)
    elif name == 'willow':
        assert moving[-1] == 96 and len(commanded) - len(moving) == 126
        assert tuple(steps[96].pose) == pytest.approx((-12.9255, 21.0057, -1.9916), abs=1e-4)
    else:
        assert 138 not in moving and 162 in moving and moving[-1] == 168
        assert tuple(steps[137].pose) == pytest.approx((-0.1772, 2.1998, -0.10), abs=1e-2)
    for number in moving:
        assert not steps[number].stalled


@pytest.mark.parametrize('name', ['willow', 'simple_rps'])
def test_first_scan_is_the_real_first_scan(name):
    path = RUNS[name].first_scan
    if not os.path.isfile(path) or not os.path.isfile(RUNS[name].world):
        pytest.skip('reference scan %s absent' % path)
    with open(path) as handle:
        first = json.load(handle)
    sim = StageSimulation(load_world(RUNS[name][0]))
    step = sim.step()
    assert (first['header']['seq'], first['header']['stamp']) == (0, pytest.approx(step.time))
    assert first['angle_increment'] == pytest.approx(sim.scan_geometry.angle_increment)
    ranges = np.array(first['ranges'], dtype=np.float32)
    within = np.abs(ranges - step.ranges) <= 0.05
    print('%s: %.1f %% of the first scan within 5 cm, %.1f %% to the bit'
          % (name, 100 * within.mean(), 100 * np.mean(ranges == step.ranges)))
    assert within.mean() >= 0.97
    assert np.array_equal(ranges, step.ranges)


def test_simple_rps_is_the_world_the_recording_was_made_with():
    with open(os.path.join(REPO, 'worlds', 'simple_rps.world'), 'rb') as handle:
        assert hashlib.sha256(handle.read()).hexdigest() == SIMPLE_RPS_SHA256


def test_willow_start_pose_and_yaw_sign():
    if not os.path.isfile(RUNS['willow'].world):
        pytest.skip('real data folder absent')
    pose = load_world(RUNS['willow'][0]).robot.pose
    assert (pose.x, pose.y, pose.yaw) == (-11.277, 23.266, math.pi)
    assert transform_quaternion(pose.yaw)[2:] == (1.0, 6.123233995736766e-17)
