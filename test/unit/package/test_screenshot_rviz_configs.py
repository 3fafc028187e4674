"""The RViz configurations show what the assignment asks, framed on the whole map."""
import colorsys
import math
import os

import pytest
import yaml

from lab3_0036465831.reporting import rviz_image
from lab3_0036465831.standins.fer.floorplan import ground_floor
from lab3_0036465831.standins.stage.world import load_world
from lab3_testing.paths import REPO as TOP
from lab3_testing.script_constants import script_constant

CONFIGS = {
    # config: (fixed frame, scan topic, TF frames shown, screenshot)
    'lab3.rviz': ('map', '/scan_front', {'map', 'base_link'}, 'map_fer.png'),
    'lab3_stage.rviz': ('odom', '/base_scan', {'odom', 'base_link'}, 'map_stage.png'),
}


def load(name):
    with open(os.path.join(TOP, 'rviz', name)) as f:
        return yaml.safe_load(f)


def displays(config, cls):
    return [d for d in config['Visualization Manager']['Displays'] if d['Class'] == cls]


@pytest.mark.parametrize('name', sorted(CONFIGS))
def test_fixed_frame_view_and_displays(name):
    fixed, scan_topic, frames, _ = CONFIGS[name]
    config = load(name)
    manager = config['Visualization Manager']
    assert manager['Global Options']['Fixed Frame'] == fixed
    assert manager['Views']['Current']['Class'] == 'rviz/TopDownOrtho'
    # Every display is on but the occupancy grid (beyond the assignment, off by default).
    assert all(d['Enabled'] for d in manager['Displays'] if d['Class'] != 'rviz/Map')
    (grid,) = displays(config, 'rviz/Map')
    assert grid['Topic'] == '/map' and grid['Enabled'] is False and grid['Value'] is False

    (tf_display,) = displays(config, 'rviz/TF')
    shown = {f for f, v in tf_display['Frames'].items()
             if isinstance(v, dict) and v['Value']}
    assert shown == frames
    assert tf_display['Frames']['All Enabled'] is False

    markers = {d['Marker Topic']: d for d in displays(config, 'rviz/Marker')}
    assert set(markers) == {'robot_positions', 'points'}
    assert markers['robot_positions']['Name'] == 'Robot trajectory positions'

    (scan,) = displays(config, 'rviz/LaserScan')
    assert scan['Topic'] == scan_topic
    assert scan['Style'] == 'Points'
    assert scan['Color Transformer'] == 'FlatColor'


def hue(rgb):
    return colorsys.rgb_to_hsv(*rgb[:3])[0] * 360.0


@pytest.mark.parametrize('name', sorted(CONFIGS))
def test_scan_colour_tells_apart_from_the_markers(name):
    (scan,) = displays(load(name), 'rviz/LaserScan')
    scan_rgb = [c / 255.0 for c in map(int, scan['Color'].split(';'))]
    marker_colours = [script_constant('laserscan_to_points.py', 'POINT_COLOR'),
                      script_constant('trajectory_visualization.py', 'LINE_COLOR_RGB')]
    for colour in marker_colours:
        distance = abs(hue(scan_rgb) - hue(colour)) % 360.0
        assert min(distance, 360.0 - distance) > 60.0, (scan_rgb, colour)
    distance = abs(hue(marker_colours[0]) - hue(marker_colours[1])) % 360.0
    assert min(distance, 360.0 - distance) > 60.0


def fer_extent():
    x_min, y_min, x_max, y_max = ground_floor().bounds()
    return [(x_min, y_min), (x_max, y_max)]


def stage_extent():
    """Return the corners of the world's models in the odom frame (Stage's world frame)."""
    world = load_world(os.path.join(TOP, 'worlds', 'simple_rps.world'))
    origin = world.robot.odom_origin
    corners = []
    for model in world.obstacles:
        c, s = math.cos(model.pose.yaw), math.sin(model.pose.yaw)
        for dx in (-0.5, 0.5):
            for dy in (-0.5, 0.5):
                x = model.pose.x + c * dx * model.size[0] - s * dy * model.size[1]
                y = model.pose.y + s * dx * model.size[0] + c * dy * model.size[1]
                c0, s0 = math.cos(origin.yaw), math.sin(origin.yaw)
                corners.append((c0 * (x - origin.x) + s0 * (y - origin.y),
                                -s0 * (x - origin.x) + c0 * (y - origin.y)))
    return corners


@pytest.mark.parametrize('name, extent', [('lab3.rviz', fer_extent),
                                          ('lab3_stage.rviz', stage_extent)])
def test_the_view_frames_the_whole_map(name, extent):
    view = load(name)['Visualization Manager']['Views']['Current']
    # The 3D view's size in pixels, as measured on the committed screenshot.
    png = os.path.join(TOP, 'media', CONFIGS[name][3])
    _, _, width, height = rviz_image.frame_stats(rviz_image.load_png(png))['view']
    half_w = width / 2.0 / view['Scale']
    half_h = height / 2.0 / view['Scale']
    corners = extent()
    xs = [x for x, _ in corners]
    ys = [y for _, y in corners]
    assert view['X'] - half_w <= min(xs) and max(xs) <= view['X'] + half_w, (xs, view)
    assert view['Y'] - half_h <= min(ys) and max(ys) <= view['Y'] + half_h, (ys, view)
    # ... and is not zoomed out so far that the map is a speck: it fills half the view.
    assert (max(xs) - min(xs)) > half_w or (max(ys) - min(ys)) > half_h
