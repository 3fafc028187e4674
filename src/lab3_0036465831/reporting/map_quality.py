"""How well a map lies on the walls it was made of: its points against the ground truth.

A map made from scans with known poses puts its points on the walls. The share of points
within a tolerance of the true walls measures it: a replay too fast for the machine (scans
transformed with stale poses) or a wrong transform smears the walls and the share drops.
The ground truth is the FER stand-in's floor plan (written beside its bag) or the Stage
world that was simulated (its floorplan bitmap, as the simulator's laser sees it).
"""
import math
import os
from typing import Optional

import numpy as np

from lab3_0036465831.geometry import dilate, transform_xy

# How close to a wall a point must be, and the share of points a good map has that close.
WALL_TOLERANCE = 0.05
MIN_ON_WALLS = 0.9


def _xy(points: np.ndarray) -> np.ndarray:
    """Return the (N, 2) x and y of (N, 2) or (N, 3) points."""
    return np.asarray(points, dtype=np.float64).reshape(len(points), -1)[:, :2]


def fer_share_on_walls(bag_path: str, points: np.ndarray,
                       tolerance: float = WALL_TOLERANCE) -> Optional[float]:
    """Return the share of map points (frame map) within ``tolerance`` of the FER bag's walls.

    Args:
        bag_path: the stand-in bag; its floor plan (``<stem>.walls.json``) lies beside it.
        points: (N, 2) or (N, 3) map points in the bag's fixed frame, metres.
        tolerance: metres.

    Returns:
        The share in [0, 1], or None when there are no points or the bag has no floor plan
        beside it (a real bag has no ground truth).

    Raises:
        Lab3Error: the floor plan is there but cannot be read.
    """
    from lab3_0036465831.standins.fer.floorplan import floorplan_path, load_floorplan
    if not len(points) or not os.path.isfile(floorplan_path(bag_path)):
        return None
    plan = load_floorplan(floorplan_path(bag_path))
    return float(np.mean(plan.distance_to_walls(_xy(points)) <= tolerance))


def stage_share_on_walls(world_path: str, points: np.ndarray,
                         tolerance: float = WALL_TOLERANCE) -> Optional[float]:
    """Return the share of Stage map points (frame odom) within ``tolerance`` of the walls.

    The walls are the world's obstacles as the simulated laser sees them, grown by the
    tolerance (a square of cells: a little more than a disc). ``odom`` is the robot's
    odometry origin in the world (where Stage's odometry reads zero).

    Args:
        world_path: the Stage world file that was simulated.
        points: (N, 2) or (N, 3) map points in odom, metres.
        tolerance: metres.

    Returns:
        The share in [0, 1] (points outside the world count as off the walls), or None
        when there are no points.

    Raises:
        Lab3Error: the world file cannot be read.
    """
    from lab3_0036465831.standins.stage.grid import OccupancyGrid
    from lab3_0036465831.standins.stage.world import load_world
    if not len(points):
        return None
    world = load_world(world_path)
    grid = OccupancyGrid(world)
    near = dilate(grid.laser, int(math.ceil(tolerance / grid.resolution)), disc=False)
    rows, cols = near.shape
    x, y = transform_xy(world.robot.odom_origin, _xy(points)).T
    row, col = grid.cell_of(x, y)
    inside = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
    hits = np.zeros(len(points), dtype=bool)
    hits[inside] = near[row[inside], col[inside]]
    return float(hits.mean())
