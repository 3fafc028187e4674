"""The screenshots are RViz frames with a map in them; the tool's own checks can fail."""
import os
import sys

import numpy as np
import pytest

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))
sys.path.insert(0, os.path.join(TOP, 'tools'))

import screenshot  # noqa: E402
from script_constants import script_constant  # noqa: E402

PANEL = (239, 239, 239)
GRID = (110, 110, 112)


def rviz_like_frame(width=1200, height=800):
    """Return a frame laid out as RViz's: light panels, a dark 3D view with a grey grid."""
    frame = np.full((height, width, 3), PANEL, np.uint8)
    frame[40:760, 300:1190] = screenshot.BACKGROUND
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
    left, top, width, height = screenshot.frame_stats(rviz_like_frame())['view']
    assert (left, top, width, height) == (300, 40, 890, 720)


def test_a_frame_with_map_points_and_a_trajectory_passes():
    frame = draw_map(rviz_like_frame(), np.random.default_rng(1))
    assert screenshot.map_frame_problems(frame) == []
    stats = screenshot.frame_stats(frame)
    assert 0 in stats['hues'] and 120 in stats['hues']


@pytest.mark.parametrize('make, reason', [
    (lambda: rviz_like_frame(), 'just the grid'),
    (lambda: np.full((800, 1200, 3), PANEL, np.uint8), 'no RViz 3D view'),
    (lambda: np.zeros((800, 1200, 3), np.uint8), 'no RViz 3D view'),
    (lambda: np.full((800, 1200, 3), screenshot.BACKGROUND, np.uint8), 'just the grid'),
])
def test_blank_or_grid_only_frames_fail(make, reason):
    problems = screenshot.map_frame_problems(make())
    assert problems and any(reason in p for p in problems)


def test_a_map_without_a_trajectory_fails():
    frame = rviz_like_frame()
    rng = np.random.default_rng(2)
    ys, xs = rng.integers(60, 740, 40000), rng.integers(320, 1180, 40000)
    frame[ys, xs] = (0, 204, 76)
    problems = screenshot.map_frame_problems(frame)
    assert any('marker colour' in p for p in problems)


def test_a_view_painted_over_fails():
    frame = rviz_like_frame()
    frame[60:740, 320:1180] = (0, 204, 76)
    frame[400:404, 350:1100] = (255, 102, 0)
    assert any('not a map' in p for p in screenshot.map_frame_problems(frame))


def test_marker_points_decodes_a_serialised_marker():
    from io import BytesIO

    from geometry_msgs.msg import Point
    from visualization_msgs.msg import Marker
    marker = Marker(type=Marker.POINTS, ns='points', text='', mesh_resource='')
    marker.header.frame_id = 'map'
    marker.points = [Point(x=i * 0.5, y=-i, z=0.25) for i in range(7)]
    buff = BytesIO()
    marker.serialize(buff)
    points = screenshot.marker_points(buff.getvalue())
    assert points.shape == (7, 3)
    assert points[:, 0] == pytest.approx([i * 0.5 for i in range(7)])
    assert points[:, 1] == pytest.approx([-i for i in range(7)])
    assert points[:, 2] == pytest.approx([0.25] * 7)


def test_colour_share_counts_a_marker_colour_only():
    frame = draw_map(rviz_like_frame(), np.random.default_rng(3))
    green = screenshot.colour_share(frame, (0.0, 0.8, 0.3))
    orange = screenshot.colour_share(frame, (1.0, 0.4, 0.0))
    view = 890 * 720
    assert orange == pytest.approx((4 * 750 + 250 * 4 - 16) / view, rel=0.02)
    assert 0.01 < green < 0.06
    assert screenshot.colour_share(frame, (1.0, 0.0, 1.0)) == 0.0
    assert screenshot.colour_share(rviz_like_frame(), (0.0, 0.8, 0.3)) == 0.0


@pytest.mark.parametrize('name', ['map_fer.png', 'map_stage.png'])
def test_committed_screenshots_show_the_map_points_and_the_trajectory(name):
    rgb = screenshot.load_png(os.path.join(TOP, 'media', name))
    points = screenshot.colour_share(
        rgb, script_constant('laserscan_to_points.py', 'POINT_COLOR'))
    trajectory = screenshot.colour_share(
        rgb, script_constant('trajectory_visualization.py', 'LINE_COLOR_RGB'))
    # The accumulated map: walls drawn in the points marker's colour over a good share of
    # the view; the trajectory line in its own colour.
    assert points > 0.002, 'map points cover %.3f%% of the view' % (100 * points)
    assert trajectory > 0.002, 'the trajectory covers %.3f%% of the view' % (100 * trajectory)


@pytest.mark.parametrize('name', ['map_fer.png', 'map_stage.png'])
def test_committed_screenshots_are_rviz_frames_with_a_map(name):
    path = os.path.join(TOP, 'media', name)
    assert os.path.isfile(path), '%s is missing: make screenshots writes it' % path
    rgb = screenshot.load_png(path)
    assert screenshot.map_frame_problems(rgb) == []
    stats = screenshot.frame_stats(rgb)
    # An RViz frame: the light panels around a dark view, many shades (not a drawing).
    assert 0.3 < stats['view_share'] < 0.95
    assert stats['distinct_levels'] > 50
    assert stats['marker_share'] >= screenshot.MIN_MARKER_SHARE


def test_stage_map_accuracy_against_the_world_bitmap():
    world = os.path.join(TOP, 'worlds', 'simple_rps.world')
    ys = np.linspace(-3.0, 3.0, 50)
    # The floor plan's boundary (size 10 x 8 m at the origin), seen from odom, whose
    # origin is the robot's start pose (-3.5, -1.0).
    on_boundary = np.stack([np.full(50, -4.99 + 3.5), ys + 1.0, np.zeros(50)], axis=1)
    outside = on_boundary + [-3.0, 0.0, 0.0]
    assert screenshot._share_on_stage_walls(world, on_boundary) == 1.0
    assert screenshot._share_on_stage_walls(world, outside) == 0.0
    assert screenshot._share_on_stage_walls(world, np.zeros((0, 3))) is None
