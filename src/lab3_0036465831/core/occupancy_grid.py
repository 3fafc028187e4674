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

How the misses are counted, and why no drawing library is needed. The region a scan
crossed is a polygon: the laser, each beam's reach in turn (one cell short of its end
point; ``clear_range`` for a beam without a return; the laser for one without a reading,
unless it lies in a gap of at most MAX_BRIDGED_GAP, which is bridged at the nearer of its
neighbours), and the laser again. Filling it cell by cell costs its area: on the FER
stand-in bag about 67,000 cells per scan, over 10,000 scans. Instead each polygon edge adds
+-1 at the cells where it crosses a row of cell centres (its winding number contribution,
left to right), into one difference grid shared by all scans; one cumulative sum along the
rows at the end turns it into the miss count of every cell. That costs the polygon's
perimeter in rows, about 2,200 crossings per FER scan plus its 1,083 vertices, all done by
numpy (``np.repeat``, ``np.bincount``) over chunks of scans, with no per-beam or per-cell
Python. OpenCV's ``fillPoly`` or scikit-image's ``draw.polygon`` (the C alternatives in
Debian) overwrite instead of add, so each scan would need its own canvas, filled and then
added over its whole bounding box (about 250,000 cells per FER scan): more work than the
crossings, and a large dependency (python3-opencv brings about 150 Debian packages).
"""
from __future__ import annotations

import math
from typing import NamedTuple, Optional, Sequence, Tuple

import numpy as np

from lab3_0036465831.core.planar import Pose, planar_rotation
from lab3_0036465831.core.scan_geometry import ScanProjector, valid_beams

# OctoMap's defaults: a hit makes a cell 70 % likely occupied, a miss 40 %.
HIT_PROBABILITY = 0.7
MISS_PROBABILITY = 0.4
LOG_ODDS_MIN = -2.0   # p = 0.12: a free cell can still be turned occupied by a few hits
LOG_ODDS_MAX = 3.5    # p = 0.97
# How far a beam without a return clears (m), like cartographer's missing_data_ray_length
# (a no-return reading may come from glass or a black surface well inside range_max).
DEFAULT_CLEAR_RANGE = 5.0
# A gap of beams without a valid reading (grazing dropouts) at most this wide is bridged:
# it is crossed up to the nearer of its two neighbours; a wider one is left alone.
MAX_BRIDGED_GAP = math.radians(2.0)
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
        hit, reach = self._reach(ranges, geometry)
        polygon_x, polygon_y = _polygons(reach, cos, sin, linear, origin)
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

    def _reach(self, ranges: np.ndarray, geometry: _Geometry
               ) -> Tuple[np.ndarray, np.ndarray]:
        """Return (hit mask, how far each beam crosses free space) of (S, N) ranges."""
        range_max = geometry.range_max
        hit = valid_beams(ranges, geometry.range_min, range_max)
        with np.errstate(invalid='ignore'):
            no_return = np.isposinf(ranges) | (ranges == 0.0)
            if math.isfinite(range_max) and range_max > 0.0:
                no_return |= (ranges >= range_max) & np.isfinite(ranges)
        clear_to = self.clear_range
        if math.isfinite(range_max) and range_max > 0.0:
            clear_to = min(clear_to, range_max)
        # Misses stop one cell short of an end point.
        reach = np.where(hit, np.maximum(ranges - self.resolution, 0.0), 0.0)
        reach[no_return] = clear_to
        silent = ~(hit | no_return)
        if silent.any():
            _bridge_gaps(reach, silent,
                         int(MAX_BRIDGED_GAP / abs(geometry.angle_increment)))
        return hit, reach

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
        """Add the row crossings of every polygon edge to the difference grid.

        Args:
            polygon_x, polygon_y: (S, V) closed polygons, one a row, in lattice units (the
                last vertex equals the first).
            anticlockwise: (S,) whether each polygon goes round anticlockwise.
            window: (low col, low row, high col, high row) of the grid cells holding them.
        """
        low_col, low_row, high_col, high_row = window
        # One column more than the window: crossings right of every cell centre in it.
        width = high_col - low_col + 1
        height = high_row - low_row
        vertices = polygon_x.shape[1]
        # An edge crosses the centre line of row k (y = k + 0.5) when k lies in
        # [ceil(min(y0, y1) - 0.5), ceil(max(y0, y1) - 0.5)): half-open, so a vertex shared
        # by two edges counts once. ``row_step`` is the signed count.
        row_of = np.ceil(polygon_y - 0.5)
        row_step = np.diff(row_of, axis=1).ravel()
        edge = np.flatnonzero(row_step)
        row_step = row_step[edge]
        polygon = edge // (vertices - 1)
        start = edge + polygon                     # the edge's first vertex
        x0 = polygon_x.ravel()[start]
        y0 = polygon_y.ravel()[start]
        slope = (polygon_x.ravel()[start + 1] - x0) / (polygon_y.ravel()[start + 1] - y0)
        first_row = row_of.ravel()[start] + np.minimum(row_step, 0.0)
        # The first cell whose centre lies right of a crossing at x is floor(x + 0.5), and
        # row r, column c of the window is cell r * width + c: along an edge, crossing k
        # (row first_row + k) is floor(base + k * (width + slope)), one expression.
        base = ((first_row - (self._row0 + low_row)) * width
                + x0 + (first_row + 0.5 - y0) * slope + (0.5 - self._col0 - low_col))
        stride = width + slope
        # Seen from the cells to its right, a downward edge of an anticlockwise polygon
        # enters it (+1) and an upward one leaves it (-1).
        entering = (row_step < 0.0) == anticlockwise[polygon]
        crossings = np.abs(row_step).astype(np.int64)
        step = np.arange(int(crossings.sum()), dtype=np.float64) - np.repeat(
            np.cumsum(crossings) - crossings, crossings)
        # Every value is positive (inside the window), so truncating is the floor.
        flat = (np.repeat(base, crossings)
                + step * np.repeat(stride, crossings)).astype(np.int64)
        weight = np.repeat(np.where(entering, 1.0, -1.0), crossings)
        counts = np.bincount(flat, weights=weight, minlength=height * width)
        window_steps = self._miss_steps[low_row:low_row + height, low_col:low_col + width]
        # Whole numbers: added as they are, without an int32 copy of the window first.
        np.add(window_steps, counts.reshape(height, width), out=window_steps,
               casting='unsafe')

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


def _polygons(reach: np.ndarray, cos: np.ndarray, sin: np.ndarray, linear: np.ndarray,
              origin: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Return the crossed regions' closed polygons, one a row, in lattice units.

    Vertices: the laser, each beam's reach in turn, the laser again.

    Args:
        reach: (S, N) how far each beam crosses free space (m).
        cos, sin: (N,) the beams' unit vectors in the laser frame.
        linear: (S, 4) each laser plane's 2x2 map into the fixed frame, over the cell size.
        origin: (S, 2) each laser's position, over the cell size.

    Returns:
        (S, N + 2) x and y.
    """
    scans, beams = reach.shape
    local_x = np.zeros((scans, beams + 2))
    local_y = np.zeros((scans, beams + 2))
    np.multiply(reach, cos, out=local_x[:, 1:-1])
    np.multiply(reach, sin, out=local_y[:, 1:-1])
    polygon_x = local_x * linear[:, 0:1]
    polygon_x += local_y * linear[:, 1:2]
    polygon_x += origin[:, 0:1]
    local_x *= linear[:, 2:3]
    local_y *= linear[:, 3:4]
    local_y += local_x
    local_y += origin[:, 1:2]
    return polygon_x, local_y


def _bridge_gaps(reach: np.ndarray, silent: np.ndarray, widest: int) -> None:
    """Let short runs of beams without a reading cross up to the nearer neighbour's reach.

    Args:
        reach: (S, N) reaches, changed in place.
        silent: (S, N) True for the beams without a reading.
        widest: the longest run (beams) that is bridged.
    """
    if widest < 1:
        return
    beams = reach.shape[1]
    # Runs of silent beams in the flattened array, cut at the scans' ends.
    edges = np.diff(np.pad(silent, ((0, 0), (1, 1))).astype(np.int8), axis=1)
    run_scan, run_start = np.nonzero(edges == 1)
    run_end = np.nonzero(edges == -1)[1]
    inner = (run_start > 0) & (run_end < beams) & (run_end - run_start <= widest)
    run_scan, run_start, run_end = run_scan[inner], run_start[inner], run_end[inner]
    if run_scan.size == 0:
        return
    lengths = run_end - run_start
    nearer = np.minimum(reach[run_scan, run_start - 1], reach[run_scan, run_end])
    scan = np.repeat(run_scan, lengths)
    beam = np.repeat(run_start - np.cumsum(lengths) + lengths, lengths) + np.arange(scan.size)
    reach[scan, beam] = np.repeat(nearer, lengths)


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
