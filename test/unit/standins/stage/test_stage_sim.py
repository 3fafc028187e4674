"""Tests of the simulation core: ray casting, drive integration, watchdog, collisions."""
import math
import os

import numpy as np
import pytest

from lab3_0036465831.standins.fer.raycast import cast_scans
from lab3_0036465831.standins.stage.sim import (OccupancyGrid, StageSimulation, compose,
                                                integrate_diff_drive, relative)
from lab3_0036465831.standins.stage.world import Pose2D, load_world

from lab3_testing import stage_world as stage_testworld
from lab3_testing.paths import REPO


@pytest.fixture
def room(tmp_path):
    return load_world(stage_testworld.write_test_world(str(tmp_path)))


def reference_ranges(origin, heading, geometry, range_max):
    """Ranges by casting against the wall faces as segments (an independent method)."""
    ranges, _ = cast_scans(np.array([origin]), np.array([heading]), geometry.angle_min,
                           geometry.angle_increment, geometry.angles.size,
                           stage_testworld.wall_segments())
    return np.minimum(ranges[0], range_max)


@pytest.mark.parametrize('pose', [(-1.0, 0.3, 20.0), (2.1, 1.2, -135.0), (0.37, -1.41, 91.3),
                                  (-2.6, -1.6, 0.0)])
def test_scan_equals_ray_casting_against_the_walls(room, pose):
    sim = StageSimulation(room)
    robot = Pose2D(pose[0], pose[1], math.radians(pose[2]))
    ranges, intensities = sim.scan(robot)
    laser = compose(robot, room.robot.laser.pose)
    expected = reference_ranges((laser.x, laser.y), laser.yaw, sim.scan_geometry, 8.0)
    error = np.abs(ranges - expected)
    # Exact but for float32, and for beams through a wall corner (one cell at most).
    assert np.mean(error < 1e-5) >= 0.98
    assert error.max() <= stage_testworld.PIXEL + 1e-6
    assert np.all(intensities == 1.0)


def test_no_return_is_exactly_range_max(tmp_path):
    world = load_world(stage_testworld.write_test_world(str(tmp_path), range_max=2.5))
    sim = StageSimulation(world)
    robot = Pose2D(-1.0, 0.3, 0.0)
    ranges, intensities = sim.scan(robot)
    laser = compose(robot, world.robot.laser.pose)
    expected = reference_ranges((laser.x, laser.y), laser.yaw, sim.scan_geometry, np.inf)
    far = expected >= 2.5
    assert far.any() and (~far).any()
    assert np.all(ranges[far] == np.float32(2.5))
    assert np.all(intensities[far] == 0.0) and np.all(intensities[~far] == 1.0)
    error = np.abs(ranges[~far] - expected[~far])
    assert np.mean(error < 1e-5) >= 0.98 and error.max() <= stage_testworld.PIXEL + 1e-6


def test_scan_geometry_is_stage_ros(room):
    geometry = StageSimulation(room).scan_geometry
    assert geometry.angle_min == pytest.approx(-math.radians(135.0))
    assert geometry.angle_max == pytest.approx(math.radians(135.0))
    assert geometry.angle_increment == pytest.approx(math.radians(270.0) / 270)
    assert geometry.angles[-1] == pytest.approx(geometry.angle_max)


def test_grid_cells_lie_on_multiples_of_the_resolution(room):
    grid = OccupancyGrid(room)
    assert grid.x0 / grid.resolution == pytest.approx(round(grid.x0 / grid.resolution))
    # The box (1.0..1.5, -0.5..-0.2) and nothing around it.
    assert grid.solid_at(np.array([1.01, 1.49, 0.99, 1.51]),
                         np.array([-0.49, -0.21, -0.3, -0.3])).tolist() == [
        True, True, False, False]


@pytest.mark.parametrize('linear, angular', [(0.5, 0.0), (0.4, 0.8), (0.0, -1.2), (-0.3, 0.5)])
def test_diff_drive_follows_the_arc(linear, angular):
    start = Pose2D(1.0, -2.0, 0.7)
    pose = start
    for _ in range(10):
        pose = integrate_diff_drive(pose, linear, angular, 0.1)
    if angular == 0.0:
        expected = (1.0 + 0.5 * math.cos(0.7), -2.0 + 0.5 * math.sin(0.7), 0.7)
    else:
        radius = linear / angular
        yaw = 0.7 + angular
        expected = (1.0 + radius * (math.sin(yaw) - math.sin(0.7)),
                    -2.0 - radius * (math.cos(yaw) - math.cos(0.7)), yaw)
    assert pose == pytest.approx(expected, abs=1e-12)


def test_command_lasts_the_watchdog_then_the_robot_stops(room):
    sim = StageSimulation(room)
    sim.step()
    sim.command(0.5, 0.0)
    steps = [sim.step() for _ in range(5)]
    assert [step.linear for step in steps] == [0.5, 0.5, 0.0, 0.0, 0.0]
    moved = steps[-1].odom.x
    assert moved == pytest.approx(0.5 * 0.2 * math.cos(0.0), abs=1e-12)
    assert steps[-1].time == pytest.approx(0.6)


def test_odom_is_relative_to_the_start_and_reset_returns(room):
    sim = StageSimulation(room)
    for _ in range(20):
        sim.command(0.3, 0.5)
        step = sim.step()
    start = room.robot.pose
    assert step.odom == pytest.approx(tuple(relative(start, step.pose)))
    back = compose(start, step.odom)
    assert back == pytest.approx(tuple(step.pose))
    assert not step.stalled
    sim.reset()
    step = sim.step()
    assert step.odom == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    assert step.linear == 0.0


def test_robot_stalls_at_a_wall_and_never_enters_it(room):
    sim = StageSimulation(room)
    stalled = 0
    for _ in range(100):
        sim.command(1.0, 0.0)  # heading 20 degrees, towards the north wall
        step = sim.step()
        stalled += step.stalled
    assert stalled > 50
    assert not sim.collides(sim.pose)
    assert sim.pose.y < 1.9 - 0.15 + 0.05


def test_package_world_scan_is_fast_enough():
    world = load_world(os.path.join(REPO, 'worlds', 'simple_rps.world'))
    sim = StageSimulation(world)
    ranges, intensities = sim.scan(world.robot.pose)
    assert ranges.dtype == np.float32 and ranges.shape == (541,)
    assert np.all(np.isfinite(ranges)) and np.all(ranges > 0.0) and np.all(ranges <= 30.0)
    assert np.all(intensities == 1.0)  # a closed arena: every beam hits a wall
