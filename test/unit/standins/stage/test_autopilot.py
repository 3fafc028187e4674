"""Tests of the exploration tour: planned clear of walls, followed without a collision."""
import math
import os

import numpy as np
import pytest

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.geometry import Pose2D
from lab3_0036465831.standins.stage.autopilot import PurePursuit, plan_tour
from lab3_0036465831.standins.stage.grid import OccupancyGrid
from lab3_0036465831.standins.stage.world import load_world

from lab3_testing import stage_world as stage_testworld
from lab3_testing.paths import REPO
from lab3_testing.stage_motion import Unscanned


@pytest.fixture(scope='module')
def package_world():
    return load_world(os.path.join(REPO, 'worlds', 'simple_rps.world'))


def solid_points(world):
    grid = OccupancyGrid(world)
    rows, cols = np.nonzero(grid.solid)
    return np.stack([grid.x0 + (cols + 0.5) * grid.resolution,
                     grid.y0 + (rows + 0.5) * grid.resolution], axis=1)


def clearance_along(path, solids, step=0.05):
    points = []
    for start, end in zip(path[:-1], path[1:]):
        count = max(2, int(np.ceil(np.hypot(*(end - start)) / step)) + 1)
        points.append(start + np.linspace(0.0, 1.0, count)[:, None] * (end - start))
    points = np.vstack(points)
    best = np.full(points.shape[0], np.inf)
    for chunk in np.array_split(solids, max(1, solids.shape[0] // 2000)):
        distance = np.hypot(points[:, None, 0] - chunk[None, :, 0],
                            points[:, None, 1] - chunk[None, :, 1])
        best = np.minimum(best, distance.min(axis=1))
    return best


def test_tour_keeps_its_clearance_and_closes(package_world):
    plan = plan_tour(package_world, package_world.robot.pose, clearance=0.55)
    assert plan.path[0] == pytest.approx(plan.path[-1])
    clearance = clearance_along(plan.path, solid_points(package_world))
    # Away from the start (where the robot already is) every point keeps the clearance,
    # less the planning grid's own cell.
    assert clearance.min() >= 0.55 - 0.1
    assert len(plan.waypoints) >= 20


def test_following_the_tour_covers_the_world_without_touching_a_wall(package_world):
    plan = plan_tour(package_world, package_world.robot.pose)
    sim = Unscanned(package_world)   # the follower and the stall never read the laser
    follower = PurePursuit(plan.path, speed=0.6)
    visited = np.zeros(len(plan.waypoints), dtype=bool)
    for _ in range(1300):  # 130 s of sim time
        sim.command(*follower.command(sim.pose))
        step = sim.step()
        assert not step.stalled
        near = np.hypot(plan.waypoints[:, 0] - step.pose.x,
                        plan.waypoints[:, 1] - step.pose.y) < 0.6
        visited |= near
        if follower.laps:
            break
    assert follower.laps == 1
    assert visited.all()


def test_start_inside_an_obstacle_is_an_error(tmp_path):
    world = load_world(stage_testworld.write_test_world(str(tmp_path)))
    with pytest.raises(Lab3Error, match='within'):
        plan_tour(world, Pose2D(2.85, 0.0, 0.0))


def test_pure_pursuit_converges_onto_a_straight_line():
    follower = PurePursuit(np.array([[0.0, 0.0], [10.0, 0.0]]), speed=0.5, loop=False)
    pose = Pose2D(0.0, 0.6, math.radians(30.0))
    for _ in range(150):
        linear, angular = follower.command(pose)
        assert abs(angular) <= 1.0 and 0.0 <= linear <= 0.5
        pose = Pose2D(pose.x + linear * math.cos(pose.yaw) * 0.1,
                      pose.y + linear * math.sin(pose.yaw) * 0.1, pose.yaw + angular * 0.1)
    assert abs(pose.y) < 0.05 and abs(pose.yaw) < 0.1 and pose.x > 5.0


def test_pure_pursuit_turns_on_the_spot_for_a_target_behind():
    follower = PurePursuit(np.array([[0.0, 0.0], [-5.0, 1.0]]), loop=False)
    assert follower.command(Pose2D(0.0, 0.0, 0.0)) == (0.0, pytest.approx(1.0))


@pytest.mark.parametrize('budget', [15.0, 30.0])
def test_a_budget_bounds_the_tour(package_world, budget):
    full = plan_tour(package_world, package_world.robot.pose)
    plan = plan_tour(package_world, package_world.robot.pose, budget=budget)
    start = package_world.robot.pose
    length = float(np.hypot(*np.diff(plan.path, axis=0).T).sum())
    # Lattice points within half the budget; the last leg (back to the start) may exceed it.
    assert 0 < len(plan.waypoints) < len(full.waypoints)
    assert length < 2.5 * budget
    assert plan.path[0] == pytest.approx(plan.path[-1])
    assert np.all(np.hypot(plan.waypoints[:, 0] - start.x,
                           plan.waypoints[:, 1] - start.y) <= budget / 2.0 + 0.1)
