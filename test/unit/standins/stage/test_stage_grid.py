"""Tests of Stage's raster (grid.py) and ray walk (raytrace.py) against Stage's own loops.

The reference is test/lab3_testing/stage_scalar.py: Stage 4.3's C++ loops written out one
cell at a time.
"""
import math
import os

import numpy as np
import pytest

from lab3_0036465831.geometry import Pose2D
from lab3_0036465831.standins.stage.grid import (REGION_BITS, OccupancyGrid, body_polygons,
                                                 line_cells, polygon_cells, trace_outlines)
from lab3_0036465831.standins.stage.raytrace import Tracer, beam_angles
from lab3_0036465831.standins.stage.world import load_world
from lab3_testing import stage_scalar
from lab3_testing import stage_world as stage_testworld
from lab3_testing.paths import REAL_DATA

WILLOW = os.path.join(REAL_DATA, 'stage_world',
                      'willow-erratic.world')


def test_line_cells_are_stages_walk():
    rng = np.random.default_rng(7)
    ends = rng.integers(-40, 40, size=(300, 4))
    ends[:20, 2] = ends[:20, 0]       # vertical, horizontal and degenerate lines
    ends[20:40, 3] = ends[20:40, 1]
    ends[40:45, 2:] = ends[40:45, :2]
    cx, cy = line_cells(ends[:, 0], ends[:, 1], ends[:, 2], ends[:, 3])
    expected = [cell for x0, y0, x1, y1 in ends.tolist()
                for cell in stage_scalar.line_cells(x0, y0, x1, y1)]
    assert sorted(zip(cx.tolist(), cy.tolist())) == sorted(expected)
    assert len(expected) == int(np.abs(ends[:, 2:] - ends[:, :2]).sum())


def test_outlines_of_a_bitmap_are_its_pixel_borders():
    solid = np.zeros((6, 7), dtype=bool)
    solid[1:3, 1:5] = True     # a bar
    solid[4, 5] = True         # a pixel touching nothing
    solid[3, 0] = solid[4, 1] = True   # two pixels touching at a corner
    polygons = trace_outlines(solid)
    edges = set()
    for polygon in polygons:
        corners = [tuple(p) for p in polygon.tolist()]
        for (xa, ya), (xb, yb) in zip(corners, corners[1:] + corners[:1]):
            assert xa == xb or ya == yb   # sides follow the pixel grid
            steps = int(abs(xb - xa) + abs(yb - ya))
            for k in range(steps):
                t0, t1 = k / steps, (k + 1) / steps
                edges.add((xa + (xb - xa) * t0, ya + (yb - ya) * t0,
                           xa + (xb - xa) * t1, ya + (yb - ya) * t1))
    # Every side between a solid pixel and a free one (y = minus the row), once, directed.
    padded = np.pad(solid, 1)
    expected = set()
    for row, col in zip(*np.nonzero(solid)):
        r, c = row + 1, col + 1
        if not padded[r - 1, c]:
            expected.add((col, -row, col + 1, -row))
        if not padded[r, c + 1]:
            expected.add((col + 1, -row, col + 1, -row - 1))
        if not padded[r + 1, c]:
            expected.add((col + 1, -row - 1, col, -row - 1))
        if not padded[r, c - 1]:
            expected.add((col, -row - 1, col, -row))
    assert {tuple(float(v) for v in e) for e in expected} == edges


def test_body_fills_its_size_and_boundary_is_a_thin_strip():
    solid = np.zeros((4, 8), dtype=bool)
    solid[1, 2:6] = True
    plain = body_polygons((4.0, 2.0), solid)
    points = np.concatenate(plain)
    # The bounding box of the solid pixels (1 x 4) is stretched to the size.
    assert points.min(axis=0).tolist() == [-2.0, -1.0]
    assert points.max(axis=0).tolist() == [2.0, 1.0]
    boxed = body_polygons((4.0, 2.0), solid, boundary=True)
    strips = boxed[len(plain):]
    assert len(strips) == 4
    widths = sorted(min(np.ptp(s[:, 0]), np.ptp(s[:, 1])) for s in strips)
    assert widths == pytest.approx([0.01] * 4)


def test_an_obstacle_is_its_outline_not_filled(tmp_path):
    grid = OccupancyGrid(load_world(stage_testworld.write_test_world(str(tmp_path))))
    # The box (1.0..1.5, -0.5..-0.2): its sides are cells, its inside is not.
    row, col = grid.cell_of(np.array([1.0, 1.25, 1.25]), np.array([-0.35, -0.35, -0.5]))
    assert grid.laser[row, col].tolist() == [True, False, True]
    assert grid.x0_cell % 32 == 0 and grid.y0_cell % 32 == 0


def test_polygon_cells_close_the_polygon():
    square = [np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]])]
    cx, cy = polygon_cells(Pose2D(0.0, 0.0, 0.0), square, 50.0)
    assert sorted(set(zip(cx.tolist(), cy.tolist()))) == sorted(
        {(x, 0) for x in range(6)} | {(5, y) for y in range(6)}
        | {(x, 5) for x in range(6)} | {(0, y) for y in range(6)})


def test_beam_angles_round_like_stage():
    rng = np.random.default_rng(3)
    for _ in range(300):
        fov = math.radians(rng.uniform(10.0, 360.0))
        count = int(rng.integers(2, 1200))
        first = rng.uniform(-math.pi, math.pi) - fov / 2.0
        increment = fov / (count - 1)
        assert np.array_equal(beam_angles(first, increment, count),
                              stage_scalar.beam_angles(first, increment, count))


def _compare_with_stage(world, origins, count=181, reach=None):
    grid = OccupancyGrid(world)
    tracer = Tracer(grid)
    reach = reach or world.robot.laser.range_max
    offset_x, offset_y = grid.x0_cell >> REGION_BITS, grid.y0_cell >> REGION_BITS

    def populated(rx, ry):
        inside = 0 <= ry - offset_y < grid.regions.shape[0] \
            and 0 <= rx - offset_x < grid.regions.shape[1]
        return inside and bool(grid.regions[ry - offset_y, rx - offset_x])

    def blocked(cx, cy):
        return bool(grid.lookup(grid.laser, np.array([cx]), np.array([cy]))[0])

    for x, y in origins:
        angles = np.linspace(-math.pi, math.pi, count, endpoint=False) + 0.01
        ranges, intensities = tracer.trace(grid.regions, x, y, angles, reach)
        for angle, got, intensity in zip(angles, ranges, intensities):
            expected, cell = stage_scalar.raytrace(blocked, populated, grid.cells_per_metre,
                                                   x, y, angle, reach)
            assert got == expected, (x, y, angle)
            assert intensity == (0.0 if cell is None else 1.0)


def test_raytrace_is_stages_walk_in_the_test_room(tmp_path):
    # The room is centred on the origin: beams cross the axes, where Stage truncates.
    world = load_world(stage_testworld.write_test_world(str(tmp_path)))
    _compare_with_stage(world, [(-1.0, 0.3), (0.01, -0.01), (-0.01, 1.3), (2.5, -1.7)])


def test_raytrace_is_stages_walk_with_no_returns(tmp_path):
    world = load_world(stage_testworld.write_test_world(str(tmp_path), range_max=2.5))
    _compare_with_stage(world, [(-1.0, 0.3), (0.7, 0.2)], reach=2.5)


@pytest.mark.skipif(not os.path.isfile(WILLOW), reason='real data folder absent')
def test_raytrace_is_stages_walk_in_willow():
    # A big world with empty regions to jump over, far from the origin.
    world = load_world(WILLOW)
    _compare_with_stage(world, [(-11.277 + 0.05, 23.266), (-20.0, 30.0)], count=91)
