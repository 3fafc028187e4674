"""Laser scan geometry: beam angles, which beams are valid, and their Cartesian points.

The rule for a valid beam is the one RViz's LaserScan display draws (laser_geometry keeps
``range_min <= r < range_max``), plus the assignment's "no return is exactly 0" filter
(Task 4 c)): the points must match what the LaserScan display shows. A beam's angle is
``angle_min + i * angle_increment`` (Task 3 d)), with ``i`` running over the ranges
actually present in the message.
"""
import math
from typing import Sequence, Tuple

import numpy as np

_EMPTY = np.empty(0)


def beam_angles(angle_min: float, angle_increment: float, beam_count: int) -> np.ndarray:
    """Return the angle of every beam: ``angle_min + i * angle_increment`` (Task 3 d)).

    Args:
        angle_min: angle of the first beam (rad).
        angle_increment: angle between neighbouring beams (rad); may be negative.
        beam_count: number of beams.

    Returns:
        float64 array of ``beam_count`` angles.
    """
    return angle_min + np.arange(beam_count, dtype=np.float64) * angle_increment


def valid_beams(ranges: np.ndarray, range_min: float, range_max: float) -> np.ndarray:
    """Return the mask of beams that hit something: finite, != 0, >= range_min, < range_max.

    NaN limits make every beam invalid (comparisons with NaN are false), as in laser_geometry.

    Args:
        ranges: float array of measured ranges (m).
        range_min: the scan's minimum valid range (m).
        range_max: the scan's maximum range (m); a return at exactly range_max is no return.

    Returns:
        Boolean mask, True for the beams that become points.
    """
    with np.errstate(invalid='ignore'):
        return (np.isfinite(ranges) & (ranges != 0.0)
                & (ranges >= range_min) & (ranges < range_max))


class ScanProjector:
    """Project laser scans to Cartesian points, caching the unit vectors of the beams.

    The cos/sin table is keyed on (angle_min, angle_increment, beam count), as
    laser_geometry's LaserProjection caches it, so a stream of scans from one sensor pays
    for the trigonometry once.
    """

    def __init__(self) -> None:
        """Create a projector with an empty cache."""
        self._key = None
        self._cos = _EMPTY
        self._sin = _EMPTY

    def unit_vectors(self, angle_min: float, angle_increment: float,
                     beam_count: int) -> Tuple[np.ndarray, np.ndarray]:
        """Return (cos, sin) of the beam angles, from the cache when the geometry is unchanged.

        Args:
            angle_min: angle of the first beam (rad).
            angle_increment: angle between neighbouring beams (rad).
            beam_count: number of beams.

        Returns:
            Two float64 arrays of ``beam_count`` values (read-only views of the cache).
        """
        key = (angle_min, angle_increment, beam_count)
        if key != self._key:
            angles = beam_angles(angle_min, angle_increment, beam_count)
            self._cos = np.cos(angles)
            self._sin = np.sin(angles)
            self._cos.flags.writeable = False
            self._sin.flags.writeable = False
            self._key = key
        return self._cos, self._sin

    def project(self, ranges: Sequence[float], angle_min: float, angle_increment: float,
                range_min: float, range_max: float) -> Tuple[np.ndarray, np.ndarray]:
        """Return the x and y (laser frame, m) of the valid beams of a scan.

        Any message content is accepted: NaN/inf ranges are dropped, a non-finite
        angle_min or angle_increment yields no points, never an exception.

        Args:
            ranges: the scan's ranges (a sequence or array of floats).
            angle_min: angle of the first beam (rad).
            angle_increment: angle between neighbouring beams (rad).
            range_min: minimum valid range (m).
            range_max: maximum range (m).

        Returns:
            (x, y): float64 arrays of equal length, in beam order.
        """
        ranges = np.asarray(ranges, dtype=np.float64).ravel()
        if (ranges.size == 0 or not math.isfinite(angle_min)
                or not math.isfinite(angle_increment)):
            return _EMPTY, _EMPTY
        cos, sin = self.unit_vectors(angle_min, angle_increment, ranges.size)
        valid = valid_beams(ranges, range_min, range_max)
        kept = ranges[valid]
        return kept * cos[valid], kept * sin[valid]
