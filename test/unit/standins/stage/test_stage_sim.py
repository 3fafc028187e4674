"""Tests of the simulation's step: Stage's order, motion, watchdog, stall, reset, scans."""
import math
import os

import numpy as np
import pytest

from lab3_0036465831.geometry import Pose2D, compose
from lab3_0036465831.standins.fer.raycast import cast_scans
from lab3_0036465831.standins.stage.sim import StageSimulation, transform_quaternion
from lab3_0036465831.standins.stage.world import load_world

from lab3_testing import stage_world as stage_testworld
from lab3_testing.paths import REPO


@pytest.fixture
def room(tmp_path):
    return load_world(stage_testworld.write_test_world(str(tmp_path)))


@pytest.fixture
def fine_room(tmp_path):
    """The room on Stage's usual 0.02 m cells."""
    return load_world(stage_testworld.write_test_world(str(tmp_path), resolution=0.02))


def segment_ranges(sim, robot, range_max):
    """Ranges by casting against the room's wall faces as segments (an independent method)."""
    laser = compose(robot, sim.world.robot.laser.pose)
    geometry = sim.scan_geometry
    count = sim.world.robot.laser.samples
    ranges, _ = cast_scans(np.array([[laser.x, laser.y]]), np.array([laser.yaw]),
                           geometry.angle_min, geometry.angle_increment, count,
                           stage_testworld.wall_segments())
    return np.minimum(ranges[0], range_max)


@pytest.mark.parametrize('pose', [(-1.0, 0.3, 20.0), (2.1, 1.2, -135.0), (0.37, -1.41, 91.3),
                                  (-2.6, -1.6, 0.0)])
def test_scan_is_within_stages_cells_of_the_walls(fine_room, pose):
    sim = StageSimulation(fine_room)
    robot = Pose2D(pose[0], pose[1], math.radians(pose[2]))
    ranges, intensities = sim.scan(robot)
    error = np.abs(ranges - segment_ranges(sim, robot, 8.0))
    # Stage's walk reports the cell it stops in, about a cell (0.02 m, more at a slant)
    # from the face; beams grazing a wall or slipping past a corner are off by more.
    assert np.mean(error <= 0.05) >= 0.9
    assert np.all(intensities == 1.0)


def test_no_return_is_exactly_range_max(tmp_path):
    world = load_world(stage_testworld.write_test_world(str(tmp_path), range_max=2.5,
                                                        resolution=0.02))
    sim = StageSimulation(world)
    robot = Pose2D(-1.0, 0.3, 0.0)
    ranges, intensities = sim.scan(robot)
    expected = segment_ranges(sim, robot, np.inf)
    far = expected >= 2.5 + 0.05
    missed = intensities == 0.0
    # Every beam that hit nothing reports exactly range_max; the far ones hit nothing
    # (but for one that grazes the box's corner cell).
    assert np.all(ranges[missed] == np.float32(2.5))
    assert np.all(ranges[~missed] < 2.5) and np.all(intensities[~missed] == 1.0)
    assert far.sum() > 50 and np.mean(missed[far]) >= 0.95


def test_scan_geometry_is_stage_ros(room):
    geometry = StageSimulation(room).scan_geometry
    assert geometry.angle_min == pytest.approx(-math.radians(135.0))
    assert geometry.angle_max == pytest.approx(math.radians(135.0))
    assert geometry.angle_increment == pytest.approx(math.radians(270.0) / 270)


def test_motion_is_a_forward_euler_step_position_first(room):
    sim = StageSimulation(room)
    x, y, yaw = room.robot.pose
    for _ in range(30):
        sim.command(0.3, 0.4)
        step = sim.step()
        x, y = x + 0.3 * math.cos(yaw) * 0.1, y + 0.3 * math.sin(yaw) * 0.1
        yaw += 0.4 * 0.1
        assert not step.stalled
    assert tuple(step.pose) == pytest.approx((x, y, yaw), abs=1e-12)


def test_odometry_and_scan_are_one_step_behind_the_ground_truth(room):
    sim = StageSimulation(room)
    previous = room.robot.pose
    for _ in range(10):
        sim.command(0.3, 0.4)
        step = sim.step()
        assert step.odom == previous          # world frame, before this step's move
        assert np.array_equal(step.ranges, sim.scan(previous)[0])
        assert step.pose != previous
        previous = step.pose


def test_a_robot_standing_still_scans_as_a_fresh_world_would(room):
    # Its scan is not traced again: it must be the same as a fresh trace, and its own.
    sim = StageSimulation(room)
    sim.command(0.3, 0.4)
    sim.step()
    sim.step()   # moved twice: its body is drawn at two poses
    steps = [sim.step() for _ in range(4)]   # the watchdog has stopped it
    assert all(step.pose == steps[0].pose for step in steps)
    steps[1].ranges[:] = -1.0
    fresh = StageSimulation(room)
    fresh._mapped = list(sim._mapped)
    for step in steps[2:]:
        assert np.array_equal(step.ranges, fresh.scan(step.pose)[0])
        assert np.array_equal(step.intensities, fresh.scan(step.pose)[1])


def test_a_command_lasts_the_watchdog_then_the_robot_stops(room):
    sim = StageSimulation(room)
    sim.step()
    sim.command(0.5, 0.0)        # received on clock 0.1
    steps = [sim.step() for _ in range(5)]
    # Moves in the steps 0.2 and 0.3 (0.2 s after the command's clock), stands from 0.4.
    assert [step.linear for step in steps] == [0.5, 0.5, 0.0, 0.0, 0.0]
    assert steps[-1].pose.x - room.robot.pose.x == pytest.approx(2 * 0.05 * math.cos(
        room.robot.pose.yaw), abs=1e-12)
    assert steps[-1].time == pytest.approx(0.6)


@pytest.mark.parametrize('timeout, moving', [(0.35, 4), (0.0, 8)])
def test_watchdog_timeout(room, timeout, moving):
    sim = StageSimulation(room, watchdog=timeout)
    sim.command(0.2, 0.0)
    assert sum(sim.step().linear != 0.0 for _ in range(8)) == moving


def test_velocity_is_clamped_to_stages_bounds(room):
    sim = StageSimulation(room)
    sim.command(3.0, -5.0, 1.0)      # a differential drive drops linear.y
    step = sim.step()
    assert (step.linear, step.angular) == (1.0, -math.pi / 2)
    moved = step.pose
    assert math.hypot(moved.x - room.robot.pose.x, moved.y - room.robot.pose.y) == \
        pytest.approx(0.1)


def test_reset_puts_the_robot_back_and_keeps_the_command(room):
    sim = StageSimulation(room)
    for _ in range(5):
        sim.command(0.3, 0.5)
        sim.step()
    sim.reset()
    step = sim.step()
    # As stageros's reset_positions: the start pose; the command in effect still moves it.
    assert step.odom == room.robot.pose
    assert step.linear == 0.3 and step.pose != room.robot.pose
    assert step.ground_truth_velocity[0] != 0.0


def test_robot_stalls_at_a_wall_not_even_turning(room):
    sim = StageSimulation(room)
    poses = []
    for _ in range(100):
        sim.command(1.0, 0.3)  # heading 20 degrees and turning, towards the north wall
        step = sim.step()
        poses.append(step.pose)
    assert step.stalled and not sim.collides(sim.pose)
    first = next(i for i, pose in enumerate(poses) if pose == poses[-1])
    # From the first stalled step on, the step is refused whole: no move, no turn.
    assert len(poses) - first > 50
    assert (step.linear, step.angular) == (1.0, 0.3)   # odometry still shows the command
    assert step.ground_truth_velocity == (0.0, 0.0, 0.0)
    assert sim.pose.y < 1.9 - 0.15


@pytest.mark.parametrize('yaw', np.linspace(-math.pi, math.pi, 73))
def test_transform_quaternion_is_the_yaw_with_tfs_sign(yaw):
    x, y, z, w = transform_quaternion(yaw)
    assert (x, y) == (0.0, 0.0)
    assert 2.0 * math.atan2(z, w) == pytest.approx(yaw, abs=1e-12) or \
        abs(abs(2.0 * math.atan2(z, w) - yaw) - 2 * math.pi) < 1e-12
    if abs(yaw) < 2 * math.pi / 3 - 1e-9:
        assert w > 0.0
    elif abs(yaw) > 2 * math.pi / 3 + 1e-9:
        assert z >= 0.0


def test_transform_quaternion_of_the_reference_recording():
    # willow at 0.2 s: yaw -3.1216 gives z 0.99995, w -0.01; at yaw pi, (0, 0, 1, 6.1e-17).
    assert transform_quaternion(-3.1216)[2:] == pytest.approx((0.99995, -0.0099963), abs=1e-5)
    assert transform_quaternion(math.pi) == (0.0, 0.0, 1.0, 6.123233995736766e-17)


def test_package_world_first_scan_hits_everywhere():
    world = load_world(os.path.join(REPO, 'worlds', 'simple_rps.world'))
    sim = StageSimulation(world)
    ranges, intensities = sim.scan(world.robot.pose)
    assert ranges.dtype == np.float32 and ranges.shape == (541,)
    assert np.all(np.isfinite(ranges)) and np.all(ranges > 0.0) and np.all(ranges <= 30.0)
    assert np.all(intensities == 1.0)  # a closed arena: every beam hits a wall
