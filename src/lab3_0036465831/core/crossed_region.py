"""The region a scan crossed, and the cells it covers counted by its edges' row crossings.

An occupancy grid gets a miss in each cell a scan's beams crossed (see
:mod:`~lab3_0036465831.core.occupancy_grid`); this is how those cells are found, and why no
drawing library is needed. The region a scan crossed is a polygon: the laser, each beam's
reach in turn (one cell short of its end point; ``clear_range`` for a beam without a
return; the laser for one without a reading, unless it lies in a gap of at most
MAX_BRIDGED_GAP, which is bridged at the nearer of its neighbours), and the laser again.
Filling it cell by cell costs its area: on the FER stand-in bag about 67,000 cells per
scan, over 10,000 scans. Instead each polygon edge adds +-1 at the cells where it crosses a
row of cell centres (its winding number contribution, left to right), into one difference
grid shared by all scans; one cumulative sum along the rows at the end turns it into the
miss count of every cell. That costs the polygon's perimeter in rows, about 2,200 crossings
per FER scan plus its 1,083 vertices, all done by numpy (``np.repeat``, ``np.bincount``)
over chunks of scans, with no per-beam or per-cell Python. OpenCV's ``fillPoly`` or
scikit-image's ``draw.polygon`` (the C alternatives in Debian) overwrite instead of add, so
each scan would need its own canvas, filled and then added over its whole bounding box
(about 250,000 cells per FER scan): more work than the crossings, and a large dependency
(python3-opencv brings about 150 Debian packages).
"""
from __future__ import annotations

import math
from typing import Tuple

import numpy as np

from lab3_0036465831.core.scan_geometry import valid_beams

# A gap of beams without a valid reading (grazing dropouts) at most this wide is bridged:
# it is crossed up to the nearer of its two neighbours; a wider one is left alone.
MAX_BRIDGED_GAP = math.radians(2.0)


def beam_reach(ranges: np.ndarray, range_min: float, range_max: float, angle_increment: float,
               resolution: float, clear_range: float) -> Tuple[np.ndarray, np.ndarray]:
    """Return (hit mask, how far each beam crosses free space) of (S, N) ranges.

    A valid beam crosses up to one cell (``resolution``) short of its end point; one
    without a return (``range_max`` or more, +inf, exactly 0) up to ``clear_range`` (at
    most ``range_max``); one without a reading not at all, unless it lies in a gap of at
    most MAX_BRIDGED_GAP, which crosses up to the nearer of its neighbours' reaches.
    """
    hit = valid_beams(ranges, range_min, range_max)
    with np.errstate(invalid='ignore'):
        no_return = np.isposinf(ranges) | (ranges == 0.0)
        if math.isfinite(range_max) and range_max > 0.0:
            no_return |= (ranges >= range_max) & np.isfinite(ranges)
    clear_to = clear_range
    if math.isfinite(range_max) and range_max > 0.0:
        clear_to = min(clear_to, range_max)
    # Misses stop one cell short of an end point.
    reach = np.where(hit, np.maximum(ranges - resolution, 0.0), 0.0)
    reach[no_return] = clear_to
    silent = ~(hit | no_return)
    if silent.any():
        _bridge_gaps(reach, silent, int(MAX_BRIDGED_GAP / abs(angle_increment)))
    return hit, reach


def polygons(reach: np.ndarray, cos: np.ndarray, sin: np.ndarray, linear: np.ndarray,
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


def row_crossings(polygon_x: np.ndarray, polygon_y: np.ndarray, anticlockwise: np.ndarray,
                  col0: int, row0: int, width: int, height: int) -> np.ndarray:
    """Return the winding steps of closed polygons along the rows of a window of cells.

    Summed along a row (``np.cumsum(axis=1)``), the steps give how many polygons cover
    each cell's centre.

    Args:
        polygon_x, polygon_y: (S, V) closed polygons, one a row, in lattice units (the
            last vertex equals the first).
        anticlockwise: (S,) whether each polygon goes round anticlockwise.
        col0, row0: the lattice column and row of the window's first cell.
        width, height: the window's size in cells; ``width`` has one column more than the
            cells, for the crossings right of every cell centre.

    Returns:
        (height, width) float array of whole numbers.
    """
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
    base = (first_row - row0) * width + x0 + (first_row + 0.5 - y0) * slope + (0.5 - col0)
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
    return counts.reshape(height, width)
