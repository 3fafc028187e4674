"""Reading Stage world files: the subset a stage_ros-style simulation of one robot needs.

A Stage world file is a list of statements: ``keyword value`` properties (a value is a number,
a quoted string or a ``[ ... ]`` tuple), ``type ( ... )`` model instances with nested
properties and models, ``define name base ( ... )`` macros that derive a new type from an
existing one, and ``include "file"``. Comments run from ``#`` to the end of the line.

What is simulated (everything else is ignored, with one warning per keyword):

- ``resolution`` (raytrace cell size, metres, default 0.02) and ``interval_sim`` (world step,
  milliseconds, default 100);
- obstacle models (any model that is not a robot or sensor): ``pose [x y z a]``,
  ``size [x y z]``, ``origin``, ``bitmap`` (dark pixels, first channel <= 127, are solid; as
  in Stage, the bounding box of the solid pixels is stretched to ``size`` and centred on the
  pose), ``boundary``, ``ranger_return`` / ``laser_return`` and ``obstacle_return``; a model
  without a bitmap is a solid box of its size;
- the first ``position`` model (the robot): ``pose``, ``size``, ``origin``,
  ``localization_origin``, and its ``ranger`` (``pose``; ``sensor ( range [min max] fov
  samples )``) or Stage 3 ``laser`` (``range_min``, ``range_max``, ``fov``, ``samples``).

Angles in the file are degrees (Stage's default); this module returns radians.
Appearance and GUI keywords (``window``, ``color``, ``gui_*``, ``show_*``, ...) are ignored
silently, since they change nothing a ROS node can observe.
"""
from __future__ import annotations

import math
import os
import re
from typing import Dict, List, NamedTuple, Optional, Tuple

import numpy as np

from lab3_0036465831.errors import Lab3Error

# Stage's built-in model types ('sensor' is the ranger's nested sensor block).
_MODEL_TYPES = ('model', 'position', 'ranger', 'laser', 'camera', 'fiducial', 'blobfinder',
                'gripper', 'actuator', 'blinkenlight', 'lightindicator', 'bumper')
_NON_MODEL_ENTITIES = ('window', 'gui')
# Entities nested in models that are not models: a ranger's 'sensor', and 'block', a
# polygon of a model's body (Stage's pioneer.inc, sick.inc), which is simulated as the
# model's box of its size. A world may define its own 'block' (stage_ros's willow worlds
# do: ``define block model``); a definition wins.
_PART_ENTITIES = ('sensor', 'block')
_SILENT_KEYWORDS = frozenset((
    'name', 'color', 'color_rgba', 'gui_nose', 'gui_grid', 'gui_outline', 'gui_move',
    'gui_boundary', 'fiducial_return', 'fiducial_key', 'gripper_return', 'blob_return',
    'mass', 'watts', 'stack_children', 'alwayson', 'map_resolution', 'show_clock',
    'show_clock_interval', 'threads', 'ctrl', 'say', 'ranger_return', 'laser_return',
    'obstacle_return', 'drive', 'localization'))
_OCCUPIED_MAX_LEVEL = 127  # Stage: a pixel whose first channel is above 127 is free

_TOKEN_RE = re.compile(r'''
    (?P<space>[ \t\r\f\v]+)
  | (?P<newline>\n)
  | (?P<comment>\#[^\n]*)
  | (?P<string>"[^"\n]*")
  | (?P<badstring>"[^"\n]*)
  | (?P<punct>[()\[\]])
  | (?P<word>[^\s()\[\]"\#]+(?:\[\d+\])?)
''', re.VERBOSE)


class Pose2D(NamedTuple):
    """A planar pose: metres and radians."""

    x: float
    y: float
    yaw: float


class LaserSpec(NamedTuple):
    """The robot's laser (ranger) as the simulation uses it."""

    pose: Pose2D          # on the robot, relative to the robot's pose
    z: float              # mount height above the robot's base (robot size z + pose z)
    range_min: float
    range_max: float
    fov: float            # radians
    samples: int


class RobotSpec(NamedTuple):
    """The simulated robot."""

    pose: Pose2D                 # start pose in the world
    size: Tuple[float, float, float]
    origin: Pose2D               # body shape offset from the pose
    odom_origin: Pose2D          # where odometry is zero (Stage's localization_origin)
    laser: LaserSpec


class Obstacle(NamedTuple):
    """A static obstacle: a bitmap or a solid box stretched over a rectangle in the world.

    ``solid`` is a boolean image (row 0 = the top, +y side), cropped to its solid pixels, or
    None for a solid box. The rectangle is ``size`` centred on ``pose`` (with ``origin``).
    """

    name: str
    pose: Pose2D
    size: Tuple[float, float]
    solid: Optional[np.ndarray]
    ranger_return: bool
    obstacle_return: bool


class World(NamedTuple):
    """A parsed world file."""

    path: str
    resolution: float
    interval_sim: float          # seconds
    robot: RobotSpec
    obstacles: List[Obstacle]
    warnings: List[str]


class _Entity:
    """A ``type ( ... )`` block: its properties (token lists) and nested entities."""

    def __init__(self, kind: str, line: int, path: str):
        self.kind = kind
        self.line = line
        self.path = path
        self.props: Dict[str, Tuple[List[str], int]] = {}
        self.children: List['_Entity'] = []


class _Macro(NamedTuple):
    base: str
    body: _Entity


class _Parser:
    """Recursive-descent parser over the token stream of one file and its includes."""

    def __init__(self, path: str, depth: int = 0):
        self.path = path
        if depth > 8:
            raise Lab3Error('%s: includes nested too deeply (an include loop?)' % path)
        try:
            with open(path, 'r', encoding='utf-8', errors='replace') as handle:
                text = handle.read()
        except OSError as err:
            raise Lab3Error('cannot read world file %s: %s' % (path, err.strerror)) from err
        self.tokens = _tokenize(text, path)
        self.position = 0
        self.depth = depth

    def _peek(self, offset: int = 0) -> Optional[Tuple[str, str, int]]:
        index = self.position + offset
        return self.tokens[index] if index < len(self.tokens) else None

    def _take(self) -> Tuple[str, str, int]:
        token = self.tokens[self.position]
        self.position += 1
        return token

    def _error(self, line: int, message: str) -> Lab3Error:
        return Lab3Error('%s:%d: %s' % (self.path, line, message))

    def parse_top(self, top: _Entity, macros: Dict[str, _Macro]) -> None:
        """Parse the whole file into ``top`` (properties, entities) and ``macros``."""
        while self._peek() is not None:
            kind, text, line = self._peek()
            if kind == 'word' and text == 'define':
                self._parse_define(macros)
            elif kind == 'word' and text == 'include':
                self._take()
                target = self._peek()
                if target is None or target[0] != 'string':
                    raise self._error(line, 'include needs a quoted file name')
                self._take()
                name = target[1][1:-1]
                include_path = name if os.path.isabs(name) else os.path.join(
                    os.path.dirname(self.path), name)
                _Parser(include_path, self.depth + 1).parse_top(top, macros)
            else:
                self._parse_statement(top)

    def _parse_define(self, macros: Dict[str, _Macro]) -> None:
        _, _, line = self._take()
        name = self._peek()
        base = self._peek(1)
        opening = self._peek(2)
        if (name is None or base is None or opening is None or name[0] != 'word'
                or base[0] != 'word' or opening[1] != '('):
            raise self._error(line, 'define needs: define NAME BASE ( ... )')
        self.position += 3
        body = _Entity(name[1], line, self.path)
        self._parse_body(body, line)
        macros[name[1]] = _Macro(base[1], body)

    def _parse_statement(self, parent: _Entity) -> None:
        kind, text, line = self._take()
        if kind != 'word':
            raise self._error(line, 'unexpected %r (a keyword or a model type was expected)'
                              % text)
        following = self._peek()
        if following is None:
            raise self._error(line, '%r has no value' % text)
        if following[1] == '(':
            self._take()
            child = _Entity(text, line, self.path)
            self._parse_body(child, line)
            parent.children.append(child)
            return
        if following[1] == '[':
            self._take()
            values = []
            while True:
                token = self._peek()
                if token is None:
                    raise self._error(line, 'unclosed [ in the value of %r' % text)
                self._take()
                if token[1] == ']':
                    break
                if token[0] == 'punct':
                    raise self._error(token[2], 'unexpected %r inside [ ... ] of %r'
                                      % (token[1], text))
                values.append(token[1])
            parent.props[text] = (values, line)
            return
        if following[0] == 'punct':
            raise self._error(line, 'unexpected %r after %r' % (following[1], text))
        self._take()
        parent.props[text] = ([following[1]], line)

    def _parse_body(self, entity: _Entity, line: int) -> None:
        while True:
            token = self._peek()
            if token is None:
                raise self._error(line, 'unclosed ( of %r (missing ")")' % entity.kind)
            if token[1] == ')':
                self._take()
                return
            if token[0] == 'word' and token[1] in ('define', 'include'):
                raise self._error(token[2], '%s is only allowed at the top level' % token[1])
            self._parse_statement(entity)


def _tokenize(text: str, path: str) -> List[Tuple[str, str, int]]:
    tokens = []
    line = 1
    position = 0
    while position < len(text):
        match = _TOKEN_RE.match(text, position)
        if match is None:  # pragma: no cover - every character matches some branch
            raise Lab3Error('%s:%d: cannot read %r' % (path, line, text[position]))
        kind = match.lastgroup
        value = match.group()
        if kind == 'badstring':
            raise Lab3Error('%s:%d: unterminated string %s' % (path, line, value))
        if kind == 'newline':
            line += 1
        elif kind in ('string', 'punct', 'word'):
            tokens.append((kind, value, line))
        position = match.end()
    return tokens


class _Resolved(NamedTuple):
    """An instance with its macro chain applied."""

    base_type: str
    name: str
    props: Dict[str, Tuple[List[str], int]]
    children: List[_Entity]
    line: int
    path: str


def _resolve(entity: _Entity, macros: Dict[str, _Macro]) -> _Resolved:
    chain = []
    kind = entity.kind
    seen = set()
    while kind not in _MODEL_TYPES and (kind not in _PART_ENTITIES
                                        or (kind == 'block' and kind in macros)):
        if kind not in macros:
            raise Lab3Error('%s:%d: unknown model type %r (neither a Stage type nor defined'
                            ' with define)' % (entity.path, entity.line, kind))
        if kind in seen:
            raise Lab3Error('%s:%d: define %r derives from itself'
                            % (entity.path, entity.line, kind))
        seen.add(kind)
        chain.append(macros[kind].body)
        kind = macros[kind].base
    props: Dict[str, Tuple[List[str], int]] = {}
    children: List[_Entity] = []
    for body in reversed(chain):
        props.update(body.props)
        children.extend(body.children)
    props.update(entity.props)
    children.extend(entity.children)
    return _Resolved(kind, entity.kind, props, children, entity.line, entity.path)


class _Reader:
    """Typed access to resolved properties, recording which keywords were used."""

    def __init__(self, warn):
        self._warn = warn

    @staticmethod
    def numbers(resolved: _Resolved, key: str, default: Tuple[float, ...],
                minimum_count: int = 1) -> Tuple[float, ...]:
        if key not in resolved.props:
            return default
        values, line = resolved.props[key]
        try:
            numbers = tuple(float(value) for value in values)
        except ValueError as err:
            raise Lab3Error('%s:%d: %s of %r must be numbers, got %s'
                            % (resolved.path, line, key, resolved.name,
                               ' '.join(values))) from err
        if len(numbers) < minimum_count or not all(math.isfinite(n) for n in numbers):
            raise Lab3Error('%s:%d: %s of %r needs %d finite numbers, got %s'
                            % (resolved.path, line, key, resolved.name, minimum_count,
                               ' '.join(values) or 'none'))
        return numbers

    def pose(self, resolved: _Resolved, key: str = 'pose') -> Pose2D:
        """Read ``[x y z a]`` (Stage 4) or ``[x y a]`` (Stage 3) as a planar pose."""
        values = self.numbers(resolved, key, (0.0, 0.0, 0.0, 0.0), 3)
        yaw_deg = values[3] if len(values) >= 4 else values[2]
        return Pose2D(values[0], values[1], math.radians(yaw_deg))

    def pose_z(self, resolved: _Resolved) -> float:
        values = self.numbers(resolved, 'pose', (0.0, 0.0, 0.0, 0.0), 3)
        return values[2] if len(values) >= 4 else 0.0

    def size(self, resolved: _Resolved, default: Tuple[float, float, float]
             ) -> Tuple[float, float, float]:
        values = self.numbers(resolved, 'size', default, 2)
        size = (values[0], values[1], values[2] if len(values) > 2 else default[2])
        if size[0] <= 0.0 or size[1] <= 0.0:
            line = resolved.props['size'][1]
            raise Lab3Error('%s:%d: size of %r must be positive' % (resolved.path, line,
                                                                    resolved.name))
        return size

    def flag(self, resolved: _Resolved, keys: Tuple[str, ...], default: bool) -> bool:
        for key in keys:
            if key in resolved.props:
                return self.numbers(resolved, key, (1.0,))[0] != 0.0
        return default

    def string(self, resolved: _Resolved, key: str) -> Optional[str]:
        if key not in resolved.props:
            return None
        values, line = resolved.props[key]
        if len(values) != 1:
            raise Lab3Error('%s:%d: %s of %r must be one string'
                            % (resolved.path, line, key, resolved.name))
        value = values[0]
        return value[1:-1] if value.startswith('"') else value

    def unused(self, resolved: _Resolved, used: Tuple[str, ...]) -> None:
        for key in resolved.props:
            if key not in used and key not in _SILENT_KEYWORDS:
                self._warn(key)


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

    top = _Entity('world', 1, path)
    macros: Dict[str, _Macro] = {}
    _Parser(path).parse_top(top, macros)
    reader = _Reader(warn)
    world_props = _Resolved('world', 'world', top.props, [], 1, path)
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
        resolved = _resolve(entity, macros)
        if resolved.base_type == 'position':
            if robot is None:
                robot = _read_robot(resolved, macros, reader, warn)
            else:
                warn('a second robot (%s)' % resolved.name)
        elif resolved.base_type == 'model':
            obstacles.append(_read_obstacle(resolved, reader, warn))
        else:
            warn('a top-level %s model (%s)' % (resolved.base_type, resolved.name))
    if robot is None:
        raise Lab3Error('%s: no robot (a position model) in the world' % path)
    return World(path, resolution, interval_ms / 1000.0, robot, obstacles, warnings)


def _read_robot(resolved: _Resolved, macros: Dict[str, _Macro], reader: _Reader,
                warn) -> RobotSpec:
    pose = reader.pose(resolved)
    size = reader.size(resolved, (0.4, 0.4, 0.25))
    origin = reader.pose(resolved, 'origin')
    odom_origin = reader.pose(resolved, 'localization_origin') \
        if 'localization_origin' in resolved.props else pose
    drive = reader.string(resolved, 'drive')
    if drive not in (None, 'diff'):
        warn('drive "%s" (only "diff" is simulated)' % drive)
    localization = reader.string(resolved, 'localization')
    if localization not in (None, 'gps'):
        warn('localization "%s" (odometry is perfect, as with "gps")' % localization)
    reader.unused(resolved, ('pose', 'size', 'origin', 'localization_origin'))
    laser = None
    for child in resolved.children:
        child_resolved = _resolve(child, macros)
        if child_resolved.base_type == 'block':
            warn('block (a body is simulated as the box of its size)')
        elif child_resolved.base_type in ('ranger', 'laser') and laser is None:
            laser = _read_laser(child_resolved, macros, reader, size[2])
        else:
            warn('a %s model on the robot (%s)' % (child_resolved.base_type,
                                                   child_resolved.name))
    if laser is None:
        raise Lab3Error('%s:%d: the robot %r has no ranger (laser)'
                        % (resolved.path, resolved.line, resolved.name))
    return RobotSpec(pose, size, origin, odom_origin, laser)


def _read_laser(resolved: _Resolved, macros: Dict[str, _Macro], reader: _Reader,
                robot_height: float) -> LaserSpec:
    pose = reader.pose(resolved)
    z = robot_height + reader.pose_z(resolved)
    if resolved.base_type == 'laser':  # Stage 3
        range_min = reader.numbers(resolved, 'range_min', (0.0,))[0]
        range_max = reader.numbers(resolved, 'range_max', (8.0,))[0]
        fov = reader.numbers(resolved, 'fov', (180.0,))[0]
        samples = reader.numbers(resolved, 'samples', (361.0,))[0]
        reader.unused(resolved, ('pose', 'size', 'range_min', 'range_max', 'fov',
                                 'samples'))
        source = resolved
    else:
        sensors = [_resolve(child, macros) for child in resolved.children]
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
        offset = reader.pose(source)
        cos_yaw, sin_yaw = math.cos(pose.yaw), math.sin(pose.yaw)
        pose = Pose2D(pose.x + offset.x * cos_yaw - offset.y * sin_yaw,
                      pose.y + offset.x * sin_yaw + offset.y * cos_yaw, pose.yaw + offset.yaw)
        z += reader.pose_z(source)
        reader.unused(resolved, ('pose', 'size'))
        reader.unused(source, ('pose', 'range', 'fov', 'samples'))
    if not (0.0 <= range_min < range_max):
        raise Lab3Error('%s:%d: laser range must satisfy 0 <= min < max, got %g %g'
                        % (source.path, source.line, range_min, range_max))
    if not (0.0 < fov <= 360.0):
        raise Lab3Error('%s:%d: laser fov must be in (0, 360] degrees, got %g'
                        % (source.path, source.line, fov))
    if samples < 2 or samples != int(samples):
        raise Lab3Error('%s:%d: laser samples must be a whole number >= 2, got %g'
                        % (source.path, source.line, samples))
    return LaserSpec(pose, z, range_min, range_max, math.radians(fov), int(samples))


def _read_obstacle(resolved: _Resolved, reader: _Reader, warn) -> Obstacle:
    pose = reader.pose(resolved)
    origin = reader.pose(resolved, 'origin')
    size = reader.size(resolved, (1.0, 1.0, 1.0))
    bitmap = reader.string(resolved, 'bitmap')
    solid = None
    if bitmap is not None:
        bitmap_path = bitmap if os.path.isabs(bitmap) else os.path.join(
            os.path.dirname(resolved.path), bitmap)
        solid = load_bitmap(bitmap_path)
        if reader.flag(resolved, ('boundary',), False):
            solid[0, :] = solid[-1, :] = True
            solid[:, 0] = solid[:, -1] = True
    elif reader.flag(resolved, ('boundary',), False):
        warn('boundary of a model without a bitmap')
    for child in resolved.children:
        warn('a %s nested in the obstacle %s' % (child.kind, resolved.name))
    reader.unused(resolved, ('pose', 'size', 'origin', 'bitmap', 'boundary'))
    # The body is the pose shifted by the origin, in the model's frame.
    cos_yaw, sin_yaw = math.cos(pose.yaw), math.sin(pose.yaw)
    body = Pose2D(pose.x + origin.x * cos_yaw - origin.y * sin_yaw,
                  pose.y + origin.x * sin_yaw + origin.y * cos_yaw, pose.yaw + origin.yaw)
    return Obstacle(resolved.name, body, (size[0], size[1]), solid,
                    reader.flag(resolved, ('ranger_return', 'laser_return'), True),
                    reader.flag(resolved, ('obstacle_return',), True))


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


# stageros's options (-g no window, -c camera, -u one thread per robot): they change
# nothing this simulation does, so they are accepted and ignored.
_STAGEROS_FLAGS = ('-g', '-c', '-u')


def world_argument(argv: List[str]) -> Optional[str]:
    """Return the world file of a stageros-style command line, or None when it names none.

    ``stageros [-g] [-c] [-u] WORLD`` takes the world file as its argument; the stand-in
    accepts the same words (after rospy.myargv has removed the ROS remappings).

    Args:
        argv: the arguments after the program name.

    Raises:
        Lab3Error: an unknown option or more than one file.
    """
    files = []
    for word in argv:
        if word in _STAGEROS_FLAGS:
            continue
        if word.startswith('-'):
            raise Lab3Error('unknown option %s (usage: stage_sim.py [-g] [-c] [-u] '
                            '[WORLD_FILE])' % word)
        files.append(word)
    if len(files) > 1:
        raise Lab3Error('one world file expected, got %d: %s' % (len(files), ' '.join(files)))
    return files[0] if files else None
