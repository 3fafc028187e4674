"""An exploration tour over a known Stage world: plan it, then follow it with pure pursuit.

The tour visits points of a lattice over the world's free space, each far enough from every
wall that the robot cannot touch one; consecutive points are joined by shortest paths on a
grid of the world whose obstacles are grown by that clearance, and the paths are shortened
wherever a straight line stays clear. A length budget (what the robot can drive in the time
it has) bounds the tour, and with it the planning time on large worlds. The robot follows
the resulting polyline with a pure pursuit controller, turning on the spot where the path
bends sharply, and loops the tour.
"""
from __future__ import annotations

import heapq
import math
from typing import List, NamedTuple, Optional, Tuple

import numpy as np

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.geometry import Pose2D, dilate, pool_any, wrap_angle
from lab3_0036465831.standins.stage.grid import OccupancyGrid
from lab3_0036465831.standins.stage.world import World

PLAN_CELL = 0.1        # metres: cell size of the planning grid
_SQRT2 = math.sqrt(2.0)


class TourPlan(NamedTuple):
    """A closed tour: the polyline to drive and the lattice points it visits."""

    path: np.ndarray       # (N, 2) world coordinates, metres
    waypoints: np.ndarray  # (K, 2)


class _PlanGrid:
    """The world pooled into PLAN_CELL cells, obstacles grown by a clearance."""

    def __init__(self, world: World, clearance: float):
        grid = OccupancyGrid(world)
        block = max(1, int(round(PLAN_CELL / grid.resolution)))
        self.cell = block * grid.resolution
        self.x0, self.y0 = grid.x0, grid.y0
        # Obstacles grown by a disc of the clearance radius (plus half a cell of slack).
        radius = int(math.ceil(clearance / self.cell + 0.5))
        self.blocked = dilate(pool_any(grid.solid | grid.laser, block), radius)

    def cell_of(self, x: float, y: float) -> Tuple[int, int]:
        return (int(math.floor((y - self.y0) / self.cell)),
                int(math.floor((x - self.x0) / self.cell)))

    def center(self, row: int, col: int) -> Tuple[float, float]:
        return (self.x0 + (col + 0.5) * self.cell, self.y0 + (row + 0.5) * self.cell)

    def free(self, row: int, col: int) -> bool:
        rows, cols = self.blocked.shape
        return 0 <= row < rows and 0 <= col < cols and not self.blocked[row, col]

    def line_free(self, start: Tuple[float, float], end: Tuple[float, float]) -> bool:
        length = math.hypot(end[0] - start[0], end[1] - start[1])
        count = max(2, int(math.ceil(length / (self.cell / 3.0))) + 1)
        for fraction in np.linspace(0.0, 1.0, count):
            row, col = self.cell_of(start[0] + fraction * (end[0] - start[0]),
                                    start[1] + fraction * (end[1] - start[1]))
            if not self.free(row, col):
                return False
        return True

    def distances_from(self, start: Tuple[int, int], limit: float = np.inf,
                       goals: Optional[set] = None) -> Tuple[np.ndarray, np.ndarray]:
        """Dijkstra over free cells (8-connected); return distances and predecessors.

        Args:
            start: the (row, col) to measure from.
            limit: stop beyond this path length (cells); farther cells stay at infinity.
            goals: stop as soon as one of these cells is reached.
        """
        rows, cols = self.blocked.shape
        distance = np.full((rows, cols), np.inf)
        parent = np.full((rows, cols), -1, dtype=np.int64)
        distance[start] = 0.0
        queue = [(0.0, start)]
        moves = [(d_row, d_col, _SQRT2 if d_row and d_col else 1.0)
                 for d_row in (-1, 0, 1) for d_col in (-1, 0, 1) if d_row or d_col]
        while queue:
            cost, (row, col) = heapq.heappop(queue)
            if cost > distance[row, col]:
                continue
            if cost > limit or (goals is not None and (row, col) in goals):
                break
            for d_row, d_col, step in moves:
                next_row, next_col = row + d_row, col + d_col
                if not self.free(next_row, next_col):
                    continue
                if d_row and d_col and not (self.free(row + d_row, col)
                                            and self.free(row, col + d_col)):
                    continue  # no corner cutting
                new_cost = cost + step
                if new_cost < distance[next_row, next_col]:
                    distance[next_row, next_col] = new_cost
                    parent[next_row, next_col] = row * cols + col
                    heapq.heappush(queue, (new_cost, (next_row, next_col)))
        return distance, parent

    def path_to(self, parent: np.ndarray, goal: Tuple[int, int]) -> List[Tuple[float, float]]:
        cols = self.blocked.shape[1]
        cells = [goal]
        while parent[cells[-1]] >= 0:
            index = int(parent[cells[-1]])
            cells.append((index // cols, index % cols))
        return [self.center(row, col) for row, col in reversed(cells)]


def plan_tour(world: World, start: Pose2D, clearance: float = 0.55,
              spacing: float = 1.5, budget: float = np.inf) -> TourPlan:
    """Plan a closed exploration tour of the world's free space from ``start``.

    Args:
        world: the parsed world (its obstacles).
        start: the robot's pose in the world.
        clearance: the least distance from the robot's centre to any obstacle, metres.
        spacing: the lattice pitch of the points to visit, metres.
        budget: the longest tour worth planning, metres (what the robot can drive): only
            points within half of it from the start are visited, and no more once the
            tour is that long.

    Returns:
        The tour; its path starts at ``start`` and returns to it.

    Raises:
        Lab3Error: the start is not clear of obstacles or nothing can be reached.
    """
    grid = _PlanGrid(world, clearance)
    start_cell = grid.cell_of(start.x, start.y)
    if not grid.free(*start_cell):
        raise Lab3Error('the start pose (%.2f, %.2f) is within %.2f m of an obstacle'
                        % (start.x, start.y, clearance))
    distance, _ = grid.distances_from(start_cell, limit=budget / 2.0 / grid.cell)
    rows, cols = grid.blocked.shape
    pitch = max(1, int(round(spacing / grid.cell)))
    candidates = []
    for row in range(pitch // 2, rows, pitch):
        for col in range(pitch // 2, cols, pitch):
            # Snap each lattice point to the reachable cell nearest to it within half a pitch.
            window = distance[max(0, row - pitch // 2):row + pitch // 2 + 1,
                              max(0, col - pitch // 2):col + pitch // 2 + 1]
            if not np.isfinite(window).any():
                continue
            best = None
            for d_row in range(-(pitch // 2), pitch // 2 + 1):
                for d_col in range(-(pitch // 2), pitch // 2 + 1):
                    cell = (row + d_row, col + d_col)
                    if grid.free(*cell) and np.isfinite(distance[cell]):
                        offset = d_row * d_row + d_col * d_col
                        if best is None or offset < best[0]:
                            best = (offset, cell)
            if best is not None:
                candidates.append(best[1])
    if not candidates:
        raise Lab3Error('no free space to explore around the start pose')
    # Greedy tour: always go to the nearest unvisited point (by path length).
    order = []
    current = start_cell
    remaining = set(candidates)
    path: List[Tuple[float, float]] = [(start.x, start.y)]
    length = 0.0
    while remaining or current != start_cell:
        if remaining and length < budget:
            distance, parent = grid.distances_from(current, goals=remaining)
            reached = [cell for cell in remaining if np.isfinite(distance[cell])]
            if not reached:
                remaining = set()
                continue
            goal = min(reached, key=lambda cell: (distance[cell], cell))
            remaining.discard(goal)
            order.append(goal)
        else:
            remaining = set()
            distance, parent = grid.distances_from(current, goals={start_cell})
            goal = start_cell  # close the tour
        # Each leg is shortened on its own, so that every lattice point stays on the tour.
        leg = [path[-1]] + grid.path_to(parent, goal)[1:]
        leg = _shortcut(grid, leg)
        length += float(sum(math.hypot(b[0] - a[0], b[1] - a[1])
                            for a, b in zip(leg[:-1], leg[1:])))
        path.extend(leg[1:])
        current = goal
    path.append((start.x, start.y))
    waypoints = np.array([grid.center(*cell) for cell in order])
    return TourPlan(np.array(path), waypoints)


def _shortcut(grid: _PlanGrid, path: List[Tuple[float, float]]) -> List[Tuple[float, float]]:
    """Drop path points wherever a straight line between farther points stays clear."""
    result = [path[0]]
    index = 0
    while index < len(path) - 1:
        farthest = index + 1
        for candidate in range(min(len(path) - 1, index + 60), index + 1, -1):
            if grid.line_free(path[index], path[candidate]):
                farthest = candidate
                break
        result.append(path[farthest])
        index = farthest
    return result


class PurePursuit:
    """Follow a polyline: steer towards the point a look-ahead distance along it.

    Args:
        path: (N, 2) polyline, metres.
        speed: cruise speed, m/s.
        turn_rate: the largest turn rate, rad/s.
        lookahead: look-ahead distance, metres.
        loop: start again at the beginning after the end.
    """

    def __init__(self, path: np.ndarray, speed: float = 0.5, turn_rate: float = 1.0,
                 lookahead: float = 0.5, loop: bool = True):
        self.path = np.asarray(path, dtype=np.float64).reshape(-1, 2)
        if self.path.shape[0] < 2:
            raise Lab3Error('a path needs at least two points')
        self.speed = speed
        self.turn_rate = turn_rate
        self.lookahead = lookahead
        self.loop = loop
        self.segment = 0
        self.laps = 0

    def command(self, pose: Pose2D) -> Tuple[float, float]:
        """Return ``(linear, angular)`` for the robot at ``pose``."""
        target = self._target(pose)
        if target is None:
            return 0.0, 0.0
        heading_error = wrap_angle(math.atan2(target[1] - pose.y, target[0] - pose.x)
                                   - pose.yaw)
        if abs(heading_error) > math.radians(50.0):
            return 0.0, math.copysign(self.turn_rate, heading_error)
        distance = math.hypot(target[0] - pose.x, target[1] - pose.y)
        curvature = 2.0 * math.sin(heading_error) / max(distance, 1e-6)
        linear = self.speed * max(0.3, math.cos(heading_error))
        angular = float(np.clip(linear * curvature, -self.turn_rate, self.turn_rate))
        return linear, angular

    def _target(self, pose: Pose2D) -> Optional[Tuple[float, float]]:
        """Advance past segments the robot has finished; return the look-ahead point."""
        while True:
            start, end = self.path[self.segment], self.path[self.segment + 1]
            along = end - start
            length = float(np.hypot(*along))
            to_end = math.hypot(end[0] - pose.x, end[1] - pose.y)
            if to_end > self.lookahead or length == 0.0 and to_end > 1e-3:
                break
            if self.segment + 2 < self.path.shape[0]:
                self.segment += 1
            elif self.loop:
                self.segment = 0
                self.laps += 1
            else:
                return None if to_end < 0.1 else (float(end[0]), float(end[1]))
        # The look-ahead point: the look-ahead distance beyond the robot's projection onto
        # the segment (a carrot that exists even when the robot is off the path).
        if length == 0.0:
            return float(end[0]), float(end[1])
        projection = float((np.array([pose.x, pose.y]) - start) @ along) / (length * length)
        fraction = min(1.0, max(0.0, projection) + self.lookahead / length)
        point = start + fraction * along
        return float(point[0]), float(point[1])
