"""The stand-in building's ground floor: wall segments, a ground-truth image, wall distances.

The floor plan is a set of line segments in the ``map`` frame (metres), each of a kind:
``wall`` (reflects the laser) or ``glass`` (the laser gets no return from it). The
generator saves it beside the bag as ``<bag stem>.walls.json`` with a rendered
``<bag stem>.png``; :func:`load_floorplan` reads it back and
:meth:`FloorPlan.distance_to_walls` tells how far points (e.g. a laser map) lie from the
true walls.

The building (about 60 m x 40 m): a long east-west corridor with seven rooms to the south
and an open entrance at its west end; two rooms north-west of it, a second corridor behind
them with two more rooms; a hall with twelve pillars, a desk, a slanted north-west wall and
a glass facade to the north; a north-south corridor east of the hall, open to the outside
at its north end, with two rooms east of it.
"""
from __future__ import annotations

import json
from typing import Iterable, List, Sequence, Tuple

import numpy as np

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.output_file import atomic_output

WALL = 'wall'
GLASS = 'glass'
KINDS = (WALL, GLASS)
FORMAT = 'lab3-floorplan-1'

# Door gaps are this wide (metres).
_DOOR = 1.0
_PILLAR_HALF_SIDE = 0.3


class FloorPlan:
    """Line segments of a floor plan with their kinds, and queries on them.

    Attributes:
        segments: (S, 4) float64 array of ``x0, y0, x1, y1`` rows, metres, frame ``map``.
        kinds: (S,) array of kind names (``wall`` or ``glass``).
        frame_id: the frame the coordinates are in.
    """

    def __init__(self, segments: np.ndarray, kinds: Sequence[str], frame_id: str = 'map'):
        self.segments = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
        self.kinds = np.asarray(list(kinds), dtype=object)
        self.frame_id = frame_id
        if self.kinds.shape[0] != self.segments.shape[0]:
            raise Lab3Error('floor plan has %d segments but %d kinds'
                            % (self.segments.shape[0], self.kinds.shape[0]))
        unknown = set(self.kinds) - set(KINDS)
        if unknown:
            raise Lab3Error('floor plan has unknown segment kinds: %s'
                            % ', '.join(sorted(unknown)))

    def select(self, kinds: Iterable[str] = (WALL,)) -> np.ndarray:
        """Return the (K, 4) segments of the given kinds."""
        mask = np.isin(self.kinds, list(kinds))
        return self.segments[mask]

    def bounds(self) -> Tuple[float, float, float, float]:
        """Return ``(x_min, y_min, x_max, y_max)`` over all segment end points."""
        xs = self.segments[:, [0, 2]]
        ys = self.segments[:, [1, 3]]
        return float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max())

    def distance_to_walls(self, points: np.ndarray, kinds: Iterable[str] = (WALL,),
                          chunk_size: int = 4096) -> np.ndarray:
        """Return each point's distance to the nearest segment of the given kinds.

        Args:
            points: (P, 2) points in the floor plan's frame (a (P, 3) array's z is ignored).
            kinds: which segments count (by default the reflecting walls only, since a laser
                maps those and never glass).
            chunk_size: points per vectorised block (bounds the memory use).

        Returns:
            (P,) float64 distances in metres.
        """
        points = np.asarray(points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] < 2:
            raise ValueError('points must be an array of shape (P, 2), got %s'
                             % (points.shape,))
        segments = self.select(kinds)
        result = np.empty(points.shape[0])
        if segments.shape[0] == 0:
            result.fill(np.inf)
            return result
        for start in range(0, points.shape[0], chunk_size):
            block = points[start:start + chunk_size, :2]
            result[start:start + block.shape[0]] = point_segment_distance(
                block, segments).min(axis=1)
        return result

    def to_dict(self) -> dict:
        """Return the JSON-ready description (see :func:`save_floorplan`)."""
        return {
            'format': FORMAT,
            'frame_id': self.frame_id,
            'units': 'm',
            'kinds': {WALL: 'reflects the laser', GLASS: 'no laser return'},
            'segments': [[round(float(v), 6) for v in row] + [str(kind)]
                         for row, kind in zip(self.segments, self.kinds)],
        }


def point_segment_distance(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Return the (P, S) distances from every point to every segment.

    Args:
        points: (P, 2) points.
        segments: (S, 4) segments ``x0, y0, x1, y1``.
    """
    points = np.asarray(points, dtype=np.float64)[:, None, :2]
    start = segments[None, :, 0:2]
    direction = segments[None, :, 2:4] - start
    length_sq = np.sum(direction ** 2, axis=2)
    with np.errstate(divide='ignore', invalid='ignore'):
        along = np.sum((points - start) * direction, axis=2) / length_sq
    along = np.clip(np.nan_to_num(along), 0.0, 1.0)
    nearest = start + along[:, :, None] * direction
    return np.sqrt(np.sum((points - nearest) ** 2, axis=2))


def _wall(x0: float, y0: float, x1: float, y1: float,
          gaps: Sequence[Tuple[float, float]] = (), kind: str = WALL) -> List[tuple]:
    """Return the pieces of a straight wall from (x0, y0) to (x1, y1) left by its gaps.

    Args:
        gaps: ``(from, to)`` distances along the wall (metres from its start) left open.
    """
    length = float(np.hypot(x1 - x0, y1 - y0))
    pieces = []
    position = 0.0
    for gap_from, gap_to in sorted(gaps) + [(length, length)]:
        if gap_from > position:
            pieces.append((position, gap_from))
        position = max(position, gap_to)
    unit_x = (x1 - x0) / length
    unit_y = (y1 - y0) / length
    return [(x0 + a * unit_x, y0 + a * unit_y, x0 + b * unit_x, y0 + b * unit_y, kind)
            for a, b in pieces]


def _door(centre: float) -> Tuple[float, float]:
    """Return the gap of a door centred ``centre`` metres along its wall."""
    return (centre - _DOOR / 2.0, centre + _DOOR / 2.0)


def _box(x_min: float, y_min: float, x_max: float, y_max: float) -> List[tuple]:
    """Return the four walls of an axis-aligned box (pillar, desk, cabinet)."""
    return [(x_min, y_min, x_max, y_min, WALL), (x_max, y_min, x_max, y_max, WALL),
            (x_max, y_max, x_min, y_max, WALL), (x_min, y_max, x_min, y_min, WALL)]


def ground_floor() -> FloorPlan:
    """Return the stand-in FER building's ground floor (about 60 m x 40 m).

    The layout is fixed (no randomness), so the ground truth is the same on every run.
    """
    walls: List[tuple] = []
    # The outer walls: an open entrance at the west end of the main corridor, a glass
    # facade along the hall, an open exit at the north end of the east corridor.
    walls += _wall(0, 0, 60, 0)
    walls += _wall(60, 0, 60, 40)
    walls += _wall(0, 40, 24, 40)
    walls += _wall(24, 40, 44, 40, kind=GLASS)
    walls += _wall(47, 40, 60, 40)
    walls += _wall(0, 0, 0, 40, gaps=[(10, 13)])
    # Main corridor (y 10..13): seven rooms south of it, each with a door.
    south_rooms = [0, 8, 16, 24, 32, 40, 48, 60]
    walls += _wall(0, 10, 60, 10, gaps=[_door(x0 + 3.5) for x0 in south_rooms[:-1]])
    for x in south_rooms[1:-1]:
        walls += _wall(x, 0, x, 10)
    walls += _box(29.5, 1.0, 31.0, 2.0)  # a table in the room the robot visits
    walls += _box(52.0, 6.0, 58.0, 9.0)  # shelves in the east room
    # North of the main corridor: two rooms (x 0..20), the hall's wide opening (x 22..40),
    # the east corridor's mouth (x 44..47).
    walls += _wall(0, 13, 60, 13, gaps=[_door(4.5), _door(14.5), (22, 40), (44, 47)])
    walls += _wall(10, 13, 10, 25)
    walls += _wall(0, 25, 20, 25)
    # Back corridor (y 25..28) into the hall, two rooms north of it.
    walls += _wall(0, 28, 20, 28, gaps=[_door(6.5), _door(16.5)])
    walls += _wall(10, 28, 10, 40)
    walls += _box(1.0, 38.0, 4.0, 39.2)  # a cupboard in the north-west room
    # The hall (x 20..44, y 13..40): its north-west corner cut off by a slanted wall,
    # pillars, a desk.
    walls += _wall(20, 13, 20, 36, gaps=[(12, 15)])
    walls += _wall(20, 36, 24, 40)
    for x in (26.0, 32.0, 38.0):
        for y in (18.0, 24.0, 30.0, 36.0):
            walls += _box(x - _PILLAR_HALF_SIDE, y - _PILLAR_HALF_SIDE,
                          x + _PILLAR_HALF_SIDE, y + _PILLAR_HALF_SIDE)
    walls += _box(40.5, 15.5, 42.0, 18.0)
    # East corridor (x 44..47, y 13..40): a passage to the hall, two rooms east of it.
    walls += _wall(44, 13, 44, 40, gaps=[(18.0, 21.0)])
    walls += _wall(47, 13, 47, 40, gaps=[_door(5.5), _door(19.5)])
    walls += _wall(47, 26, 60, 26)
    segments = np.array([wall[:4] for wall in walls], dtype=np.float64)
    kinds = [wall[4] for wall in walls]
    return FloorPlan(segments, kinds)


def floorplan_path(bag_path: str) -> str:
    """Return the ground-truth file saved beside a bag: ``<stem>.walls.json``."""
    stem = bag_path[:-4] if bag_path.endswith('.bag') else bag_path
    return stem + '.walls.json'


def image_path(bag_path: str) -> str:
    """Return the ground-truth image saved beside a bag: ``<stem>.png``."""
    stem = bag_path[:-4] if bag_path.endswith('.bag') else bag_path
    return stem + '.png'


def save_floorplan(plan: FloorPlan, path: str, image: dict = None) -> None:
    """Write the floor plan as JSON (atomically: a temporary file, then a rename).

    Args:
        plan: the floor plan.
        path: the ``.walls.json`` file.
        image: optional description of the rendered image (file, resolution, origin).
    """
    description = plan.to_dict()
    if image is not None:
        description['image'] = image
    with atomic_output(path) as tmp_path, open(tmp_path, 'w') as stream:
        json.dump(description, stream, indent=1)
        stream.write('\n')


def load_floorplan(path: str) -> FloorPlan:
    """Read a floor plan written by :func:`save_floorplan`.

    Args:
        path: a ``.walls.json`` file, or the ``.bag`` it belongs to.

    Raises:
        Lab3Error: the file is missing or not a floor plan.
    """
    if path.endswith('.bag'):
        path = floorplan_path(path)
    try:
        with open(path) as stream:
            description = json.load(stream)
    except OSError as err:
        raise Lab3Error('cannot read floor plan %s: %s' % (path, err.strerror)) from err
    except ValueError as err:
        raise Lab3Error('%s is not JSON: %s' % (path, err)) from err
    if not isinstance(description, dict) or description.get('format') != FORMAT:
        raise Lab3Error('%s is not a floor plan (format %s expected)' % (path, FORMAT))
    try:
        rows = description['segments']
        segments = np.array([row[:4] for row in rows], dtype=np.float64).reshape(-1, 4)
        kinds = [row[4] for row in rows]
    except (KeyError, IndexError, TypeError, ValueError) as err:
        raise Lab3Error('%s has malformed segments: %s' % (path, err)) from err
    return FloorPlan(segments, kinds, description.get('frame_id', 'map'))


def render(plan: FloorPlan, resolution: float = 0.05, margin: float = 1.0):
    """Draw the floor plan as an image: white floor, black walls, blue glass.

    Args:
        plan: the floor plan.
        resolution: metres per pixel.
        margin: metres of border around the plan.

    Returns:
        ``(image, info)``: a PIL RGB image (north up) and a dict with ``resolution`` and
        ``origin`` (the map coordinates of the bottom-left corner of the bottom-left pixel).
    """
    from PIL import Image, ImageDraw

    x_min, y_min, x_max, y_max = plan.bounds()
    origin = (x_min - margin, y_min - margin)
    width = int(np.ceil((x_max - x_min + 2 * margin) / resolution))
    height = int(np.ceil((y_max - y_min + 2 * margin) / resolution))
    image = Image.new('RGB', (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(image)
    colours = {WALL: (0, 0, 0), GLASS: (60, 140, 255)}
    line_width = max(2, int(round(0.1 / resolution)))

    def pixel(x, y):
        # PIL puts pixel (column, row)'s centre at integer coordinates; row 0 is north.
        return ((x - origin[0]) / resolution - 0.5, height - 0.5 - (y - origin[1]) / resolution)

    for (x0, y0, x1, y1), kind in zip(plan.segments, plan.kinds):
        draw.line([pixel(x0, y0), pixel(x1, y1)], fill=colours[kind], width=line_width)
    info = {'resolution': resolution, 'origin': [origin[0], origin[1]],
            'width': width, 'height': height}
    return image, info
