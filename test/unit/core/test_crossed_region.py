"""core/crossed_region.py: beam reaches, and polygon coverage counted by row crossings.

References are worked out cell by cell here: a cell is covered when its centre lies inside.
"""
import math

import numpy as np
import pytest

from lab3_0036465831.core.crossed_region import beam_reach, row_crossings


def _coverage(polygons, anticlockwise, col0=0, row0=0, cols=8, rows=6):
    xs = np.array([[x for x, _ in polygon] for polygon in polygons], dtype=float)
    ys = np.array([[y for _, y in polygon] for polygon in polygons], dtype=float)
    steps = row_crossings(xs, ys, np.array(anticlockwise), col0, row0, cols + 1, rows)
    return np.cumsum(steps, axis=1)[:, :cols].astype(int)


def _reference(boxes, col0=0, row0=0, cols=8, rows=6):
    """Count, per cell, the boxes (x0, y0, x1, y1) holding its centre."""
    counts = np.zeros((rows, cols), dtype=int)
    for row in range(rows):
        for col in range(cols):
            x, y = col0 + col + 0.5, row0 + row + 0.5
            counts[row, col] = sum(x0 < x < x1 and y0 < y < y1 for x0, y0, x1, y1 in boxes)
    return counts


BOX = [(1.2, 0.7), (4.9, 0.7), (4.9, 3.2), (1.2, 3.2), (1.2, 0.7)]


@pytest.mark.parametrize('clockwise', [False, True])
def test_a_box_covers_the_cells_whose_centres_it_holds(clockwise):
    polygon = BOX[::-1] if clockwise else BOX
    assert np.array_equal(_coverage([polygon], [not clockwise]),
                          _reference([(1.2, 0.7, 4.9, 3.2)]))


def test_overlapping_polygons_add_up_in_a_window_off_the_origin():
    other = [(x + 2.0, y + 1.0) for x, y in BOX]
    got = _coverage([BOX, other], [True, True], col0=1, row0=0, cols=7, rows=5)
    assert np.array_equal(got, _reference([(1.2, 0.7, 4.9, 3.2), (3.2, 1.7, 6.9, 4.2)],
                                          col0=1, row0=0, cols=7, rows=5))
    assert got.max() == 2


def test_beam_reach_stops_short_of_hits_clears_no_returns_and_bridges_short_gaps():
    increment = math.radians(1.0)
    ranges = np.array([[2.0, 2.0, math.nan, 3.0, 0.0, math.inf, 10.0, 1.0,
                        math.nan, math.nan, math.nan, 1.0, -1.0]])
    hit, reach = beam_reach(ranges, 0.1, 10.0, increment, 0.05, 4.0)
    assert hit.tolist() == [[True, True, False, True, False, False, False, True,
                             False, False, False, True, False]]
    # Hits: one cell short. No return (0, +inf, range_max): clear_range. A one-beam gap
    # is bridged at the nearer neighbour; a 3-beam gap (3 degrees) and the last beam
    # (no neighbour after it) cross nothing.
    assert reach[0].tolist() == pytest.approx(
        [1.95, 1.95, 1.95, 2.95, 4.0, 4.0, 4.0, 0.95, 0.0, 0.0, 0.0, 0.95, 0.0])


def test_clear_range_is_held_to_range_max():
    _, reach = beam_reach(np.array([[math.inf]]), 0.1, 2.5, 0.01, 0.05, 4.0)
    assert reach[0, 0] == 2.5
