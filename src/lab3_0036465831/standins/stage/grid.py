"""The occupancy grid of a Stage world, rasterised the way Stage 4.3 rasterises it.

Stage does not fill shapes. Every model's body is a set of polygons ("blocks"):

- a bitmap becomes the outlines of its dark regions, polygons through the pixel corners
  (traced edge by edge, and a run of edges in one direction merged into one side);
- a model without a bitmap is a unit square;
- the polygons are scaled so that their bounding box fills the model's ``size``, centred on
  the model's pose shifted by its ``origin``;
- ``boundary 1`` adds four thin rectangles (0.01 m) just inside that bounding box.

Each polygon side is then drawn into the world's grid of square cells (edge ``resolution``;
cell ``c`` covers ``[c, c + 1) * resolution``) as a 4-connected line from the cell of one
corner to the cell of the next. A laser beam or a body meets a model only in those outline
cells. The arithmetic here is Stage's own, in the same order, so that corners lying exactly
on cell edges (the usual case: bitmaps are drawn on the grid) fall into the same cells.

Stage also splits the grid into regions of 32 x 32 cells and lets a beam jump over regions
with nothing in them (``regions`` below; raytrace.py follows the beams).
"""
from __future__ import annotations

import math
from typing import List, Optional, Tuple

import numpy as np

from lab3_0036465831.geometry import Pose2D, pool_any
from lab3_0036465831.standins.stage.world import World, stage_angle

REGION_BITS = 5                   # Stage: a region holds (2 ** 5) ** 2 cells
REGION_WIDTH = 1 << REGION_BITS
BOUNDARY_WIDTH = 0.01             # metres: Stage's boundary strips
# The unit square Stage gives a model without a bitmap, before it is scaled to its size.
_UNIT_SQUARE = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])


def stage_compose(pose: Pose2D, local: Pose2D) -> Pose2D:
    """Return Stage's ``pose + local``: ``local`` moved in ``pose``'s frame (Pose::operator+)."""
    cos_yaw, sin_yaw = math.cos(pose.yaw), math.sin(pose.yaw)
    return Pose2D(pose.x + local.x * cos_yaw - local.y * sin_yaw,
                  pose.y + local.x * sin_yaw + local.y * cos_yaw,
                  stage_angle(pose.yaw + local.yaw))


def trace_outlines(solid: np.ndarray) -> List[np.ndarray]:
    """Return the outlines of a bitmap's solid pixels as Stage traces them.

    Every side between a solid pixel and a free one (or the image border) is a directed
    edge between pixel corners; the edges are chained into closed polygons, starting from
    the smallest corner (x, then y) and following, at a corner where two chains meet, the
    edge that comes first in (x, y, x_end, y_end) order; consecutive edges in the same
    direction merge into one side, except at a polygon's first three corners.

    Args:
        solid: (rows, cols) bool, row 0 at the top of the image.

    Returns:
        The polygons, each an (N, 2) float64 array of pixel corners (x = column, y = minus
        the row: the image's up is +y).
    """
    padded = np.pad(np.asarray(solid, dtype=bool), 1)
    core = padded[1:-1, 1:-1]
    pieces = []
    for neighbour, start, end in ((padded[:-2, 1:-1], (0, 0), (1, 0)),    # top side
                                  (padded[1:-1, 2:], (1, 0), (1, 1)),     # right side
                                  (padded[2:, 1:-1], (1, 1), (0, 1)),     # bottom side
                                  (padded[1:-1, :-2], (0, 1), (0, 0))):   # left side
        rows, cols = np.nonzero(core & ~neighbour)
        pieces.append(np.stack([cols + start[0], rows + start[1],
                                cols + end[0], rows + end[1]], axis=1))
    edges = np.concatenate(pieces)
    edges = edges[np.lexsort((edges[:, 3], edges[:, 2], edges[:, 1], edges[:, 0]))]
    return _chain_edges(edges.tolist())


def _chain_edges(edges: List[List[int]]) -> List[np.ndarray]:
    """Chain sorted directed edges into polygons (Stage's multimap walk; see above)."""
    by_start = {}
    for index, (x0, y0, _, _) in enumerate(edges):
        by_start.setdefault((x0, y0), []).append(index)
    cursor = {key: 0 for key in by_start}
    used = [False] * len(edges)
    polygons = []
    seed = 0
    while True:
        while seed < len(edges) and used[seed]:
            seed += 1
        if seed == len(edges):
            return polygons
        polygon: List[Tuple[int, int]] = []
        index = seed
        while index is not None:
            used[index] = True
            x0, y0, x1, y1 = edges[index]
            cursor[(x0, y0)] += 1
            point = (x0, -y0)
            if len(polygon) > 2 and _direction(polygon[-2], polygon[-1]) == \
                    _direction(polygon[-1], point):
                polygon[-1] = point
            else:
                polygon.append(point)
            index = None
            following = by_start.get((x1, y1))
            if following is not None:
                position = cursor[(x1, y1)]
                if position < len(following):
                    index = following[position]
        polygons.append(np.array(polygon, dtype=np.float64))


def _direction(start: Tuple[int, int], end: Tuple[int, int]) -> Tuple[int, int]:
    return ((end[0] > start[0]) - (end[0] < start[0]), (end[1] > start[1]) - (end[1] < start[1]))


def _calc_size(polygons: List[np.ndarray], size: Tuple[float, float]) -> List[np.ndarray]:
    """Scale polygons so that their bounding box fills ``size``, centred (CalcSize)."""
    points = np.concatenate(polygons)
    low, high = points.min(axis=0), points.max(axis=0)
    extent = high - low
    extent = np.where(np.abs(extent) >= np.finfo(float).eps, extent, np.finfo(float).eps)
    offset = low + extent / 2.0
    scale = np.asarray(size, dtype=np.float64) / extent
    return [(polygon - offset) * scale for polygon in polygons]


def body_polygons(size: Tuple[float, float], solid: Optional[np.ndarray] = None,
                  blocks: Optional[List[np.ndarray]] = None, boundary: bool = False
                  ) -> List[np.ndarray]:
    """Return a model's body polygons in its own frame, metres, as Stage holds them.

    Args:
        size: the model's size (x, y), metres.
        solid: its bitmap (see world.Obstacle), or None.
        blocks: its own polygons, or None (with no bitmap either: a unit square).
        boundary: add Stage's four boundary strips.

    Stage scales the body when it sets the model's size, again after loading a bitmap,
    again for ``boundary`` and once at the end of loading the model; each pass can move
    corners by a rounding error, and corners on cell edges are sensitive to that, so the
    passes are repeated here.
    """
    polygons = [np.asarray(block, dtype=np.float64) for block in blocks or ()]
    if not polygons:
        polygons = [_UNIT_SQUARE.copy()]
    polygons = _calc_size(polygons, size)
    if solid is not None:
        polygons = polygons if blocks else []
        polygons = _calc_size(polygons + trace_outlines(solid), size)
    if boundary:
        polygons = _calc_size(polygons, size)
        points = np.concatenate(polygons)
        (x0, y0), (x1, y1) = points.min(axis=0), points.max(axis=0)
        width, height, thin = x1 - x0, y1 - y0, BOUNDARY_WIDTH
        for x, y, dx, dy in ((x0, y0, thin, height), (x0, y0, width, thin),
                             (x0, y1 - thin, width, thin), (x1 - thin, y0, thin, height)):
            polygons.append(np.array([[x, y], [x + dx, y], [x + dx, y + dy], [x, y + dy]]))
    return _calc_size(polygons, size)


def polygon_cells(pose: Pose2D, polygons: List[np.ndarray], cells_per_metre: float
                  ) -> Tuple[np.ndarray, np.ndarray]:
    """Return the cells (x, y indices) of polygons drawn at ``pose`` (LocalToPixels, MapPoly).

    Args:
        pose: where the polygons' frame lies in the world (a model's pose with its origin).
        polygons: (N, 2) arrays of corners in that frame, metres.
        cells_per_metre: 1 / resolution.

    Returns:
        (cx, cy) int64 arrays, one entry per cell of every side (a cell may repeat).
    """
    cos_yaw, sin_yaw = math.cos(pose.yaw), math.sin(pose.yaw)
    starts, ends = [], []
    for polygon in polygons:
        x = pose.x + polygon[:, 0] * cos_yaw - polygon[:, 1] * sin_yaw
        y = pose.y + polygon[:, 0] * sin_yaw + polygon[:, 1] * cos_yaw
        corners = np.stack([np.floor(x * cells_per_metre), np.floor(y * cells_per_metre)],
                           axis=1).astype(np.int64)
        starts.append(corners)
        ends.append(np.roll(corners, -1, axis=0))
    starts, ends = np.concatenate(starts), np.concatenate(ends)
    return line_cells(starts[:, 0], starts[:, 1], ends[:, 0], ends[:, 1])


def line_cells(x0: np.ndarray, y0: np.ndarray, x1: np.ndarray, y1: np.ndarray
               ) -> Tuple[np.ndarray, np.ndarray]:
    """Return the cells of 4-connected lines between integer cells, each end excluded.

    Stage's line walk: from the start cell, |dx| + |dy| unit steps, an x step whenever the
    error term ``(2 i + 1) |dy| - (2 j + 1) |dx|`` (after i x and j y steps) is negative,
    else a y step. Along the longer axis each column (row) then holds one or two cells.
    """
    x0, y0, x1, y1 = (np.asarray(v, dtype=np.int64) for v in (x0, y0, x1, y1))
    dx, dy = x1 - x0, y1 - y0
    sx, sy = np.where(dx < 0, -1, 1), np.where(dy < 0, -1, 1)
    ax, ay = np.abs(dx), np.abs(dy)
    error = ay - ax
    x_major = ax >= ay
    major = np.where(x_major, ax, ay)
    segment = np.repeat(np.arange(major.size), major)
    step = np.arange(segment.size) - np.repeat(np.cumsum(major) - major, major)
    minor_before, minor_after = minor_steps(step, ax[segment], ay[segment], error[segment],
                                            x_major[segment])
    minor_before = np.minimum(minor_before, np.where(x_major, ay, ax)[segment])
    minor_after = np.minimum(minor_after, np.where(x_major, ay, ax)[segment])
    second = minor_after > minor_before
    # First cell of each column (row), then the second where the line steps sideways.
    along = np.concatenate([step, step[second]])
    side = np.concatenate([minor_before, minor_before[second] + 1])
    owner = np.concatenate([segment, segment[second]])
    major_is_x = x_major[owner]
    cx = x0[owner] + sx[owner] * np.where(major_is_x, along, side)
    cy = y0[owner] + sy[owner] * np.where(major_is_x, side, along)
    return cx, cy


def minor_steps(column: np.ndarray, ax: np.ndarray, ay: np.ndarray, error: np.ndarray,
                x_major: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Return the minor-axis steps taken on entering and on leaving a major-axis column.

    For the walk with error term ``error`` at column 0 (see :func:`line_cells`): along x
    (``x_major``), the y steps done before the x step into ``column`` and before the x step
    out of it; along y, the same with x and y swapped. Entering column c is leaving c - 1.
    """
    before = np.where(column > 0, minor_after(column - 1, ax, ay, error, x_major), 0)
    return before, minor_after(column, ax, ay, error, x_major)


def minor_after(column: np.ndarray, ax: np.ndarray, ay: np.ndarray, error: np.ndarray,
                x_major: np.ndarray) -> np.ndarray:
    """Return the minor-axis steps taken on leaving a major-axis column (see
    :func:`minor_steps`), with one floor division.

    y steps are taken while error + 2 ay i - 2 ax j >= 0: along x, ``(error + 2 ay c) // t
    + 1``, which is ``(error + t + 2 ay c) // t`` (t = max(2 ax, 1)). x steps are taken
    while error + 2 ay i - 2 ax j < 0: along y, ``-((error - 2 ax c) // t)``, which is
    ``(t - 1 - error + 2 ax c) // t`` (t = max(2 ay, 1)). Both at least 0.
    """
    twice_ax, twice_ay = np.maximum(2 * ax, 1), np.maximum(2 * ay, 1)
    base = np.where(x_major, error + twice_ax, twice_ay - 1 - error)
    slope = np.where(x_major, 2 * ay, 2 * ax)
    return np.maximum(0, (base + slope * column) // np.where(x_major, twice_ax, twice_ay))


class OccupancyGrid:
    """The cells Stage's models occupy, for the laser, for collisions and for its regions.

    Grid index ``[row, col]`` is Stage cell ``(x0_cell + col, y0_cell + row)``, covering
    ``x0 + col * resolution <= x < x0 + (col + 1) * resolution`` (and likewise in y; row 0 is
    the lowest y). The grid spans every model's cells, with at least one free region around.

    Attributes:
        resolution: cell size, metres (``cells_per_metre`` is its inverse, as Stage keeps it).
        x0, y0: world coordinates of the grid's lower-left corner.
        x0_cell, y0_cell: Stage's indices of that cell (multiples of the region width).
        laser: (rows, cols) bool, cells holding a model the robot's laser sees (at its height).
        returns: (rows, cols) float32, that model's ``ranger_return`` (the beam's
            intensity), NaN elsewhere.
        solid: (rows, cols) bool, cells holding a model the robot collides with.
        regions: (rows / 32, cols / 32) bool, regions holding any model's cell (without the
            robot: raytrace adds the robot's own).
    """

    def __init__(self, world: World):
        self.cells_per_metre = 1.0 / world.resolution
        self.resolution = world.resolution
        laser_z = world.robot.laser.ray_z
        robot_height = world.robot.size[2]
        cells = []
        for obstacle in world.obstacles:
            body = stage_compose(obstacle.pose, obstacle.origin)
            polygons = body_polygons(obstacle.size, obstacle.solid, obstacle.blocks,
                                     obstacle.boundary)
            cx, cy = polygon_cells(body, polygons, self.cells_per_metre)
            z_low, z_high = obstacle.z, obstacle.z + obstacle.height
            seen = obstacle.ranger_return >= 0.0 and z_low <= laser_z <= z_high
            blocks = obstacle.obstacle_return and z_low <= robot_height and z_high >= 0.0
            cells.append((cx, cy, obstacle.ranger_return if seen else None, blocks))
        robot_x = math.floor(world.robot.pose.x * self.cells_per_metre)
        robot_y = math.floor(world.robot.pose.y * self.cells_per_metre)
        all_x = np.concatenate([c[0] for c in cells] + [np.array([robot_x])])
        all_y = np.concatenate([c[1] for c in cells] + [np.array([robot_y])])
        low_x = (int(all_x.min()) >> REGION_BITS) - 1
        low_y = (int(all_y.min()) >> REGION_BITS) - 1
        high_x = (int(all_x.max()) >> REGION_BITS) + 2
        high_y = (int(all_y.max()) >> REGION_BITS) + 2
        self.x0_cell, self.y0_cell = low_x * REGION_WIDTH, low_y * REGION_WIDTH
        self.x0 = self.x0_cell * self.resolution
        self.y0 = self.y0_cell * self.resolution
        shape = ((high_y - low_y) * REGION_WIDTH, (high_x - low_x) * REGION_WIDTH)
        self.returns = np.full(shape, np.nan, dtype=np.float32)
        self.solid = np.zeros(shape, dtype=bool)
        occupied = np.zeros(shape, dtype=bool)
        # In a cell shared by several models the first in the file answers the laser.
        for cx, cy, seen, blocks in reversed(cells):
            rows, cols = cy - self.y0_cell, cx - self.x0_cell
            occupied[rows, cols] = True
            if seen is not None:
                self.returns[rows, cols] = seen
            if blocks:
                self.solid[rows, cols] = True
        self.laser = ~np.isnan(self.returns)
        self.regions = pool_any(occupied, REGION_WIDTH)

    @property
    def shape(self) -> Tuple[int, int]:
        """(rows, cols)."""
        return self.laser.shape

    def cell_of(self, x: np.ndarray, y: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Return the (row, col) grid indices of the cells holding points (may be outside)."""
        col = np.floor(np.asarray(x) * self.cells_per_metre).astype(np.int64) - self.x0_cell
        row = np.floor(np.asarray(y) * self.cells_per_metre).astype(np.int64) - self.y0_cell
        return row, col

    def lookup(self, layer: np.ndarray, cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
        """Return ``layer`` (bool) at Stage cells (cx, cy); cells outside the grid are empty."""
        rows, cols = np.asarray(cy) - self.y0_cell, np.asarray(cx) - self.x0_cell
        inside = (rows >= 0) & (rows < self.shape[0]) & (cols >= 0) & (cols < self.shape[1])
        # Every cell looked up (those outside at row 0, col 0), then masked: no gathering.
        return layer[np.where(inside, rows, 0), np.where(inside, cols, 0)] & inside
