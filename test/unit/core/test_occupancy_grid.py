"""core/occupancy_grid.py against closed-form references computed cell by cell here.

The reference for the misses tests each cell centre on its own: its angle from the laser
picks the wedge between two neighbouring beams, and the cell is crossed when it lies on
the laser's side of the chord joining the two beams' reaches (one cell short of each end
point; a beam without a return reaches clear_range; a beam without a reading, the laser).
"""
import math

import numpy as np
import pytest

from lab3_0036465831.core import occupancy_grid as og
from lab3_0036465831.core.occupancy_grid import OccupancyGridMap

RES = 0.1


def pose_of(x, y, yaw):
    return (x, y, 0.0, 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def mirrored_pose(x, y, yaw):
    """A laser mounted upside down (roll pi) heading ``yaw``: it sees the plane mirrored."""
    # q = q_yaw * q_roll(pi)
    half = yaw / 2.0
    return (x, y, 0.0, math.cos(half), math.sin(half), 0.0, 0.0)


def reference_misses(info, origin, yaw, angles, reach, mirror=False):
    """Cell-by-cell misses of one scan (its polygon: laser, reaches in beam order)."""
    rows, cols = np.mgrid[0:info.rows, 0:info.cols]
    cx = info.x0 + (cols + 0.5) * info.resolution - origin[0]
    cy = info.y0 + (rows + 0.5) * info.resolution - origin[1]
    # Into the laser's frame.
    lx = math.cos(yaw) * cx + math.sin(yaw) * cy
    ly = -math.sin(yaw) * cx + math.cos(yaw) * cy
    if mirror:
        ly = -ly
    order = np.argsort(angles)
    angles, reach = angles[order], reach[order]
    angle = np.arctan2(ly, lx)
    inside = np.zeros(lx.shape, dtype=bool)
    for index in range(angles.size - 1):
        a0, a1 = angles[index], angles[index + 1]
        wedge = (angle >= a0) & (angle < a1)
        p0 = reach[index] * np.array([math.cos(a0), math.sin(a0)])
        p1 = reach[index + 1] * np.array([math.cos(a1), math.sin(a1)])
        # Laser's side of the chord p0 -> p1 (anticlockwise: left of it).
        cross = (p1[0] - p0[0]) * (ly - p0[1]) - (p1[1] - p0[1]) * (lx - p0[0])
        inside |= wedge & (cross > 0)
    return inside.astype(np.int32)


def hit_cells(info, origin, yaw, angles, ranges):
    x = origin[0] + ranges * np.cos(angles + yaw)
    y = origin[1] + ranges * np.sin(angles + yaw)
    counts = np.zeros((info.rows, info.cols), dtype=np.int32)
    np.add.at(counts, (np.floor((y - info.y0) / info.resolution).astype(int),
                       np.floor((x - info.x0) / info.resolution).astype(int)), 1)
    return counts


def room_ranges(origin, yaw, angles, half=1.9731):
    """Ranges from ``origin`` to the walls of a square room |x|, |y| <= half."""
    directions = angles + yaw
    dx, dy = np.cos(directions), np.sin(directions)
    with np.errstate(divide='ignore'):
        tx = np.where(dx > 0, (half - origin[0]) / dx, (-half - origin[0]) / dx)
        ty = np.where(dy > 0, (half - origin[1]) / dy, (-half - origin[1]) / dy)
    return np.minimum(np.abs(tx), np.abs(ty))


@pytest.mark.parametrize('origin, yaw', [((0.03, -0.02), 0.3), ((0.51, 0.77), -2.4),
                                         ((-1.2137, 0.4121), math.pi)])
def test_misses_and_hits_match_the_cell_by_cell_reference(origin, yaw):
    angles = og.np.linspace(-3 * math.pi / 4, 3 * math.pi / 4, 271)
    ranges = room_ranges(origin, yaw, angles)
    grid = OccupancyGridMap(RES)
    assert grid.add_scan(ranges, angles[0], angles[1] - angles[0], 0.0, 30.0,
                         pose_of(origin[0], origin[1], yaw))
    hits, misses = grid.counts()
    info = grid.info()
    expected = reference_misses(info, origin, yaw, angles, np.maximum(ranges - RES, 0.0))
    # Cells whose centre lies on a polygon edge may go either way: allow a handful.
    assert np.count_nonzero(misses != expected) <= 5 + 0.002 * expected.sum()
    assert expected.sum() > 500
    reference_hits = hit_cells(info, origin, yaw, angles, ranges)
    # End points a rounding error from a cell edge may land either side.
    assert hits.sum() == reference_hits.sum() == ranges.size
    assert np.count_nonzero(hits != reference_hits) <= 4


def test_a_beam_without_a_return_clears_up_to_the_clear_range_and_marks_nothing():
    angles = np.linspace(-0.5, 0.5, 101)
    grid = OccupancyGridMap(RES, clear_range=3.0)
    grid.add_scan(np.full(101, 30.0), -0.5, 0.01, 0.1, 30.0, pose_of(0, 0, 0))
    hits, misses = grid.counts()
    info = grid.info()
    assert hits.sum() == 0
    expected = reference_misses(info, (0, 0), 0.0, angles, np.full(101, 3.0))
    assert np.count_nonzero(misses != expected) <= 5 + 0.002 * expected.sum()
    # +inf is no return too (REP 117); the reach is min(clear_range, range_max).
    other = OccupancyGridMap(RES, clear_range=3.0)
    other.add_scan(np.full(101, np.inf), -0.5, 0.01, 0.1, 30.0, pose_of(0, 0, 0))
    np.testing.assert_array_equal(other.counts()[1], misses)
    short = OccupancyGridMap(RES, clear_range=10.0)
    short.add_scan(np.full(101, 2.0), -0.5, 0.01, 0.1, 2.0, pose_of(0, 0, 0))
    reference = reference_misses(short.info(), (0, 0), 0.0, angles, np.full(101, 2.0))
    assert np.count_nonzero(short.counts()[1] != reference) <= 5 + 0.002 * reference.sum()


def test_beams_without_a_reading_say_nothing():
    angles = np.linspace(-1.0, 1.0, 201)
    ranges = np.full(201, 2.0)
    ranges[100:150] = np.nan   # a wide gap: not crossed
    ranges[20:50] = -1.0
    ranges[60:70] = -np.inf
    ranges[170:190] = 0.05     # below range_min
    ranges[50:60] = 0.0        # no return, as the FER bag writes it: crossed to clear_range
    grid = OccupancyGridMap(RES, clear_range=3.0)
    grid.add_scan(ranges, -1.0, 0.01, 0.1, 30.0, pose_of(0, 0, 0))
    hits, misses = grid.counts()
    info = grid.info()
    reach = np.select([ranges == 2.0, ranges == 0.0], [2.0 - RES, 3.0], 0.0)
    expected = reference_misses(info, (0, 0), 0.0, angles, reach)
    assert np.count_nonzero(misses != expected) <= 5 + 0.002 * expected.sum()
    assert hits.sum() == np.count_nonzero(ranges == 2.0)


def test_a_short_gap_is_bridged_at_the_nearer_neighbour():
    increment = math.radians(0.5)
    ranges = np.full(101, 3.0)
    ranges[49] = 2.0
    ranges[50:52] = 0.0            # two beams: 1 degree, narrower than MAX_BRIDGED_GAP
    grid = OccupancyGridMap(RES)
    grid.add_scan(ranges, -50 * increment, increment, 0.1, 30.0, pose_of(0, 0, 0))
    angles = -50 * increment + np.arange(101) * increment
    reach = np.where(ranges > 0, ranges - RES, 2.0 - RES)
    expected = reference_misses(grid.info(), (0, 0), 0.0, angles, reach)
    assert np.count_nonzero(grid.counts()[1] != expected) <= 5 + 0.002 * expected.sum()


def test_the_order_and_batching_of_scans_do_not_change_the_map():
    rng = np.random.default_rng(4)
    scans = []
    for _ in range(40):
        origin = rng.uniform(-5, 5, 2)
        yaw = rng.uniform(-math.pi, math.pi)
        ranges = rng.uniform(0.0, 12.0, 361)
        ranges[rng.integers(0, 361, 30)] = np.nan
        ranges[rng.integers(0, 361, 30)] = 30.0
        scans.append((ranges, pose_of(origin[0], origin[1], yaw)))
    increment = math.radians(0.75)

    def build(order, flush_each):
        grid = OccupancyGridMap(0.05)
        for index in order:
            grid.add_scan(scans[index][0], -math.pi * 3 / 4, increment, 0.02, 30.0,
                          scans[index][1])
            if flush_each:
                grid.flush()
        return grid

    def on_lattice(grid):
        """{(global row, global col): (hits, misses)} of the cells with any count."""
        hits, misses = grid.counts()
        info = grid.info()
        rows, cols = np.nonzero((hits > 0) | (misses != 0))
        row0 = int(round(info.y0 / info.resolution))
        col0 = int(round(info.x0 / info.resolution))
        return {(row0 + row, col0 + col): (hits[row, col], misses[row, col])
                for row, col in zip(rows.tolist(), cols.tolist())}

    reference = on_lattice(build(range(40), False))
    assert len(reference) > 10000
    assert on_lattice(build(range(40), True)) == reference
    assert on_lattice(build(range(39, -1, -1), True)) == reference


def test_a_reversed_scan_and_a_mirrored_mount_give_the_same_map():
    angles = np.linspace(-2.0, 2.0, 401)
    origin = (0.3, -0.2)
    yaw = 0.7
    ranges = room_ranges(origin, yaw, angles)
    forward = OccupancyGridMap(RES)
    forward.add_scan(ranges, -2.0, 0.01, 0.0, 30.0, pose_of(*origin, yaw))
    backward = OccupancyGridMap(RES)
    backward.add_scan(ranges[::-1], 2.0, -0.01, 0.0, 30.0, pose_of(*origin, yaw))
    # Upside down, beam angle a looks along -a: the same world rays as the forward scan.
    mirrored = OccupancyGridMap(RES)
    mirrored.add_scan(ranges[::-1], -2.0, 0.01, 0.0, 30.0, mirrored_pose(*origin, yaw))
    reference = forward.counts()
    for grid in (backward, mirrored):
        assert grid.info() == forward.info()
        hits, misses = grid.counts()
        # End points a rounding error from a cell edge may land either side.
        assert hits.sum() == reference[0].sum()
        assert np.count_nonzero(hits != reference[0]) <= 4
        assert np.count_nonzero(misses != reference[1]) <= 0.002 * reference[1].sum()


def test_occupancy_values_follow_the_log_odds_of_the_counts():
    grid = OccupancyGridMap(RES)
    for _ in range(3):
        grid.add_scan([1.0], 0.0, 0.1, 0.0, 30.0, pose_of(0.05, 0.05, 0.0))
    values = grid.occupancy()
    hits, misses = grid.counts()
    log_odds = np.clip(hits * og._logit(og.HIT_PROBABILITY)
                       + misses * og._logit(og.MISS_PROBABILITY),
                       og.LOG_ODDS_MIN, og.LOG_ODDS_MAX)
    probability = 1.0 - 1.0 / (1.0 + np.exp(log_odds))
    known = (hits > 0) | (misses > 0)
    np.testing.assert_array_equal(values[known], np.rint(100 * probability[known]))
    assert (values[~known] == -1).all()
    assert values.dtype == np.int8
    hit_row, hit_col = og.cells_of(grid.info(), np.array([[1.05, 0.05]]))
    # Three hits, no miss (a one-beam scan crosses no area): odds (0.7 / 0.3) ** 3.
    assert values[hit_row[0], hit_col[0]] == round(100 * (1 - 1 / (1 + (0.7 / 0.3) ** 3)))
    occupied, free = og.classify(values)
    assert occupied[hit_row[0], hit_col[0]] and occupied.sum() == 1 and not free.any()


def test_scans_that_cannot_be_placed_are_refused_or_rejected():
    grid = OccupancyGridMap(RES, max_cells=200_000)
    assert not grid.add_scan([], 0.0, 0.1, 0.0, 30.0, pose_of(0, 0, 0))
    assert not grid.add_scan([1.0], float('nan'), 0.1, 0.0, 30.0, pose_of(0, 0, 0))
    assert not grid.add_scan([1.0], 0.0, 0.0, 0.0, 30.0, pose_of(0, 0, 0))
    assert not grid.add_scan([1.0], 0.0, 0.1, 0.0, 30.0, (float('nan'),) + (0.0,) * 6)
    assert grid.add_scan([1.0, 1.0], 0.0, 0.1, 0.0, 30.0, pose_of(0, 0, 0))
    assert grid.add_scan([1.0, 1.0], 0.0, 0.1, 0.0, 30.0, pose_of(1e6, 0, 0))
    grid.flush()
    assert grid.scans == 1 and grid.rejected == 1
    assert grid.info().rows * grid.info().cols <= 200_000


def test_crop_to_known_keeps_the_known_cells_and_their_place():
    grid = OccupancyGridMap(RES)
    grid.add_scan(np.full(91, 2.0), 0.0, math.radians(1), 0.0, 30.0, pose_of(3.0, 4.0, 0.0))
    values, info = grid.occupancy(), grid.info()
    cropped, cropped_info = og.crop_to_known(values, info, border=1)
    assert cropped_info.rows < info.rows and cropped_info.cols < info.cols
    np.testing.assert_allclose(np.sort(og.cell_centres(info, values >= 0), axis=0),
                               np.sort(og.cell_centres(cropped_info, cropped >= 0), axis=0),
                               atol=1e-9)
    assert np.array_equal(np.sort(values[values >= 0]), np.sort(cropped[cropped >= 0]))
    assert (cropped[0] == -1).all() and (cropped[:, 0] == -1).all()


def test_optional_resolution():
    assert og.optional_resolution(0.05) == 0.05
    assert og.optional_resolution('0.1') == 0.1
    for off in (0, 0.0, -1, 'x', None, float('nan'), float('inf')):
        assert og.optional_resolution(off) is None
    with pytest.raises(ValueError):
        OccupancyGridMap(0.0)
