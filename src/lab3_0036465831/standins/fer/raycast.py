"""Vectorised 2D ray casting of laser scans against line segments.

A scan is a fan of beams from one origin; each beam stops at the nearest segment it meets.
Testing every beam of every scan against every segment costs ``scans * beams * segments``
operations. Instead, each segment is projected onto each scan's beam fan: it covers only the
beams between the directions of its two end points, so only those (scan, beam) pairs are
computed. Within one segment a (scan, beam) pair occurs at most once, so the running minimum
is updated with plain fancy indexing, without ``ufunc.at``.
"""
from typing import Tuple

import numpy as np

from lab3_0036465831.geometry import TWO_PI, wrap_angle


def cast_scans(origins: np.ndarray, headings: np.ndarray, angle_min: float,
               angle_increment: float, beam_count: int,
               segments: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Cast the beams of many scans against segments; return hit ranges and segment indices.

    Args:
        origins: (B, 2) laser positions in the segments' frame.
        headings: (B,) laser yaw angles, radians.
        angle_min: angle of beam 0 relative to the laser's x axis, radians.
        angle_increment: angle step between beams, radians (> 0).
        beam_count: number of beams per scan.
        segments: (S, 4) segments as rows ``x0, y0, x1, y1``.

    Returns:
        ``(ranges, hit_segment)``: (B, beam_count) float64 distances to the nearest hit
        (``inf`` where a beam hits nothing) and (B, beam_count) int indices of the segment
        hit (-1 where nothing).
    """
    origins = np.asarray(origins, dtype=np.float64).reshape(-1, 2)
    headings = np.asarray(headings, dtype=np.float64).reshape(-1)
    segments = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    if headings.shape[0] != origins.shape[0]:
        raise ValueError('origins and headings differ in length: %d != %d'
                         % (origins.shape[0], headings.shape[0]))
    if angle_increment <= 0.0:
        raise ValueError('angle_increment must be positive, got %r' % angle_increment)
    scan_count = origins.shape[0]
    flat_ranges = np.full(scan_count * beam_count, np.inf)
    flat_hits = np.full(scan_count * beam_count, -1, dtype=np.int64)
    for index, (x0, y0, x1, y1) in enumerate(segments):
        scan_idx, beam_idx = _covered_beams(origins, headings, angle_min, angle_increment,
                                            beam_count, x0, y0, x1, y1)
        if scan_idx.size == 0:
            continue
        ranges = _ray_segment_distance(origins[scan_idx], headings[scan_idx]
                                       + angle_min + beam_idx * angle_increment,
                                       x0, y0, x1, y1)
        flat = scan_idx * beam_count + beam_idx
        closer = ranges < flat_ranges[flat]
        flat_ranges[flat[closer]] = ranges[closer]
        flat_hits[flat[closer]] = index
    return (flat_ranges.reshape(scan_count, beam_count),
            flat_hits.reshape(scan_count, beam_count))


def _covered_beams(origins, headings, angle_min, angle_increment, beam_count,
                   x0, y0, x1, y1):
    """Return flat (scan index, beam index) arrays of the beams whose direction meets a segment.

    The segment, seen from a scan origin, spans the shorter arc between the directions of its
    end points. That arc may cross the +-pi seam behind the laser, so it is matched against
    the beam fan twice: as it is and shifted by -2 pi.
    """
    angle0 = np.arctan2(y0 - origins[:, 1], x0 - origins[:, 0]) - headings
    angle1 = np.arctan2(y1 - origins[:, 1], x1 - origins[:, 0]) - headings
    sweep = wrap_angle(angle1 - angle0)
    start = wrap_angle(np.where(sweep >= 0.0, angle0, angle1))
    span = np.abs(sweep)
    scan_parts = []
    beam_parts = []
    for shift in (0.0, -TWO_PI):
        first = np.ceil((start + shift - angle_min) / angle_increment).astype(np.int64)
        last = np.floor((start + shift + span - angle_min) / angle_increment).astype(np.int64)
        first = np.maximum(first, 0)
        last = np.minimum(last, beam_count - 1)
        counts = np.maximum(last - first + 1, 0)
        total = int(counts.sum())
        if total == 0:
            continue
        scans = np.repeat(np.arange(origins.shape[0]), counts)
        offsets = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
        scan_parts.append(scans)
        beam_parts.append(np.repeat(first, counts) + offsets)
    if not scan_parts:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty
    return np.concatenate(scan_parts), np.concatenate(beam_parts)


def _ray_segment_distance(origins, directions, x0, y0, x1, y1):
    """Return the distance along each ray (origin, direction angle) to the segment's line.

    Rays parallel to the segment, or meeting its line behind the origin, give inf.
    """
    ray_x = np.cos(directions)
    ray_y = np.sin(directions)
    seg_x = x1 - x0
    seg_y = y1 - y0
    denominator = ray_x * seg_y - ray_y * seg_x
    to_start_x = x0 - origins[:, 0]
    to_start_y = y0 - origins[:, 1]
    with np.errstate(divide='ignore', invalid='ignore'):
        distance = (to_start_x * seg_y - to_start_y * seg_x) / denominator
    distance[~np.isfinite(distance) | (distance < 0.0)] = np.inf
    return distance
