"""How well an occupancy grid matches the true walls: three shares in 0..1.

- ``on_walls``: of the occupied cells, the share whose centre lies within ``tolerance``
  (by default one cell + 0.1 m) of a true wall;
- ``walls_found``: of the true walls the laser saw (wall sample points within one cell of
  a scan's end point), the share of length within ``tolerance`` of an occupied cell;
- ``path_free``: of the robot's positions, the share on free cells.

The true walls are given as points sampled densely along them (:func:`segment_samples`
for line segments, :func:`cell_samples` for a boolean grid of solid cells) plus the slack
that sampling leaves (``sample_slack``).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from lab3_0036465831.core.occupancy_grid import GridInfo, cell_centres, cells_of, classify


class GridQuality(NamedTuple):
    """The three shares, and the counts they come from."""

    on_walls: float
    walls_found: float
    path_free: float
    occupied_cells: int
    seen_samples: int
    path_points: int


def within(points: np.ndarray, targets: np.ndarray, distance: float) -> np.ndarray:
    """Return, for each (N, 2) point, whether some (M, 2) target lies within ``distance``.

    Exact (no rasterising): targets are hashed into square buckets of side ``distance``
    and each point is compared with the targets of the 3 x 3 buckets around it.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    targets = np.asarray(targets, dtype=np.float64).reshape(-1, 2)
    result = np.zeros(points.shape[0], dtype=bool)
    if points.shape[0] == 0 or targets.shape[0] == 0 or not distance > 0.0:
        return result
    origin = np.minimum(points.min(axis=0), targets.min(axis=0)) - distance
    target_cells = np.floor((targets - origin) / distance).astype(np.int64)
    point_cells = np.floor((points - origin) / distance).astype(np.int64)
    width = int(max(target_cells[:, 0].max(), point_cells[:, 0].max())) + 3
    keys = target_cells[:, 1] * width + target_cells[:, 0]
    order = np.argsort(keys, kind='stable')
    keys, sorted_targets = keys[order], targets[order]
    limit = distance * distance
    for d_row in (-1, 0, 1):
        for d_col in (-1, 0, 1):
            wanted = (point_cells[:, 1] + d_row) * width + point_cells[:, 0] + d_col
            first = np.searchsorted(keys, wanted, side='left')
            last = np.searchsorted(keys, wanted, side='right')
            counts = last - first
            todo = np.flatnonzero((counts > 0) & ~result)
            if todo.size == 0:
                continue
            pairs = counts[todo]
            point_of_pair = np.repeat(todo, pairs)
            target_of_pair = np.repeat(first[todo] - np.cumsum(pairs) + pairs, pairs) \
                + np.arange(point_of_pair.size)
            gap = points[point_of_pair] - sorted_targets[target_of_pair]
            close = np.einsum('ij,ij->i', gap, gap) <= limit
            result[point_of_pair[close]] = True
    return result


def segment_samples(segments: np.ndarray, spacing: float) -> np.ndarray:
    """Return points every ``spacing`` (or closer) along (S, 4) segments x0, y0, x1, y1."""
    segments = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    lengths = np.hypot(segments[:, 2] - segments[:, 0], segments[:, 3] - segments[:, 1])
    counts = np.maximum(1, np.ceil(lengths / spacing).astype(np.int64)) + 1
    segment = np.repeat(np.arange(segments.shape[0]), counts)
    along = (np.arange(segment.size) - np.repeat(np.cumsum(counts) - counts, counts)) \
        / (counts[segment] - 1)
    start, end = segments[segment, 0:2], segments[segment, 2:4]
    return start + along[:, None] * (end - start)


def cell_samples(solid: np.ndarray, x0: float, y0: float, resolution: float) -> np.ndarray:
    """Return the centres of the solid cells that touch a free cell (the walls' faces).

    Cell ``(row, col)`` covers ``[x0 + col * res, ...)`` with row 0 the lowest y.
    """
    solid = np.asarray(solid, dtype=bool)
    padded = np.pad(solid, 1, constant_values=False)
    face = solid & ~(padded[:-2, 1:-1] & padded[2:, 1:-1]
                     & padded[1:-1, :-2] & padded[1:-1, 2:])
    info = GridInfo(resolution, x0, y0, solid.shape[0], solid.shape[1])
    return cell_centres(info, face)


def evaluate(values: np.ndarray, info: GridInfo, wall_samples: np.ndarray,
             end_points: np.ndarray, path: np.ndarray, sample_slack: float = 0.0,
             tolerance: float = None) -> GridQuality:
    """Measure a grid against the true walls.

    Args:
        values: (rows, cols) occupancy values.
        info: the grid's placement.
        wall_samples: (W, 2) points along the true walls (the fixed frame).
        end_points: (E, 2) the scans' end points (valid beams) in the fixed frame.
        path: (P, 2) the robot's (or the laser's) positions.
        sample_slack: how far a true wall may lie from its nearest sample.
        tolerance: how close counts as on a wall; default one cell + 0.1 m.
    """
    if tolerance is None:
        tolerance = info.resolution + 0.1
    occupied, free = classify(values)
    centres = cell_centres(info, occupied)
    on_walls = within(centres, wall_samples, tolerance + sample_slack)
    seen = within(wall_samples, end_points, info.resolution + sample_slack)
    found = within(wall_samples[seen], centres, tolerance + sample_slack)
    path = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    row, col = cells_of(info, path)
    inside = (row >= 0) & (row < info.rows) & (col >= 0) & (col < info.cols)
    on_free = np.zeros(path.shape[0], dtype=bool)
    on_free[inside] = free[row[inside], col[inside]]
    return GridQuality(_share(on_walls), _share(found), _share(on_free),
                       int(centres.shape[0]), int(np.count_nonzero(seen)), path.shape[0])


def _share(mask: np.ndarray) -> float:
    return float(np.mean(mask)) if mask.size else math.nan
