"""A Stage-like 2D simulation of one differential-drive robot with a laser, without ROS.

One call of :meth:`StageSimulation.step` is one world step of Stage 4.3 (``interval_sim``,
100 ms) followed by what stageros does after it, in their order:

1. the robot takes the commanded velocity (clamped to its ``velocity_bounds``; a
   differential drive drops the sideways part); its odometry reads its pose, and the laser
   scans (grid.py, raytrace.py): both still at the pose of the step before;
2. the robot moves one forward Euler step at that velocity (position along the old yaw,
   then the yaw), unless its body would share a cell with an obstacle's: then it does not
   move at all, not even turning (Stage's stall);
3. stageros's watchdog: a command older than ``watchdog`` seconds of sim time (0.2 s)
   is dropped, so the robot stands still from the next step.

So ``/odom``, tf and the scan stamped t describe the robot at the ground truth of t - dt.
Odometry is Stage's perfect ("gps") localisation: the pose in the world frame.
"""
from __future__ import annotations

import math
from typing import NamedTuple, Optional, Tuple

import numpy as np

from lab3_0036465831.geometry import Pose2D
from lab3_0036465831.standins.stage.grid import (REGION_BITS, OccupancyGrid, body_polygons,
                                                 polygon_cells, stage_compose)
from lab3_0036465831.standins.stage.raytrace import Tracer, beam_angles
from lab3_0036465831.standins.stage.world import World, stage_angle

WATCHDOG = 0.2  # seconds of sim time a cmd_vel lasts (stageros's ~base_watchdog_timeout)


class ScanGeometry(NamedTuple):
    """The LaserScan fields that depend only on the world file."""

    angle_min: float
    angle_max: float
    angle_increment: float
    range_min: float
    range_max: float


class Step(NamedTuple):
    """What the simulator reports after one world step."""

    time: float                      # sim seconds
    pose: Pose2D                     # ground truth, world frame, after this step's move
    odom: Pose2D                     # odometry (world frame), read before the move
    linear: float                    # body velocity used in this step, m/s
    angular: float                   # rad/s
    ground_truth_velocity: Tuple[float, float, float]  # world-frame change over the step
    ranges: np.ndarray               # float32 (samples,), scanned before the move
    intensities: np.ndarray          # float32 (samples,): the ranger_return of what was hit
    stalled: bool


def transform_quaternion(yaw: float) -> Tuple[float, float, float, float]:
    """Return the (x, y, z, w) of a yaw as it comes out of a tf::Transform.

    stageros builds its ground truth and its tf from ``setRPY(0, 0, yaw)`` through a
    rotation matrix and back (tf's Matrix3x3), which changes the last bits and, for
    |yaw| >= 2 pi / 3, picks the sign with z >= 0 (so w < 0 when yaw < -2 pi / 3).
    """
    z, w = math.sin(yaw * 0.5), math.cos(yaw * 0.5)
    scale = 2.0 / (z * z + w * w)
    zs = z * scale
    wz, zz = w * zs, z * zs
    m00, m01, m10, m11, m22 = 1.0 - zz, -wz, wz, 1.0 - zz, 1.0
    trace_sum = m00 + m11 + m22
    if trace_sum > 0.0:
        root = math.sqrt(trace_sum + 1.0)
        half = 0.5 / root
        return (0.0, 0.0, (m10 - m01) * half, root * 0.5)
    # The largest diagonal element is m22 (= 1): tf's branch i = 2.
    root = math.sqrt(m22 - m00 - m11 + 1.0)
    half = 0.5 / root
    return (0.0, 0.0, root * 0.5, (m10 - m01) * half)


class StageSimulation:
    """A differential-drive robot with a laser in a rasterised world, stepped by hand.

    Usage: ``sim.command(vx, wz)`` whenever a cmd_vel arrives; ``sim.step()`` every
    world step; ``sim.reset()`` for reset_positions.

    Args:
        world: the parsed world file.
        watchdog: seconds of sim time a command lasts; 0 or less: forever.
    """

    def __init__(self, world: World, watchdog: float = WATCHDOG):
        self.world = world
        self.grid = OccupancyGrid(world)
        self.tracer = Tracer(self.grid)
        self.dt = world.interval_sim
        self._step_ns = int(round(world.interval_sim * 1e9))
        self._watchdog_ns = int(round(watchdog * 1e9))
        laser = world.robot.laser
        self.scan_geometry = ScanGeometry(-laser.fov / 2.0, laser.fov / 2.0,
                                          laser.fov / (laser.samples - 1),
                                          laser.range_min, laser.range_max)
        robot = world.robot
        self._body = body_polygons(robot.size[:2], blocks=robot.blocks)
        self.steps = 0
        self._goal = (0.0, 0.0, 0.0)
        self._command_ns = 0
        self._previous: Optional[Pose2D] = None
        self._last_scan = None   # ((pose, body poses), (ranges, intensities))
        self.reset()

    @property
    def time(self) -> float:
        """Simulated seconds since start (steps * dt)."""
        return self.steps * self._step_ns * 1e-9

    @property
    def time_ns(self) -> int:
        """Simulated nanoseconds since start."""
        return self.steps * self._step_ns

    def reset(self) -> None:
        """Put the robot back at its start pose (stageros's reset_positions).

        As in Stage, the robot is no longer stalled, and the command in effect stays (the
        watchdog still ends it).
        """
        self.pose = self.world.robot.pose
        self.stalled = False
        self._mapped = [self.pose, self.pose]   # where Stage has drawn the body, per layer

    def command(self, linear_x: float, angular_z: float, linear_y: float = 0.0) -> None:
        """Set the commanded velocity (cmd_vel); non-finite commands are ignored."""
        if not all(math.isfinite(v) for v in (linear_x, linear_y, angular_z)):
            return
        self._goal = (float(linear_x), float(linear_y), float(angular_z))
        self._command_ns = self.time_ns

    def body_cells(self, pose: Pose2D) -> Tuple[np.ndarray, np.ndarray]:
        """Return the Stage cells (x, y) of the robot's outline at ``pose``."""
        body = stage_compose(pose, self.world.robot.origin)
        return polygon_cells(body, self._body, self.grid.cells_per_metre)

    def collides(self, pose: Pose2D) -> bool:
        """Return whether the robot's outline at ``pose`` shares a cell with an obstacle."""
        cx, cy = self.body_cells(pose)
        return bool(self.grid.lookup(self.grid.solid, cx, cy).any())

    def scan(self, pose: Pose2D) -> Tuple[np.ndarray, np.ndarray]:
        """Return (ranges, intensities) of the laser with the robot at ``pose``.

        A scan depends only on the pose and on where the body is drawn (the world is
        fixed): a robot standing or stalled gets the last scan again, not traced anew.
        """
        key = (pose, tuple(self._mapped))
        if self._last_scan is None or self._last_scan[0] != key:
            self._last_scan = (key, self._trace(pose))
        ranges, intensities = self._last_scan[1]
        return ranges.copy(), intensities.copy()

    def _trace(self, pose: Pose2D) -> Tuple[np.ndarray, np.ndarray]:
        laser = self.world.robot.laser
        ranger = stage_compose(pose, laser.pose)
        sensor = laser.sensor
        first = stage_compose(ranger, sensor._replace(yaw=sensor.yaw - laser.fov / 2.0))
        angles = beam_angles(first.yaw, self.scan_geometry.angle_increment, laser.samples)
        ranges, intensities = self.tracer.trace(self._regions(), first.x, first.y, angles,
                                                laser.range_max)
        return ranges.astype(np.float32), intensities

    def _regions(self) -> np.ndarray:
        """The grid's regions with the robot's body added (both of Stage's layers)."""
        regions = self.grid.regions.copy()
        offset_x = self.grid.x0_cell >> REGION_BITS
        offset_y = self.grid.y0_cell >> REGION_BITS
        for pose in self._mapped:
            cx, cy = self.body_cells(pose)
            rx, ry = (cx >> REGION_BITS) - offset_x, (cy >> REGION_BITS) - offset_y
            inside = (rx >= 0) & (rx < regions.shape[1]) & (ry >= 0) & (ry < regions.shape[0])
            regions[ry[inside], rx[inside]] = True
        return regions

    def _velocity(self) -> Tuple[float, float]:
        """The commanded velocity as Stage applies it: diff drive, within the bounds."""
        low_x, high_x, _, _, low_a, high_a = self.world.robot.velocity_bounds
        linear, _, angular = self._goal
        return (min(max(linear, low_x), high_x), min(max(angular, low_a), high_a))

    def step(self) -> Step:
        """Advance the world by one step and return the robot's state and scan."""
        linear, angular = self._velocity()
        odom = self.pose
        ranges, intensities = self.scan(self.pose)
        layer = self.steps % 2
        self.steps += 1
        if linear != 0.0 or angular != 0.0:
            move = Pose2D(linear * self.dt, 0.0 * self.dt, stage_angle(angular * self.dt))
            candidate = stage_compose(self.pose, move)
            self.stalled = self.collides(candidate)
            if not self.stalled:
                self.pose = candidate
            self._mapped[layer] = self.pose
        if self._watchdog_ns > 0 and self.time_ns - self._command_ns >= self._watchdog_ns:
            self._goal = (0.0, 0.0, 0.0)
        velocity = (0.0, 0.0, 0.0)
        if self._previous is not None:
            previous = self._previous
            velocity = ((self.pose.x - previous.x) / self.dt,
                        (self.pose.y - previous.y) / self.dt,
                        stage_angle(self.pose.yaw - previous.yaw) / self.dt)
        self._previous = self.pose
        return Step(self.time, self.pose, odom, linear, angular, velocity, ranges,
                    intensities, self.stalled)
