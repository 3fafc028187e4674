"""The stand-in fer-bc-ground-floor.bag: a robot mission through the floor plan, as a bag.

What the course's bag holds, as far as the assignment tells (a real robot's mission, its
localization in tf, a scan topic not called ``scan``, invalid returns exactly 0), made up:
- ``/tf``: ``map -> base_link``, the localization solution, at 50 Hz;
- ``/tf_static``: ``base_link -> laser``, the laser's fixed mount, latched;
- ``/scan_front``: a Hokuyo-like 2D laser (1081 beams over 270 degrees, 40 Hz, 30 m), frame
  ``laser``, small range noise rounded to millimetres, exactly 0.0 for no return (glass,
  open space, beyond range, grazing-angle dropouts).
The robot stands still for the first 25 s, drives a loop of about 200 m at walking speed
through corridors, two rooms and the hall, and stops near where it started.

The mission is deterministic: the same seed gives the same bag, byte for byte.
"""
from __future__ import annotations

import math
import os
import time
from typing import Iterator, NamedTuple, Tuple

import genpy
import numpy as np

from lab3_0036465831.geometry import rotate_translate
from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.output_file import atomic_output
from lab3_0036465831.ros_io import bagwrite
from lab3_0036465831.ros_io.frames import TF_STATIC_TOPIC, TF_TOPIC
from lab3_0036465831.standins.fer import floorplan, raycast
from lab3_0036465831.standins.fer.floorplan import GLASS, FloorPlan
from lab3_0036465831.core.scan_geometry import beam_angles
from lab3_0036465831.ros_io.msgs import connection_header, laser_scan, planar_transform

FIXED_FRAME = 'map'
BASE_FRAME = 'base_link'
LASER_FRAME = 'laser'
SCAN_TOPIC = '/scan_front'

# The laser's mount on the robot: ahead of and above the base, looking forward.
LASER_OFFSET = (0.30, 0.0, 0.25)
LASER_YAW = 0.0

# A Hokuyo UTM-30LX as urg_node reports it.
BEAM_COUNT = 1081
ANGLE_MIN = -3.0 * math.pi / 4.0
ANGLE_INCREMENT = math.radians(0.25)
RANGE_MIN = 0.02
RANGE_MAX = 30.0
SCAN_RATE = 40.0
SCAN_TIME = 1.0 / SCAN_RATE
TIME_INCREMENT = SCAN_TIME / 1440.0  # 1440 steps per revolution, 1081 of them used
RANGE_NOISE = 0.01
# Beams meeting a wall this obliquely (cosine of incidence) may return nothing.
GRAZING_COSINE = 0.08
GRAZING_DROPOUT = 0.5

TF_RATE = 50.0
STILL_START = 25.0
STILL_END = 4.0
START_TIME = 1489148000.0  # a March 2017 afternoon

# Publishers as a real robot's bag names them in its connection headers.
CALLERIDS = {
    TF_TOPIC: '/localization',
    TF_STATIC_TOPIC: '/robot_state_publisher',
    SCAN_TOPIC: '/urg_node_front',
}

# Waypoints of base_link in the map (metres): main corridor east, a loop in a south room,
# the east corridor north, the hall west between the pillars, the back corridor, a loop in
# the north-west room, back through the hall and the main corridor to near the start.
WAYPOINTS = (
    (3.0, 11.5), (27.5, 11.5),
    (27.5, 8.0), (29.5, 5.5), (27.5, 3.0), (25.5, 5.5), (27.5, 8.0), (27.5, 11.5),
    (45.5, 11.5), (45.5, 32.5), (23.0, 32.5), (23.0, 26.5), (6.5, 26.5),
    (6.5, 30.5), (8.5, 34.0), (6.5, 37.0), (3.5, 34.0), (6.5, 30.5), (6.5, 26.5),
    (23.0, 26.5), (23.0, 11.5), (4.0, 11.5),
)
CRUISE_SPEED = 0.95
LATERAL_ACCELERATION = 0.35
ACCELERATION = 0.4
PATH_STEP = 0.02
CORNER_SMOOTHING = 0.5


class Trajectory(NamedTuple):
    """Poses of base_link in the map as a function of time since the bag's start.

    Attributes:
        times: (N,) seconds since the start, increasing.
        x, y, yaw: (N,) pose samples; interpolate between them.
    """

    times: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray

    @property
    def duration(self) -> float:
        """Seconds from the start to the end of the mission."""
        return float(self.times[-1])

    def at(self, times: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return ``(x, y, yaw)`` interpolated at the given times (seconds since start)."""
        times = np.asarray(times, dtype=np.float64)
        x = np.interp(times, self.times, self.x)
        y = np.interp(times, self.times, self.y)
        yaw = np.interp(times, self.times, self.yaw)
        return x, y, yaw


def smooth_path(waypoints, step: float = PATH_STEP,
                smoothing: float = CORNER_SMOOTHING) -> np.ndarray:
    """Return the waypoints' polyline resampled every ``step`` metres, corners rounded.

    The polyline is sampled evenly by arc length and filtered with a Gaussian of
    ``smoothing`` metres (the ends held in place), which rounds each corner the way a
    driven robot cuts it.
    """
    points = np.asarray(waypoints, dtype=np.float64)
    lengths = np.hypot(*np.diff(points, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(lengths)])
    samples = np.arange(0.0, arc[-1], step)
    path = np.column_stack([np.interp(samples, arc, points[:, 0]),
                            np.interp(samples, arc, points[:, 1])])
    path = np.vstack([path, points[-1]])
    sigma = smoothing / step
    half = int(math.ceil(3 * sigma))
    kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma) ** 2)
    kernel /= kernel.sum()
    padded = np.pad(path, ((half, half), (0, 0)), mode='edge')
    return np.column_stack([np.convolve(padded[:, axis], kernel, mode='valid')
                            for axis in range(2)])


def mission(waypoints=WAYPOINTS, still_start: float = STILL_START,
            still_end: float = STILL_END, cruise_speed: float = CRUISE_SPEED) -> Trajectory:
    """Return the robot's trajectory: still, then along the smoothed waypoints, then still.

    The speed is the cruise speed, less in curves (bounded lateral acceleration), ramping
    up from and down to standstill with bounded acceleration. The heading follows the path.
    """
    path = smooth_path(waypoints)
    steps = np.hypot(*np.diff(path, axis=0).T)
    keep = np.concatenate([[True], steps > 1e-9])
    path = path[keep]
    steps = np.hypot(*np.diff(path, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    heading = np.unwrap(np.arctan2(np.gradient(path[:, 1]), np.gradient(path[:, 0])))
    curvature = np.abs(np.gradient(heading) / np.maximum(np.gradient(arc), 1e-9))
    speed = np.minimum(cruise_speed,
                       np.sqrt(LATERAL_ACCELERATION / np.maximum(curvature, 1e-9)))
    speed[0] = speed[-1] = 0.0
    # Bounded acceleration: v^2 grows by at most 2 a ds, forwards and backwards.
    for index in range(1, speed.size):
        speed[index] = min(speed[index],
                           math.sqrt(speed[index - 1] ** 2 + 2 * ACCELERATION * steps[index - 1]))
    for index in range(speed.size - 2, -1, -1):
        speed[index] = min(speed[index],
                           math.sqrt(speed[index + 1] ** 2 + 2 * ACCELERATION * steps[index]))
    mean_speed = 0.5 * (speed[1:] + speed[:-1])
    elapsed = np.concatenate([[0.0], np.cumsum(steps / np.maximum(mean_speed, 1e-3))])
    times = np.concatenate([[0.0], still_start + elapsed,
                            [still_start + elapsed[-1] + still_end]])
    x = np.concatenate([[path[0, 0]], path[:, 0], [path[-1, 0]]])
    y = np.concatenate([[path[0, 1]], path[:, 1], [path[-1, 1]]])
    yaw = np.concatenate([[heading[0]], heading, [heading[-1]]])
    return Trajectory(times, x, y, yaw)


def laser_poses(x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Return the laser's (B, 2) positions and (B,) headings for base_link poses.

    The headings are ``yaw + LASER_YAW`` as given (not wrapped): the ray caster wraps what
    it compares.
    """
    origins = np.column_stack(rotate_translate(LASER_OFFSET[0], LASER_OFFSET[1], yaw, x, y))
    return origins, yaw + LASER_YAW


def simulate_ranges(plan: FloorPlan, origins: np.ndarray, headings: np.ndarray,
                    rng: np.random.Generator) -> np.ndarray:
    """Return (B, 1081) float32 laser ranges as the stand-in sensor reports them.

    Nearest hits get Gaussian noise and are rounded to millimetres; a beam whose nearest
    hit is glass, that hits nothing within range_max, that hits closer than range_min, or
    that meets a wall at a grazing angle (at random) reads exactly 0.0.
    """
    ranges, hits = raycast.cast_scans(origins, headings, ANGLE_MIN, ANGLE_INCREMENT,
                                      BEAM_COUNT, plan.segments)
    noisy = ranges + rng.normal(0.0, RANGE_NOISE, ranges.shape)
    noisy = np.round(noisy, 3)
    no_return = ~np.isfinite(ranges) | (noisy >= RANGE_MAX) | (noisy < RANGE_MIN)
    hit_any = hits >= 0
    glass = np.zeros_like(hit_any)
    glass[hit_any] = plan.kinds[hits[hit_any]] == GLASS
    no_return |= glass
    # Grazing incidence: the cosine between the beam and the wall's normal.
    directions = headings[:, None] + beam_angles(ANGLE_MIN, ANGLE_INCREMENT, BEAM_COUNT)[None, :]
    segment = plan.segments[np.maximum(hits, 0)]
    wall_angle = np.arctan2(segment[..., 3] - segment[..., 1], segment[..., 2] - segment[..., 0])
    incidence = np.abs(np.sin(directions - wall_angle))
    grazing = hit_any & (incidence < GRAZING_COSINE) & (rng.random(ranges.shape)
                                                        < GRAZING_DROPOUT)
    no_return |= grazing
    noisy[no_return] = 0.0
    return noisy.astype(np.float32)


class MissionData(NamedTuple):
    """Everything the bag holds, as arrays (times are seconds since START_TIME)."""

    tf_times: np.ndarray
    tf_poses: np.ndarray      # (T, 3) x, y, yaw of base_link in map
    scan_times: np.ndarray
    scan_ranges: np.ndarray   # (N, 1081) float32


def simulate(plan: FloorPlan, trajectory: Trajectory, seed: int = 3,
             batch_size: int = 256) -> MissionData:
    """Sample the trajectory for tf and cast every scan.

    Args:
        plan: the floor plan.
        trajectory: the robot's mission.
        seed: seeds the scan timing jitter, the range noise and the dropouts.
        batch_size: scans ray-cast per vectorised batch.
    """
    rng = np.random.default_rng(seed)
    tf_times = np.arange(0.0, trajectory.duration, 1.0 / TF_RATE)
    tf_poses = np.column_stack(trajectory.at(tf_times))
    # The laser is not synchronised with the tf publisher: a phase offset and a little
    # jitter, its mean rate exactly 40 Hz.
    scan_times = 0.0073 + np.arange(0.0, trajectory.duration - 0.01, SCAN_TIME)
    scan_times += rng.uniform(-2e-4, 2e-4, scan_times.shape)
    scan_ranges = np.empty((scan_times.size, BEAM_COUNT), dtype=np.float32)
    for start in range(0, scan_times.size, batch_size):
        times = scan_times[start:start + batch_size]
        origins, headings = laser_poses(*trajectory.at(times))
        scan_ranges[start:start + times.size] = simulate_ranges(plan, origins, headings, rng)
    return MissionData(tf_times, tf_poses, scan_times, scan_ranges)


def bag_messages(data: MissionData, start_time: float = START_TIME) -> Iterator[tuple]:
    """Yield ``(topic, message, record time, connection header)`` in record-time order.

    Every message is stamped with its record time (the bag's serialization time).
    """
    from sensor_msgs.msg import LaserScan
    from tf2_msgs.msg import TFMessage

    headers = {
        TF_STATIC_TOPIC: connection_header(TF_STATIC_TOPIC, TFMessage,
                                           CALLERIDS[TF_STATIC_TOPIC], latching=True),
        TF_TOPIC: connection_header(TF_TOPIC, TFMessage, CALLERIDS[TF_TOPIC]),
        SCAN_TOPIC: connection_header(SCAN_TOPIC, LaserScan, CALLERIDS[SCAN_TOPIC]),
    }
    start = genpy.Time.from_sec(start_time)
    static = TFMessage([planar_transform(start, BASE_FRAME, LASER_FRAME, *LASER_OFFSET,
                                         LASER_YAW)])
    yield TF_STATIC_TOPIC, static, start, headers[TF_STATIC_TOPIC]
    events = np.concatenate([data.tf_times, data.scan_times])
    kinds = np.concatenate([np.zeros(data.tf_times.size, dtype=np.int8),
                            np.ones(data.scan_times.size, dtype=np.int8)])
    indices = np.concatenate([np.arange(data.tf_times.size), np.arange(data.scan_times.size)])
    order = np.lexsort((kinds, events))
    sequence = 0
    for event in order:
        stamp = start + genpy.Duration.from_sec(float(events[event]))
        index = int(indices[event])
        if kinds[event] == 0:
            x, y, yaw = data.tf_poses[index]
            message = TFMessage([planar_transform(stamp, FIXED_FRAME, BASE_FRAME,
                                                  float(x), float(y), 0.0, float(yaw))])
            yield TF_TOPIC, message, stamp, headers[TF_TOPIC]
        else:
            scan = laser_scan(stamp, LASER_FRAME, data.scan_ranges[index], ANGLE_MIN,
                              ANGLE_INCREMENT, RANGE_MIN, RANGE_MAX,
                              time_increment=TIME_INCREMENT, scan_time=SCAN_TIME,
                              seq=sequence)
            sequence += 1
            yield SCAN_TOPIC, scan, stamp, headers[SCAN_TOPIC]


def write_bag(bag, data: MissionData, start_time: float = START_TIME) -> int:
    """Write the mission into an open ``rosbag.Bag``; return the number of messages."""
    count = 0
    for topic, message, stamp, header in bag_messages(data, start_time):
        bag.write(topic, message, stamp, connection_header=header)
        count += 1
    return count


def generate(output: str, seed: int = 3) -> dict:
    """Write the stand-in bag and its ground truth beside it; return a summary.

    Beside ``output`` go ``<stem>.walls.json`` (the floor plan's segments and kinds) and
    ``<stem>.png`` (the floor plan drawn north up; resolution and origin in the JSON), each
    written to a temporary name and renamed when complete.

    Returns:
        messages, scans, duration (s of mission), raycast_s and write_s (s it took).

    Raises:
        Lab3Error: the output's folder does not exist, or the bag cannot be written.
    """
    directory = os.path.dirname(os.path.abspath(output))
    if not os.path.isdir(directory):  # before a minute of work, not after it
        raise Lab3Error('output directory does not exist: %s' % directory)
    plan = floorplan.ground_floor()
    trajectory = mission()
    started = time.monotonic()
    data = simulate(plan, trajectory, seed=seed)
    simulated = time.monotonic()
    with bagwrite.atomic_bag_writer(output) as bag:
        count = write_bag(bag, data)
    written = time.monotonic()
    image, info = floorplan.render(plan)
    image_file = floorplan.image_path(output)
    info['file'] = os.path.basename(image_file)
    with atomic_output(image_file) as tmp_path:
        image.save(tmp_path)
    floorplan.save_floorplan(plan, floorplan.floorplan_path(output), image=info)
    return {'messages': count, 'scans': data.scan_times.size,
            'duration': trajectory.duration, 'raycast_s': simulated - started,
            'write_s': written - simulated}
