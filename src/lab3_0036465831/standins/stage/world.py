"""The model of a Stage world: the subset a stage_ros-style simulation of one robot needs.

worldfile.py reads the syntax; this module gives the keywords Stage's meaning:

- ``resolution`` (raytrace cell size, metres, default 0.02) and ``interval_sim`` (world step,
  milliseconds, default 100);
- obstacle models (any model that is not a robot or sensor): ``pose [x y z a]``,
  ``size [x y z]``, ``origin``, ``bitmap`` (dark pixels, first channel <= 127, are solid),
  ``block`` polygons (``points``, ``point[i]``), ``boundary``, ``ranger_return`` /
  ``laser_return`` and ``obstacle_return``; a model with neither bitmap nor blocks is a
  unit square; grid.py turns the bodies into cells as Stage does;
- the first ``position`` model (the robot): ``pose``, ``size``, ``origin``, ``block``,
  ``localization_origin`` (where odometry is zero; by default Stage's world origin), and
  its ``ranger`` (``pose``; ``sensor ( pose size range [min max] fov samples )``) or Stage 3
  ``laser`` (``range_min``, ``range_max``, ``fov``, ``samples``).

Angles in the file are degrees (Stage's default); this module returns radians, wrapped as
Stage wraps them. Every other keyword is ignored with one warning; appearance and GUI
keywords (``window``, ``color``, ``gui_*``, ``show_*``, ...) silently, since they change
nothing a ROS node can observe.
"""
from __future__ import annotations

import math
import os
from typing import Dict, List, NamedTuple, Optional, Tuple

import numpy as np

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.geometry import Pose2D
from lab3_0036465831.standins.stage.worldfile import Macro, Reader, Resolved, parse, resolve

_NON_MODEL_ENTITIES = ('window', 'gui')
_SILENT_KEYWORDS = frozenset((
    'name', 'color', 'color_rgba', 'gui_nose', 'gui_grid', 'gui_outline', 'gui_move',
    'gui_boundary', 'fiducial_return', 'fiducial_key', 'gripper_return', 'blob_return',
    'mass', 'watts', 'stack_children', 'alwayson', 'map_resolution', 'show_clock',
    'show_clock_interval', 'threads', 'ctrl', 'say', 'ranger_return', 'laser_return',
    'obstacle_return', 'drive', 'localization', 'localization_origin'))
_OCCUPIED_MAX_LEVEL = 127  # Stage: a pixel whose first channel is above 127 is free
_SENSOR_SIZE = (0.02, 0.02, 0.02)  # Stage's default size of a ranger's sensor


class LaserSpec(NamedTuple):
    """The robot's laser (ranger) as the simulation uses it."""

    pose: Pose2D          # the ranger on the robot (stageros's base_link -> laser transform)
    z: float              # its height above the robot's base (robot size z + ranger pose z)
    range_min: float
    range_max: float
    fov: float            # radians
    samples: int
    sensor: Pose2D        # the ranger's sensor (where the beams start), on the ranger
    ray_z: float          # the beams' height above the ground (Stage tests it against bodies)


class RobotSpec(NamedTuple):
    """The simulated robot.

    ``odom_origin`` is where odometry is zero: the world's origin, since Stage 4.3's
    ("gps") odometry reports the pose in the world (it reads ``localization_origin`` and
    does not use it). ``velocity_bounds`` clamp the commanded velocity as Stage does.
    """

    pose: Pose2D                 # start pose in the world
    size: Tuple[float, float, float]
    origin: Pose2D               # body shape offset from the pose
    odom_origin: Pose2D
    laser: LaserSpec
    blocks: Optional[List[np.ndarray]] = None   # body polygons; None: a unit square
    velocity_bounds: Tuple[float, ...] = (-1.0, 1.0, -1.0, 1.0, -math.pi / 2.0, math.pi / 2.0)


class Obstacle(NamedTuple):
    """A static model: a bitmap, polygons or a unit square, stretched over its size.

    ``solid`` is a boolean image (row 0 = the top, +y side), cropped to its solid pixels, or
    None; ``blocks`` the model's own polygons (any units), or None. Stage scales the body
    so that its bounding box fills ``size``, centred on ``pose`` moved by ``origin``.
    """

    name: str
    pose: Pose2D
    size: Tuple[float, float]
    solid: Optional[np.ndarray]
    ranger_return: float         # the laser's intensity on it; negative: the laser sees through
    obstacle_return: bool
    origin: Pose2D = Pose2D(0.0, 0.0, 0.0)
    boundary: bool = False
    z: float = 0.0               # height of the model's base
    height: float = 1.0          # size z
    blocks: Optional[List[np.ndarray]] = None


class World(NamedTuple):
    """A parsed world file."""

    path: str
    resolution: float
    interval_sim: float          # seconds
    robot: RobotSpec
    obstacles: List[Obstacle]
    warnings: List[str]


def stage_angle(yaw: float) -> float:
    """Wrap an angle into [-pi, pi] as Stage does (by whole turns; +pi stays +pi).

    Not geometry.wrap_angle: Stage keeps +pi (willow's robot starts at yaw +pi, and the sign
    of its quaternions follows), and adds or subtracts whole turns, which rounds differently.
    """
    while yaw < -math.pi:
        yaw += 2.0 * math.pi
    while yaw > math.pi:
        yaw -= 2.0 * math.pi
    return yaw


def load_world(path: str) -> World:
    """Parse a Stage world file and load its bitmaps.

    Args:
        path: the ``.world`` file.

    Returns:
        The world: robot, obstacles, resolution, step, and one warning per ignored keyword.

    Raises:
        Lab3Error: the file (or a bitmap or include) is missing or unreadable, the syntax is
            broken, a value has the wrong form, or there is no robot with a laser.
    """
    if not os.path.isfile(path):
        raise Lab3Error('no such world file: %s' % path)
    warnings: List[str] = []
    warned = set()

    def warn(keyword: str) -> None:
        if keyword not in warned:
            warned.add(keyword)
            warnings.append('world file %s: %r is not simulated; ignored'
                            % (os.path.basename(path), keyword))

    top, macros = parse(path)
    reader = Reader(warn, _SILENT_KEYWORDS)
    world_props = Resolved('world', 'world', top.props, [], 1, path)
    resolution = reader.numbers(world_props, 'resolution', (0.02,))[0]
    interval_ms = reader.numbers(world_props, 'interval_sim', (100.0,))[0]
    if resolution <= 0.0:
        raise Lab3Error('%s: resolution must be positive' % path)
    if interval_ms <= 0.0:
        raise Lab3Error('%s: interval_sim must be positive' % path)
    reader.unused(world_props, ('resolution', 'interval_sim'))

    robot: Optional[RobotSpec] = None
    obstacles: List[Obstacle] = []
    for entity in top.children:
        if entity.kind in _NON_MODEL_ENTITIES and entity.kind not in macros:
            continue
        resolved = resolve(entity, macros)
        if resolved.base_type == 'position':
            if robot is None:
                robot = _read_robot(resolved, macros, reader, warn)
            else:
                warn('a second robot (%s)' % resolved.name)
        elif resolved.base_type == 'model':
            obstacles.append(_read_obstacle(resolved, macros, reader, warn))
        else:
            warn('a top-level %s model (%s)' % (resolved.base_type, resolved.name))
    if robot is None:
        raise Lab3Error('%s: no robot (a position model) in the world' % path)
    return World(path, resolution, interval_ms / 1000.0, robot, obstacles, warnings)


def _pose(reader: Reader, resolved: Resolved, key: str = 'pose') -> Pose2D:
    pose = reader.pose(resolved, key)
    return pose._replace(yaw=stage_angle(pose.yaw))


def _read_blocks(resolved: Resolved, macros: Dict[str, Macro], reader: Reader
                 ) -> Optional[List[np.ndarray]]:
    """Return the polygons of a model's ``block( points N point[i] [x y] ... )`` children."""
    polygons = []
    for child in resolved.children:
        block = resolve(child, macros)
        if block.base_type != 'block':
            continue
        count = int(reader.numbers(block, 'points', (0.0,))[0])
        points = [reader.numbers(block, 'point[%d]' % index, (0.0, 0.0), 2)[:2]
                  for index in range(count)]
        if count >= 3:
            polygons.append(np.array(points, dtype=np.float64))
        reader.unused(block, ('points', 'z') + tuple('point[%d]' % i for i in range(count)))
    return polygons or None


def _read_robot(resolved: Resolved, macros: Dict[str, Macro], reader: Reader,
                warn) -> RobotSpec:
    pose = _pose(reader, resolved)
    size = reader.size(resolved, (0.4, 0.4, 0.25))
    origin = _pose(reader, resolved, 'origin')
    bounds = reader.numbers(resolved, 'velocity_bounds',
                            (-1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -90.0, 90.0), 8)
    drive = reader.string(resolved, 'drive')
    if drive not in (None, 'diff'):
        warn('drive "%s" (only "diff" is simulated)' % drive)
    localization = reader.string(resolved, 'localization')
    if localization not in (None, 'gps'):
        warn('localization "%s" (odometry is perfect, as with "gps")' % localization)
    reader.unused(resolved, ('pose', 'size', 'origin', 'velocity_bounds'))
    laser = None
    for child in resolved.children:
        child_resolved = resolve(child, macros)
        if child_resolved.base_type == 'block':
            continue
        if child_resolved.base_type in ('ranger', 'laser') and laser is None:
            laser = _read_laser(child_resolved, macros, reader, size[2])
        else:
            warn('a %s model on the robot (%s)' % (child_resolved.base_type,
                                                   child_resolved.name))
    if laser is None:
        raise Lab3Error('%s:%d: the robot %r has no ranger (laser)'
                        % (resolved.path, resolved.line, resolved.name))
    velocity_bounds = (bounds[0], bounds[1], bounds[2], bounds[3], math.radians(bounds[6]),
                       math.radians(bounds[7]))
    return RobotSpec(pose, size, origin, Pose2D(0.0, 0.0, 0.0), laser,
                     _read_blocks(resolved, macros, reader), velocity_bounds)


def _read_laser(resolved: Resolved, macros: Dict[str, Macro], reader: Reader,
                robot_height: float) -> LaserSpec:
    pose = _pose(reader, resolved)
    z = robot_height + reader.pose_z(resolved)
    if resolved.base_type == 'laser':  # Stage 3
        range_min = reader.numbers(resolved, 'range_min', (0.0,))[0]
        range_max = reader.numbers(resolved, 'range_max', (8.0,))[0]
        fov = reader.numbers(resolved, 'fov', (180.0,))[0]
        samples = reader.numbers(resolved, 'samples', (361.0,))[0]
        reader.unused(resolved, ('pose', 'size', 'range_min', 'range_max', 'fov',
                                 'samples'))
        source, sensor_pose, sensor_z, sensor_height = resolved, Pose2D(0.0, 0.0, 0.0), 0.0, 0.0
    else:
        sensors = [resolve(child, macros) for child in resolved.children]
        sensors = [sensor for sensor in sensors if sensor.base_type == 'sensor']
        if not sensors:
            raise Lab3Error('%s:%d: the ranger %r has no sensor ( range [...] fov ... '
                            'samples ... ) block'
                            % (resolved.path, resolved.line, resolved.name))
        source = sensors[0]
        range_min, range_max = reader.numbers(source, 'range', (0.0, 5.0), 2)[:2]
        fov = reader.numbers(source, 'fov', (180.0,))[0]
        samples = reader.numbers(source, 'samples', (180.0,))[0]
        # The sensor's own pose (sick.inc: [0 0 0.1 0]) is relative to its ranger's.
        sensor_pose = _pose(reader, source)
        sensor_z = reader.pose_z(source)
        sensor_height = reader.numbers(source, 'size', _SENSOR_SIZE, 3)[2]
        reader.unused(resolved, ('pose', 'size'))
        reader.unused(source, ('pose', 'size', 'range', 'fov', 'samples'))
    if not (0.0 <= range_min < range_max):
        raise Lab3Error('%s:%d: laser range must satisfy 0 <= min < max, got %g %g'
                        % (source.path, source.line, range_min, range_max))
    if not (0.0 < fov <= 360.0):
        raise Lab3Error('%s:%d: laser fov must be in (0, 360] degrees, got %g'
                        % (source.path, source.line, fov))
    if samples < 2 or samples != int(samples):
        raise Lab3Error('%s:%d: laser samples must be a whole number >= 2, got %g'
                        % (source.path, source.line, samples))
    return LaserSpec(pose, z, range_min, range_max, math.radians(fov), int(samples),
                     sensor_pose, z + sensor_z + sensor_height / 2.0)


def _read_obstacle(resolved: Resolved, macros: Dict[str, Macro], reader: Reader,
                   warn) -> Obstacle:
    pose = _pose(reader, resolved)
    z = reader.pose_z(resolved)
    origin = _pose(reader, resolved, 'origin')
    size = reader.size(resolved, (1.0, 1.0, 1.0))
    bitmap = reader.string(resolved, 'bitmap')
    solid = None
    if bitmap is not None:
        bitmap_path = bitmap if os.path.isabs(bitmap) else os.path.join(
            os.path.dirname(resolved.path), bitmap)
        solid = load_bitmap(bitmap_path)
    for child in resolved.children:
        if resolve(child, macros).base_type != 'block':
            warn('a %s nested in the obstacle %s' % (child.kind, resolved.name))
    reader.unused(resolved, ('pose', 'size', 'origin', 'bitmap', 'boundary'))
    return Obstacle(resolved.name, pose, (size[0], size[1]), solid,
                    _ranger_return(reader, resolved),
                    reader.flag(resolved, ('obstacle_return',), True), origin,
                    reader.flag(resolved, ('boundary',), False), z, size[2],
                    _read_blocks(resolved, macros, reader))


def _ranger_return(reader: Reader, resolved: Resolved) -> float:
    """Stage's ``ranger_return`` (a reflectance; Stage 3's ``laser_return`` 0 hides)."""
    if 'ranger_return' in resolved.props:
        return reader.numbers(resolved, 'ranger_return', (1.0,))[0]
    if 'laser_return' in resolved.props:
        return 1.0 if reader.numbers(resolved, 'laser_return', (1.0,))[0] else -1.0
    return 1.0


def load_bitmap(path: str) -> np.ndarray:
    """Load a floor plan image as a boolean solid mask cropped to its solid pixels.

    As Stage does: a pixel is solid when its first channel is at most 127, and the bounding
    box of the solid pixels (not the whole image) is what gets stretched to the model size.

    Raises:
        Lab3Error: the file is missing, not an image, or has no solid pixel.
    """
    from PIL import Image, UnidentifiedImageError  # only the simulator needs PIL

    if not os.path.isfile(path):
        raise Lab3Error('no such bitmap: %s' % path)
    try:
        with Image.open(path) as image:
            levels = np.asarray(image.convert('RGB'))[:, :, 0]
    except (UnidentifiedImageError, OSError, ValueError) as err:
        raise Lab3Error('cannot read bitmap %s: %s' % (path, err)) from err
    solid = levels <= _OCCUPIED_MAX_LEVEL
    rows = np.flatnonzero(solid.any(axis=1))
    cols = np.flatnonzero(solid.any(axis=0))
    if rows.size == 0:
        raise Lab3Error('bitmap %s has no dark (solid) pixel' % path)
    return solid[rows[0]:rows[-1] + 1, cols[0]:cols[-1] + 1].copy()
