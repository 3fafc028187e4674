"""The screenshots are RViz frames with a map in them; the frame checks themselves can fail."""
import os

import numpy as np
import pytest

from lab3_0036465831.reporting import rviz_image
from lab3_testing.paths import REPO as TOP
from lab3_testing.script_constants import script_constant

PANEL = (239, 239, 239)
GRID = (110, 110, 112)


def rviz_like_frame(width=1200, height=800):
    """Return a frame laid out as RViz's: light panels, a dark 3D view with a grey grid."""
    frame = np.full((height, width, 3), PANEL, np.uint8)
    frame[40:760, 300:1190] = rviz_image.BACKGROUND
    frame[65:760:50, 300:1190] = GRID
    frame[40:760, 325:1190:50] = GRID
    return frame


def draw_map(frame, rng):
    """Scatter green map points along walls and draw an orange trajectory line."""
    for x in range(350, 1150, 120):                         # vertical walls
        ys = rng.integers(60, 740, 3000)
        frame[ys, x + rng.integers(0, 2, ys.size)] = (0, 204, 76)
    for y in range(80, 740, 110):                           # horizontal walls
        xs = rng.integers(320, 1180, 4000)
        frame[y + rng.integers(0, 2, xs.size), xs] = (0, 204, 76)
    frame[400:404, 350:1100] = (255, 102, 0)                # trajectory
    frame[150:400, 700:704] = (255, 102, 0)
    return frame


def test_finds_the_view_in_an_rviz_layout():
    left, top, width, height = rviz_image.frame_stats(rviz_like_frame())['view']
    assert (left, top, width, height) == (300, 40, 890, 720)


def test_a_frame_with_map_points_and_a_trajectory_passes():
    frame = draw_map(rviz_like_frame(), np.random.default_rng(1))
    assert rviz_image.map_frame_problems(frame) == []
    stats = rviz_image.frame_stats(frame)
    assert 0 in stats['hues'] and 120 in stats['hues']


@pytest.mark.parametrize('make, reason', [
    (lambda: rviz_like_frame(), 'just the grid'),
    (lambda: np.full((800, 1200, 3), PANEL, np.uint8), 'no RViz 3D view'),
    (lambda: np.zeros((800, 1200, 3), np.uint8), 'no RViz 3D view'),
    (lambda: np.full((800, 1200, 3), rviz_image.BACKGROUND, np.uint8), 'just the grid'),
])
def test_blank_or_grid_only_frames_fail(make, reason):
    problems = rviz_image.map_frame_problems(make())
    assert problems and any(reason in p for p in problems)


def test_a_map_without_a_trajectory_fails():
    frame = rviz_like_frame()
    rng = np.random.default_rng(2)
    ys, xs = rng.integers(60, 740, 40000), rng.integers(320, 1180, 40000)
    frame[ys, xs] = (0, 204, 76)
    problems = rviz_image.map_frame_problems(frame)
    assert any('marker colour' in p for p in problems)


def test_a_view_painted_over_fails():
    frame = rviz_like_frame()
    frame[60:740, 320:1180] = (0, 204, 76)
    frame[400:404, 350:1100] = (255, 102, 0)
    assert any('not a map' in p for p in rviz_image.map_frame_problems(frame))


def test_colour_share_counts_a_marker_colour_only():
    frame = draw_map(rviz_like_frame(), np.random.default_rng(3))
    green = rviz_image.colour_share(frame, (0.0, 0.8, 0.3))
    orange = rviz_image.colour_share(frame, (1.0, 0.4, 0.0))
    view = 890 * 720
    assert orange == pytest.approx((4 * 750 + 250 * 4 - 16) / view, rel=0.02)
    assert 0.01 < green < 0.06
    assert rviz_image.colour_share(frame, (1.0, 0.0, 1.0)) == 0.0
    assert rviz_image.colour_share(rviz_like_frame(), (0.0, 0.8, 0.3)) == 0.0


@pytest.mark.parametrize('name', ['map_fer.png', 'map_stage.png'])
def test_committed_screenshots_show_the_map_points_and_the_trajectory(name):
    rgb = rviz_image.load_png(os.path.join(TOP, 'media', name))
    points = rviz_image.colour_share(
        rgb, script_constant('laserscan_to_points.py', 'POINT_COLOR'))
    trajectory = rviz_image.colour_share(
        rgb, script_constant('trajectory_visualization.py', 'LINE_COLOR_RGB'))
    # The accumulated map: walls drawn in the points marker's colour over a good share of
    # the view; the trajectory line in its own colour.
    assert points > 0.002, 'map points cover %.3f%% of the view' % (100 * points)
    assert trajectory > 0.002, 'the trajectory covers %.3f%% of the view' % (100 * trajectory)


@pytest.mark.parametrize('name', ['map_fer.png', 'map_stage.png'])
def test_committed_screenshots_are_rviz_frames_with_a_map(name):
    path = os.path.join(TOP, 'media', name)
    assert os.path.isfile(path), '%s is missing: make screenshots writes it' % path
    rgb = rviz_image.load_png(path)
    assert rviz_image.map_frame_problems(rgb) == []
    stats = rviz_image.frame_stats(rgb)
    # An RViz frame: the light panels around a dark view, many shades (not a drawing).
    assert 0.3 < stats['view_share'] < 0.95
    assert stats['distinct_levels'] > 50
    assert stats['marker_share'] >= rviz_image.MIN_MARKER_SHARE
