"""A Stage-like 2D simulation of one differential-drive robot with a laser, without ROS.

The world's obstacles are rasterised, as Stage does, into a grid of square cells of the
world's ``resolution``; cell edges lie on multiples of the resolution. Laser beams are cast
through that grid: a beam's range is the exact distance to the edge of the first solid cell
it enters (Stage's raytrace works on the same kind of grid), and a beam that meets nothing
within ``range_max`` reports exactly ``range_max``.

Casting is vectorised over the beams. Far from obstacles a beam jumps by a distance that a
coarse Chebyshev distance map proves free; near obstacles it advances less than one cell at
a time and checks every cell its segment touches, so no cell is skipped.

The robot moves in fixed steps of ``interval_sim``: each step integrates the commanded body
velocity exactly along its arc, unless the robot's footprint would overlap a solid cell, in
which case the robot stays put (Stage's stall). A command lasts ``watchdog`` seconds of
simulated time (stage_ros: 0.2 s); then the robot stops.
"""
from __future__ import annotations

import math
from typing import NamedTuple, Tuple

import numpy as np

from lab3_0036465831.core.scan_geometry import beam_angles
from lab3_0036465831.standins.stage.world import Pose2D, World

WATCHDOG = 0.2  # seconds of sim time a cmd_vel lasts (stage_ros)
_COARSE_CELL = 0.1  # metres: cell size of the distance map used to jump through free space


def compose(pose: Pose2D, local: Pose2D) -> Pose2D:
    """Return ``pose (+) local``: a pose given in ``pose``'s frame, expressed in the world."""
    cos_yaw, sin_yaw = math.cos(pose.yaw), math.sin(pose.yaw)
    return Pose2D(pose.x + local.x * cos_yaw - local.y * sin_yaw,
                  pose.y + local.x * sin_yaw + local.y * cos_yaw,
                  normalize_angle(pose.yaw + local.yaw))


def relative(origin: Pose2D, pose: Pose2D) -> Pose2D:
    """Return ``pose`` expressed in the frame ``origin`` (Stage's localization formula)."""
    cos_yaw, sin_yaw = math.cos(origin.yaw), math.sin(origin.yaw)
    dx, dy = pose.x - origin.x, pose.y - origin.y
    return Pose2D(dx * cos_yaw + dy * sin_yaw, dy * cos_yaw - dx * sin_yaw,
                  normalize_angle(pose.yaw - origin.yaw))


def normalize_angle(angle: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def integrate_diff_drive(pose: Pose2D, linear: float, angular: float, dt: float) -> Pose2D:
    """Move a unicycle at constant body velocity for ``dt`` seconds, exactly along its arc."""
    yaw_end = pose.yaw + angular * dt
    if abs(angular * dt) < 1e-9:
        mean_yaw = pose.yaw + 0.5 * angular * dt
        dx, dy = linear * dt * math.cos(mean_yaw), linear * dt * math.sin(mean_yaw)
    else:
        radius = linear / angular
        dx = radius * (math.sin(yaw_end) - math.sin(pose.yaw))
        dy = -radius * (math.cos(yaw_end) - math.cos(pose.yaw))
    return Pose2D(pose.x + dx, pose.y + dy, normalize_angle(yaw_end))


class OccupancyGrid:
    """Solid cells of the world, for the laser and for collisions.

    Cell ``(row, col)`` covers ``x0 + col * res <= x < x0 + (col + 1) * res`` and likewise
    in y (row 0 is the lowest y). A one-cell free margin surrounds every obstacle.

    Attributes:
        resolution: cell size, metres.
        x0, y0: world coordinates of the grid's lower-left corner (multiples of resolution).
        laser: (rows, cols) bool, cells that return the laser.
        solid: (rows, cols) bool, cells the robot cannot enter.
    """

    def __init__(self, world: World):
        self.resolution = res = world.resolution
        corners = [np.array([[world.robot.pose.x, world.robot.pose.y]])]
        for obstacle in world.obstacles:
            corners.append(_rectangle_corners(obstacle.pose, obstacle.size))
        corners = np.vstack(corners)
        low = np.floor(corners.min(axis=0) / res) - 2
        high = np.ceil(corners.max(axis=0) / res) + 2
        self.x0, self.y0 = float(low[0] * res), float(low[1] * res)
        cols, rows = int(high[0] - low[0]), int(high[1] - low[1])
        self.laser = np.zeros((rows, cols), dtype=bool)
        self.solid = np.zeros((rows, cols), dtype=bool)
        for obstacle in world.obstacles:
            mask = self._rasterize(obstacle)
            if obstacle.ranger_return:
                self.laser |= mask
            if obstacle.obstacle_return:
                self.solid |= mask
        self._free_jump = _free_jump_map(self.laser, res)

    @property
    def shape(self) -> Tuple[int, int]:
        """(rows, cols)."""
        return self.laser.shape

    def cell_of(self, x: np.ndarray, y: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Return the (row, col) indices of the cells holding points (may be out of range)."""
        col = np.floor((np.asarray(x) - self.x0) / self.resolution).astype(np.int64)
        row = np.floor((np.asarray(y) - self.y0) / self.resolution).astype(np.int64)
        return row, col

    def solid_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Return whether points lie in cells the robot cannot enter (outside: free)."""
        row, col = self.cell_of(x, y)
        inside = (row >= 0) & (row < self.shape[0]) & (col >= 0) & (col < self.shape[1])
        result = np.zeros(np.shape(row), dtype=bool)
        result[inside] = self.solid[row[inside], col[inside]]
        return result

    def _rasterize(self, obstacle) -> np.ndarray:
        """Mark the cells an obstacle's rectangle (or its solid pixels) covers.

        Each cell is tested at several points (enough that no bitmap pixel falls between
        them), so thin walls are not lost when pixels are smaller than cells.
        """
        res = self.resolution
        rows, cols = self.shape
        size_x, size_y = obstacle.size
        if obstacle.solid is not None:
            pixel = min(size_x / obstacle.solid.shape[1], size_y / obstacle.solid.shape[0])
            per_cell = int(min(8, max(1, math.ceil(res / pixel) + 1)))
        else:
            per_cell = 1
        mask = np.zeros((rows, cols), dtype=bool)
        offsets = (np.arange(per_cell) + 0.5) / per_cell * res
        cos_yaw, sin_yaw = math.cos(obstacle.pose.yaw), math.sin(obstacle.pose.yaw)
        col_x = self.x0 + np.arange(cols) * res
        row_y = self.y0 + np.arange(rows) * res
        for offset_y in offsets:
            world_y = (row_y + offset_y)[:, None] - obstacle.pose.y
            for offset_x in offsets:
                world_x = (col_x + offset_x)[None, :] - obstacle.pose.x
                local_u = world_x * cos_yaw + world_y * sin_yaw
                local_v = -world_x * sin_yaw + world_y * cos_yaw
                frac_u = local_u / size_x + 0.5
                frac_v = 0.5 - local_v / size_y
                inside = (frac_u >= 0.0) & (frac_u < 1.0) & (frac_v >= 0.0) & (frac_v < 1.0)
                if obstacle.solid is None:
                    mask |= inside
                    continue
                height, width = obstacle.solid.shape
                pixel_col = np.clip((frac_u * width).astype(np.int64), 0, width - 1)
                pixel_row = np.clip((frac_v * height).astype(np.int64), 0, height - 1)
                mask |= inside & obstacle.solid[pixel_row, pixel_col]
        return mask

    def cast(self, origin_x: float, origin_y: float, angles: np.ndarray,
             range_max: float) -> Tuple[np.ndarray, np.ndarray]:
        """Cast beams from one point; return their ranges and whether each hit something.

        Args:
            origin_x, origin_y: the laser's position in the world.
            angles: (N,) beam directions in the world, radians.
            range_max: beams meeting nothing closer report exactly this.

        Returns:
            ``(ranges, hit)``: (N,) float64 and (N,) bool.
        """
        rows, cols = self.shape
        dir_x = np.cos(angles)
        dir_y = np.sin(angles)
        count = angles.shape[0]
        ranges = np.full(count, float(range_max))
        hit = np.zeros(count, dtype=bool)
        row0, col0 = self.cell_of(origin_x, origin_y)
        if not (0 <= row0 < rows and 0 <= col0 < cols):
            return ranges, hit  # outside the grid there is nothing to hit
        if self.laser[row0, col0]:
            ranges[:] = 0.0
            hit[:] = True
            return ranges, hit
        with np.errstate(divide='ignore', invalid='ignore'):
            inv_x = np.where(dir_x != 0.0, 1.0 / dir_x, np.inf)
            inv_y = np.where(dir_y != 0.0, 1.0 / dir_y, np.inf)
            self._march(origin_x, origin_y, dir_x, dir_y, inv_x, inv_y, range_max,
                        ranges, hit, row0, col0)
        return ranges, hit

    def _march(self, origin_x, origin_y, dir_x, dir_y, inv_x, inv_y, range_max,
               ranges, hit, row0, col0) -> None:
        """Advance every beam until it hits, leaves the grid or passes range_max."""
        res = self.resolution
        rows, cols = self.shape
        count = dir_x.shape[0]
        active = np.arange(count)
        travelled = np.zeros(count)
        row = np.full(count, row0)
        col = np.full(count, col0)
        fine_step = 0.999 * res
        while active.size:
            t_now = travelled[active]
            jump = self._free_jump[row[active], col[active]]
            step = np.where(jump > fine_step, jump, fine_step)
            t_next = t_now + step
            x_next = origin_x + t_next * dir_x[active]
            y_next = origin_y + t_next * dir_y[active]
            row_next = np.floor((y_next - self.y0) / res).astype(np.int64)
            col_next = np.floor((x_next - self.x0) / res).astype(np.int64)
            row_now, col_now = row[active], col[active]
            fine = jump <= fine_step
            # For fine steps (< one cell), find the cell crossed between the two, if any.
            d_row = row_next - row_now
            d_col = col_next - col_now
            both = fine & (d_row != 0) & (d_col != 0)
            boundary_x = self.x0 + (col_now + (d_col > 0)) * res
            boundary_y = self.y0 + (row_now + (d_row > 0)) * res
            t_cross_x = (boundary_x - origin_x) * inv_x[active]
            t_cross_y = (boundary_y - origin_y) * inv_y[active]
            x_first = t_cross_x < t_cross_y
            mid_row = np.where(x_first, row_now, row_next)
            mid_col = np.where(x_first, col_next, col_now)
            out_next = (row_next < 0) | (row_next >= rows) | (col_next < 0) | (col_next >= cols)
            out_mid = (mid_row < 0) | (mid_row >= rows) | (mid_col < 0) | (mid_col >= cols)
            mid_hit = both & ~out_mid
            mid_hit[mid_hit] = self.laser[mid_row[mid_hit], mid_col[mid_hit]]
            next_hit = fine & ~out_next & ~mid_hit
            next_hit[next_hit] = self.laser[row_next[next_hit], col_next[next_hit]]
            # The entry distance into the cell that was hit.
            t_mid = np.minimum(t_cross_x, t_cross_y)
            t_entry_next = np.where(both, np.maximum(t_cross_x, t_cross_y),
                                    np.where(d_col != 0, t_cross_x, t_cross_y))
            t_hit = np.where(mid_hit, t_mid, t_entry_next)
            stopped = mid_hit | next_hit
            beams_hit = active[stopped]
            within = t_hit[stopped] < range_max
            ranges[beams_hit[within]] = t_hit[stopped][within]
            hit[beams_hit[within]] = True
            done = stopped | out_next | (t_next >= range_max) | (both & out_mid)
            keep = ~done
            travelled[active[keep]] = t_next[keep]
            row[active[keep]] = row_next[keep]
            col[active[keep]] = col_next[keep]
            active = active[keep]


def _rectangle_corners(pose: Pose2D, size: Tuple[float, float]) -> np.ndarray:
    half_x, half_y = size[0] / 2.0, size[1] / 2.0
    local = np.array([[-half_x, -half_y], [half_x, -half_y], [half_x, half_y],
                      [-half_x, half_y]])
    cos_yaw, sin_yaw = math.cos(pose.yaw), math.sin(pose.yaw)
    rotation = np.array([[cos_yaw, -sin_yaw], [sin_yaw, cos_yaw]])
    return local @ rotation.T + np.array([pose.x, pose.y])


def _free_jump_map(solid: np.ndarray, res: float) -> np.ndarray:
    """Return, per cell, a distance a beam starting anywhere in the cell may travel freely.

    The grid is pooled into coarse blocks; a block at Chebyshev distance k (in blocks) from
    the nearest block holding a solid cell is surrounded by k - 1 rings of free blocks, so
    every point in it is at least (k - 1) * block size from any solid cell.
    """
    block = max(1, int(round(_COARSE_CELL / res)))
    rows, cols = solid.shape
    coarse_rows, coarse_cols = -(-rows // block), -(-cols // block)
    padded = np.zeros((coarse_rows * block, coarse_cols * block), dtype=bool)
    padded[:rows, :cols] = solid
    coarse = padded.reshape(coarse_rows, block, coarse_cols, block).any(axis=(1, 3))
    distance = np.where(coarse, 0, -1)
    reached = coarse.copy()
    level = 0
    if not reached.any():
        distance[:] = coarse_rows + coarse_cols
    while not reached.all():
        level += 1
        grown = reached.copy()
        grown[1:, :] |= reached[:-1, :]
        grown[:-1, :] |= reached[1:, :]
        grown2 = grown.copy()
        grown2[:, 1:] |= grown[:, :-1]
        grown2[:, :-1] |= grown[:, 1:]
        distance[grown2 & ~reached] = level
        reached = grown2
    jump_coarse = np.maximum(distance - 1, 0) * block * res
    jump = np.repeat(np.repeat(jump_coarse, block, axis=0), block, axis=1)
    return jump[:rows, :cols]


class ScanGeometry(NamedTuple):
    """The LaserScan fields that depend only on the world file."""

    angle_min: float
    angle_max: float
    angle_increment: float
    range_min: float
    range_max: float
    angles: np.ndarray  # (samples,) beam angles in the laser frame


class Step(NamedTuple):
    """What the simulator reports after one world step."""

    time: float                      # sim seconds
    pose: Pose2D                     # ground truth, world frame
    odom: Pose2D                     # relative to the odometry origin
    linear: float                    # commanded body velocity in effect, m/s
    angular: float                   # rad/s
    ground_truth_velocity: Tuple[float, float, float]  # world-frame finite difference
    ranges: np.ndarray               # float32 (samples,)
    intensities: np.ndarray          # float32 (samples,): 1.0 where a beam hit
    stalled: bool


class StageSimulation:
    """A differential-drive robot with a laser in a rasterised world, stepped by hand.

    Usage: ``sim.command(v, w)`` whenever a cmd_vel arrives; ``sim.step()`` every world step.
    """

    def __init__(self, world: World, watchdog: float = WATCHDOG):
        self.world = world
        self.grid = OccupancyGrid(world)
        self.dt = world.interval_sim
        self._watchdog_steps = int(round(watchdog / self.dt))
        laser = world.robot.laser
        increment = laser.fov / (laser.samples - 1)
        angles = beam_angles(-laser.fov / 2.0, increment, laser.samples)
        self.scan_geometry = ScanGeometry(-laser.fov / 2.0, laser.fov / 2.0, increment,
                                          laser.range_min, laser.range_max, angles)
        robot = world.robot
        spacing = world.resolution / 2.0
        half_x, half_y = robot.size[0] / 2.0, robot.size[1] / 2.0
        grid_u = np.linspace(-half_x, half_x, max(2, int(math.ceil(2 * half_x / spacing)) + 1))
        grid_v = np.linspace(-half_y, half_y, max(2, int(math.ceil(2 * half_y / spacing)) + 1))
        footprint_u, footprint_v = np.meshgrid(grid_u, grid_v)
        self._footprint = np.stack([footprint_u.ravel() + robot.origin.x,
                                    footprint_v.ravel() + robot.origin.y], axis=1)
        self.steps = 0
        self.reset()

    @property
    def time(self) -> float:
        """Simulated seconds since start (steps * dt, exactly as Stage counts)."""
        return self.steps * self.dt

    def reset(self) -> None:
        """Put the robot back at its start pose, stopped (stage_ros's reset_positions)."""
        self.pose = self.world.robot.pose
        self._command = (0.0, 0.0)
        self._command_step = -10 ** 9

    def command(self, linear: float, angular: float) -> None:
        """Set the body velocity; it holds for the watchdog time from now."""
        if not (math.isfinite(linear) and math.isfinite(angular)):
            return
        self._command = (float(linear), float(angular))
        self._command_step = self.steps

    def collides(self, pose: Pose2D) -> bool:
        """Return whether the robot's footprint at ``pose`` overlaps a solid cell."""
        cos_yaw, sin_yaw = math.cos(pose.yaw), math.sin(pose.yaw)
        x = pose.x + self._footprint[:, 0] * cos_yaw - self._footprint[:, 1] * sin_yaw
        y = pose.y + self._footprint[:, 0] * sin_yaw + self._footprint[:, 1] * cos_yaw
        return bool(self.grid.solid_at(x, y).any())

    def scan(self, pose: Pose2D) -> Tuple[np.ndarray, np.ndarray]:
        """Return (ranges, intensities) of the laser with the robot at ``pose``."""
        laser = self.world.robot.laser
        laser_pose = compose(pose, laser.pose)
        ranges, hit = self.grid.cast(laser_pose.x, laser_pose.y,
                                     laser_pose.yaw + self.scan_geometry.angles,
                                     laser.range_max)
        return ranges.astype(np.float32), hit.astype(np.float32)

    def step(self) -> Step:
        """Advance the world by one step and return the robot's state and scan."""
        moving = self.steps - self._command_step < self._watchdog_steps
        linear, angular = self._command if moving else (0.0, 0.0)
        previous = self.pose
        candidate = integrate_diff_drive(previous, linear, angular, self.dt)
        stalled = (linear != 0.0 or angular != 0.0) and self.collides(candidate)
        if not stalled:
            self.pose = candidate
        self.steps += 1
        ranges, intensities = self.scan(self.pose)
        ground_truth_velocity = ((self.pose.x - previous.x) / self.dt,
                                 (self.pose.y - previous.y) / self.dt,
                                 normalize_angle(self.pose.yaw - previous.yaw) / self.dt)
        return Step(self.time, self.pose, relative(self.world.robot.odom_origin, self.pose),
                    linear, angular, ground_truth_velocity, ranges, intensities, stalled)
