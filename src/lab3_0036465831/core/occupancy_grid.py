"""Occupancy grid mapping with known poses: log-odds per cell, in a grid that grows to fit.

Each scan, placed at its laser's pose in the fixed frame, gives evidence per cell:

- the cell of each beam's end point (a valid beam, as ``scan_geometry.valid_beams`` rules)
  gets one *hit*;
- the cells between the laser and the end points get one *miss* each: the region the
  beams crossed, up to one cell short of each end point (so a scan never clears the
  wall it hit). A beam without a return crosses free space up to ``clear_range`` and
  marks nothing: ``range_max`` or more (Stage), +inf (REP 117), or exactly 0 (the
  assignment's "no return beam" of the FER bag, and what carmen_to_bag writes). A beam
  with no usable reading (NaN, -inf, negative, below ``range_min``) says nothing at all.

A cell's log-odds is ``hits * logit(HIT_PROBABILITY) + misses * logit(MISS_PROBABILITY)``,
clamped to ``[LOG_ODDS_MIN, LOG_ODDS_MAX]`` when read; a cell no scan reached is unknown.
Sums of counts do not depend on the order of the scans, so scans are batched freely and
the map is the same cell for cell whether it is built scan by scan (the live node) or in
batches (bag_to_map.py).

The misses are counted by the edge crossings of the region each scan crossed, without a
drawing library: see :mod:`~lab3_0036465831.core.crossed_region`.
"""
from __future__ import annotations

import math
from typing import NamedTuple, Optional, Sequence, Tuple

import numpy as np

from lab3_0036465831.core.crossed_region import beam_reach, polygons, row_crossings
from lab3_0036465831.core.planar import Pose, planar_rotation
from lab3_0036465831.core.scan_geometry import ScanProjector

# OctoMap's defaults: a hit makes a cell 70 % likely occupied, a miss 40 %.
HIT_PROBABILITY = 0.7
MISS_PROBABILITY = 0.4
LOG_ODDS_MIN = -2.0   # p = 0.12: a free cell can still be turned occupied by a few hits
LOG_ODDS_MAX = 3.5    # p = 0.97
# How far a beam without a return clears (m), like cartographer's missing_data_ray_length
# (a no-return reading may come from glass or a black surface well inside range_max).
DEFAULT_CLEAR_RANGE = 5.0
# map_saver's defaults (navigation/map_server): occupancy values 0..100; <= 25 free,
# >= 65 occupied, anything else (and -1, unknown) unknown.
FREE_THRESHOLD = 25
OCCUPIED_THRESHOLD = 65
UNKNOWN = -1
# The grid never grows beyond this many cells (8 bytes each); scans that would need more
# (a pose far off, e.g. a broken transform) are left out and counted.
MAX_CELLS = 60_000_000
# Scans wait until this many beams are pending, then are counted in chunks of this many
# scans (small arrays stay in the processor's cache).
_BATCH_BEAMS = 1 << 20
_CHUNK_SCANS = 32
# Hits found are added to the grid once this many wait (8 bytes each).
_UNCOUNTED_HITS = 1 << 22
_GROW_MARGIN_CELLS = 64


def _logit(probability: float) -> float:
    return math.log(probability / (1.0 - probability))


class GridInfo(NamedTuple):
    """Where a grid lies: cell ``(row, col)`` covers ``[x0 + col * res, x0 + (col+1) * res)``
    in x and likewise in y (row 0 is the lowest y, as in nav_msgs/OccupancyGrid)."""

    resolution: float
    x0: float
    y0: float
    rows: int
    cols: int


class _Geometry(NamedTuple):
    """What scans share to be counted together."""

    angle_min: float
    angle_increment: float
    beams: int
    range_min: float
    range_max: float


class OccupancyGridMap:
    """A log-odds occupancy grid in the fixed frame, built from scans at known poses.

    Attributes:
        resolution: cell size (m).
        clear_range: how far a beam without a return clears (m).
        scans: how many scans are in the map (counted or pending) since the last clear.
        rejected: how many scans were left out because the grid would exceed
            ``max_cells``.
    """

    def __init__(self, resolution: float, clear_range: float = DEFAULT_CLEAR_RANGE,
                 max_cells: int = MAX_CELLS) -> None:
        """Create an empty map.

        Args:
            resolution: cell size in metres, > 0.
            clear_range: how far a no-return beam clears (m), >= 0.
            max_cells: the largest number of cells the grid may grow to.
        """
        if not (resolution > 0.0 and math.isfinite(resolution)):
            raise ValueError('resolution must be a positive number of metres, not %r'
                             % (resolution,))
        self.resolution = float(resolution)
        self.clear_range = max(0.0, float(clear_range))
        self.max_cells = int(max_cells)
        self._projectors = {}
        self._log_odds_hit = _logit(HIT_PROBABILITY)
        self._log_odds_miss = _logit(MISS_PROBABILITY)
        self.clear()

    def clear(self) -> None:
        """Forget every scan: the grid is empty again (no cells)."""
        # Lattice offset of cell (0, 0): x0 = col0 * resolution, y0 = row0 * resolution.
        self._col0 = 0
        self._row0 = 0
        self._hits = np.zeros((0, 0), dtype=np.int32)
        # Difference grid of the misses along each row; one column more than the grid.
        self._miss_steps = np.zeros((0, 1), dtype=np.int32)
        # Lattice bounds (low col, low row, high col, high row) the grid must cover, and
        # those of the scans alone (the grid has room to spare around them).
        self._bounds = None
        self._extent = None
        self._pending = {}
        self._pending_beams = 0
        # Hits found but not yet added to the grid: flat cell indices of its current shape,
        # added by one bincount over the grid now and then (cheaper than one per chunk).
        self._uncounted_hits = []
        self._uncounted = 0
        self.scans = 0
        self.rejected = 0

    # -- adding scans --------------------------------------------------------------------

    def add_scan(self, ranges: Sequence[float], angle_min: float, angle_increment: float,
                 range_min: float, range_max: float, pose: Pose) -> bool:
        """Add one scan taken with the laser at ``pose`` in the fixed frame.

        The scan is counted into the grid later, with others (``flush``; reading the map
        flushes).

        Args:
            ranges: the scan's ranges (m).
            angle_min, angle_increment: its beam geometry (rad).
            range_min, range_max: its valid range limits (m).
            pose: (tx, ty, tz, qx, qy, qz, qw) of the laser frame in the fixed frame.

        Returns:
            False if the scan cannot be placed: no beams, or a beam geometry or pose that
            is not finite. True otherwise.
        """
        # Kept as given until counted: a read-only float array as it is, anything else as
        # a float64 copy.
        if not (isinstance(ranges, np.ndarray) and ranges.dtype in (np.float32, np.float64)
                and not ranges.flags.writeable):
            ranges = np.array(ranges, dtype=np.float64)
        ranges = ranges.ravel()
        # A sum is finite only when every term is (NaN and inf carry through it).
        if (ranges.size == 0 or not math.isfinite(sum(pose))
                or not math.isfinite(angle_min) or not math.isfinite(angle_increment)
                or angle_increment == 0.0):
            return False
        # A scan sweeping more than a full turn would count its overlap twice.
        full_turn = int(math.floor(2.0 * math.pi / abs(angle_increment) + 1e-9))
        ranges = ranges[:max(1, full_turn)]
        geometry = _Geometry(float(angle_min), float(angle_increment), ranges.size,
                             float(range_min), float(range_max))
        self._pending.setdefault(geometry, []).append((ranges, tuple(pose)))
        self._pending_beams += ranges.size
        self.scans += 1
        if self._pending_beams >= _BATCH_BEAMS:
            self.flush()
        return True

    def flush(self) -> None:
        """Count the pending scans into the grid (reading the map does it too)."""
        pending, self._pending = self._pending, {}
        self._pending_beams = 0
        for geometry, scans in pending.items():
            for start in range(0, len(scans), _CHUNK_SCANS):
                self._count_chunk(geometry, scans[start:start + _CHUNK_SCANS])
        self._add_hits()

    def _add_hits(self) -> None:
        """Add the hits found so far to the grid."""
        if self._uncounted_hits:
            rows, cols = self._hits.shape
            counts = np.bincount(np.concatenate(self._uncounted_hits), minlength=rows * cols)
            np.add(self._hits, counts.reshape(rows, cols), out=self._hits, casting='unsafe')
            self._uncounted_hits = []
            self._uncounted = 0

    def _unit_vectors(self, geometry: _Geometry) -> Tuple[np.ndarray, np.ndarray]:
        key = geometry[:3]
        projector = self._projectors.get(key)
        if projector is None:
            if len(self._projectors) >= 16:
                self._projectors.clear()
            projector = self._projectors[key] = ScanProjector()
        return projector.unit_vectors(*key)

    def _count_chunk(self, geometry: _Geometry, scans: list) -> None:
        """Count a chunk of scans of one geometry into the grid."""
        ranges = np.stack([scan[0] for scan in scans]).astype(np.float64, copy=False)
        # Per scan: the 2x2 map of the laser's plane into the fixed frame and its origin,
        # in lattice units (cells).
        scale = 1.0 / self.resolution
        linear = np.array([planar_rotation(pose) for _, pose in scans]) * scale
        origin = np.array([pose[:2] for _, pose in scans]) * scale
        cos, sin = self._unit_vectors(geometry)
        hit, reach = beam_reach(ranges, geometry.range_min, geometry.range_max,
                                geometry.angle_increment, self.resolution, self.clear_range)
        polygon_x, polygon_y = polygons(reach, cos, sin, linear, origin)
        # The hits lie within one cell of their polygon vertex (the reach stops one cell
        # short), so each polygon's box grown by two cells holds the scan.
        low_col = np.floor(polygon_x.min(axis=1)).astype(np.int64) - 2
        high_col = np.floor(polygon_x.max(axis=1)).astype(np.int64) + 3
        low_row = np.floor(polygon_y.min(axis=1)).astype(np.int64) - 2
        high_row = np.floor(polygon_y.max(axis=1)).astype(np.int64) + 3
        accepted = np.array([self._reserve(*box) for box in zip(
            low_col.tolist(), low_row.tolist(), high_col.tolist(), high_row.tolist())])
        if not accepted.all():
            self.rejected += int(np.count_nonzero(~accepted))
            self.scans -= int(np.count_nonzero(~accepted))
            if not accepted.any():
                return
            ranges, linear, origin = ranges[accepted], linear[accepted], origin[accepted]
            hit, polygon_x, polygon_y = hit[accepted], polygon_x[accepted], polygon_y[accepted]
            low_col, high_col = low_col[accepted], high_col[accepted]
            low_row, high_row = low_row[accepted], high_row[accepted]
        self._grow()
        # The window of the grid the chunk lies in, in grid cells.
        window = (int(low_col.min()) - self._col0, int(low_row.min()) - self._row0,
                  int(high_col.max()) - self._col0, int(high_row.max()) - self._row0)
        # Beams in increasing angle go round anticlockwise, unless the scan runs the other
        # way or the mount mirrors it.
        determinant = linear[:, 0] * linear[:, 3] - linear[:, 1] * linear[:, 2]
        anticlockwise = (determinant > 0.0) == (geometry.angle_increment > 0.0)
        self._count_misses(polygon_x, polygon_y, anticlockwise, window)
        # The end points of the hits, through the same maps.
        # NaN and inf ranges are not hits; their products are dropped by the mask.
        with np.errstate(invalid='ignore', over='ignore'):
            local_x = ranges * cos
            local_y = ranges * sin
            hit_x = (linear[:, 0:1] * local_x + linear[:, 1:2] * local_y + origin[:, 0:1])[hit]
            hit_y = (linear[:, 2:3] * local_x + linear[:, 3:4] * local_y + origin[:, 1:2])[hit]
        self._count_hits(hit_x, hit_y)

    def _reserve(self, low_col: int, low_row: int, high_col: int, high_row: int) -> bool:
        """Widen the bounds the grid must cover to a box, unless that makes it too large."""
        box = (low_col, low_row, high_col, high_row)
        if self._bounds is not None:
            low_col = min(low_col, self._bounds[0])
            low_row = min(low_row, self._bounds[1])
            high_col = max(high_col, self._bounds[2])
            high_row = max(high_row, self._bounds[3])
        if (high_col - low_col) * (high_row - low_row) > self.max_cells:
            return False
        self._bounds = (low_col, low_row, high_col, high_row)
        extent = self._extent or box
        self._extent = (min(extent[0], box[0]), min(extent[1], box[1]),
                        max(extent[2], box[2]), max(extent[3], box[3]))
        return True

    def _grow(self) -> None:
        """Enlarge the grid to the reserved bounds, with room to spare when it must grow."""
        low_col, low_row, high_col, high_row = self._bounds
        rows, cols = self._hits.shape
        if (low_col >= self._col0 and high_col <= self._col0 + cols
                and low_row >= self._row0 and high_row <= self._row0 + rows):
            return
        # The hits waiting are flat indices of the old shape.
        self._add_hits()
        # Room to spare on every side, so a moving robot does not regrow the grid each time.
        margin_cols = max(_GROW_MARGIN_CELLS, (high_col - low_col) // 4)
        margin_rows = max(_GROW_MARGIN_CELLS, (high_row - low_row) // 4)
        if ((high_col - low_col + 2 * margin_cols) * (high_row - low_row + 2 * margin_rows)
                > self.max_cells):
            margin_cols = margin_rows = 0
        new_col0, new_row0 = low_col - margin_cols, low_row - margin_rows
        new_cols = high_col - low_col + 2 * margin_cols
        new_rows = high_row - low_row + 2 * margin_rows
        hits = np.zeros((new_rows, new_cols), dtype=np.int32)
        steps = np.zeros((new_rows, new_cols + 1), dtype=np.int32)
        if rows and cols:
            row = self._row0 - new_row0
            col = self._col0 - new_col0
            hits[row:row + rows, col:col + cols] = self._hits
            # New columns to the left start at zero, which keeps the prefix sums; the old
            # spare column (crossings right of every old cell centre) now belongs to the
            # first column right of the old ones (or the new spare column).
            steps[row:row + rows, col:col + cols + 1] = self._miss_steps
        self._hits = hits
        self._miss_steps = steps
        self._col0, self._row0 = new_col0, new_row0
        self._bounds = (new_col0, new_row0, new_col0 + new_cols, new_row0 + new_rows)

    def _count_misses(self, polygon_x: np.ndarray, polygon_y: np.ndarray,
                      anticlockwise: np.ndarray, window: Tuple[int, int, int, int]) -> None:
        """Add the row crossings of the polygons to the difference grid's ``window``.

        ``window`` is (low col, low row, high col, high row) of the grid cells holding them.
        """
        low_col, low_row, high_col, high_row = window
        # One column more than the window: crossings right of every cell centre in it.
        width = high_col - low_col + 1
        height = high_row - low_row
        counts = row_crossings(polygon_x, polygon_y, anticlockwise, self._col0 + low_col,
                               self._row0 + low_row, width, height)
        window_steps = self._miss_steps[low_row:low_row + height, low_col:low_col + width]
        # Whole numbers: added as they are, without an int32 copy of the window first.
        np.add(window_steps, counts, out=window_steps, casting='unsafe')

    def _count_hits(self, hit_x: np.ndarray, hit_y: np.ndarray) -> None:
        """Find the cell of each end point (lattice units) for one hit each."""
        if hit_x.size == 0:
            return
        cols = self._hits.shape[1]
        col = np.floor(hit_x).astype(np.int64) - self._col0
        row = np.floor(hit_y).astype(np.int64) - self._row0
        self._uncounted_hits.append(row * cols + col)
        self._uncounted += col.size
        if self._uncounted >= _UNCOUNTED_HITS:
            self._add_hits()

    # -- reading the map -----------------------------------------------------------------

    def _window(self) -> Tuple[int, int, int, int]:
        """Return the grid cells the scans lie in: (low row, high row, low col, high col)."""
        if self._extent is None:
            return 0, 0, 0, 0
        low_col, low_row, high_col, high_row = self._extent
        return (low_row - self._row0, high_row - self._row0,
                low_col - self._col0, high_col - self._col0)

    def info(self) -> GridInfo:
        """Return where the map lies: the cells the scans reach (after counting them)."""
        self.flush()
        low_row, high_row, low_col, high_col = self._window()
        return GridInfo(self.resolution, (self._col0 + low_col) * self.resolution,
                        (self._row0 + low_row) * self.resolution, high_row - low_row,
                        high_col - low_col)

    def counts(self) -> Tuple[np.ndarray, np.ndarray]:
        """Return (hits, misses) per cell of :meth:`info`'s grid, int32 arrays (copies)."""
        self.flush()
        low_row, high_row, low_col, high_col = self._window()
        # No crossing lies left of the scans, so the running sum may start at their edge.
        misses = np.cumsum(self._miss_steps[low_row:high_row, low_col:high_col], axis=1,
                           dtype=np.int64)
        return (self._hits[low_row:high_row, low_col:high_col].copy(),
                misses.astype(np.int32))

    def log_odds(self) -> Tuple[np.ndarray, np.ndarray]:
        """Return (clamped log-odds, known mask) per cell."""
        hits, misses = self.counts()
        log_odds = hits * self._log_odds_hit + misses * self._log_odds_miss
        np.clip(log_odds, LOG_ODDS_MIN, LOG_ODDS_MAX, out=log_odds)
        return log_odds, (hits > 0) | (misses > 0)

    def occupancy(self) -> np.ndarray:
        """Return nav_msgs/OccupancyGrid values: 0..100 (percent occupied), -1 unknown.

        Returns:
            (rows, cols) int8 array, row 0 the lowest y.
        """
        log_odds, known = self.log_odds()
        probability = 1.0 - 1.0 / (1.0 + np.exp(log_odds))
        values = np.rint(probability * 100.0).astype(np.int8)
        values[~known] = UNKNOWN
        return values


def crop_to_known(values: np.ndarray, info: GridInfo, border: int = 1
                  ) -> Tuple[np.ndarray, GridInfo]:
    """Return the part of a grid holding its known cells, with ``border`` cells around.

    Args:
        values: (rows, cols) occupancy values (-1 unknown).
        info: the grid's placement.
        border: unknown cells kept on each side (within the grid).

    Returns:
        (values, info) of the cropped grid; the grid unchanged when nothing is known.
    """
    known_rows = np.flatnonzero((values >= 0).any(axis=1))
    known_cols = np.flatnonzero((values >= 0).any(axis=0))
    if known_rows.size == 0:
        return values, info
    low_row = max(0, int(known_rows[0]) - border)
    high_row = min(info.rows, int(known_rows[-1]) + 1 + border)
    low_col = max(0, int(known_cols[0]) - border)
    high_col = min(info.cols, int(known_cols[-1]) + 1 + border)
    cropped = GridInfo(info.resolution, info.x0 + low_col * info.resolution,
                       info.y0 + low_row * info.resolution, high_row - low_row,
                       high_col - low_col)
    return values[low_row:high_row, low_col:high_col], cropped


def classify(values: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Return (occupied, free) masks of occupancy values, by map_saver's thresholds."""
    values = np.asarray(values)
    return values >= OCCUPIED_THRESHOLD, (values >= 0) & (values <= FREE_THRESHOLD)


def cell_centres(info: GridInfo, mask: np.ndarray) -> np.ndarray:
    """Return the (N, 2) fixed-frame centres of the cells set in ``mask``."""
    rows, cols = np.nonzero(mask)
    return np.stack([info.x0 + (cols + 0.5) * info.resolution,
                     info.y0 + (rows + 0.5) * info.resolution], axis=1)


def cells_of(info: GridInfo, points: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Return the (row, col) of the cells holding (N, 2) points (may be out of range)."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    col = np.floor((points[:, 0] - info.x0) / info.resolution).astype(np.int64)
    row = np.floor((points[:, 1] - info.y0) / info.resolution).astype(np.int64)
    return row, col


def optional_resolution(value) -> Optional[float]:
    """Return a grid resolution parameter as metres, or None when it turns the grid off."""
    try:
        resolution = float(value)
    except (TypeError, ValueError):
        return None
    return resolution if resolution > 0.0 and math.isfinite(resolution) else None
