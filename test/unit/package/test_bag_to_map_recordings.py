"""scripts/bag_to_map.py on the whole FER bag, Stage recordings and real data, against truth.

The map is read back from the PGM and YAML the script wrote (parsed here), and measured
against the walls of the world the recording was made in (or, for the real CARMEN logs,
against the corrected laser path), with scan end points placed by tf2 here.
"""
import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest
import rosbag
import rospy

from lab3_0036465831.core.occupancy_grid import cell_centres
from lab3_0036465831.reporting import grid_quality
from lab3_0036465831.standins.fer import floorplan
from lab3_testing.compiled_ros import module
from lab3_testing.grid_maps import read_map
from lab3_testing.paths import REAL_DATA as REAL
from lab3_testing.paths import REPO

# scripts/ is on the path (conftest.py): these tests drive the script's main.
bag_to_map = module('bag_to_map')


def run(*args):
    """Run main() in this process; return its exit status."""
    return bag_to_map.main([str(arg) for arg in args])


def test_the_whole_fer_bag_maps_onto_its_floor_plan(tmp_path, capsys):
    bag = os.path.join(REPO, 'data', 'fer-bc-ground-floor.bag')
    if not os.path.exists(bag):
        pytest.skip('%s is missing: run `make data` first' % bag)
    prefix = str(tmp_path / 'fer')
    assert run(bag, '-o', prefix) == 0
    assert 'skipped: 1 after the last tf' in capsys.readouterr().out
    values, info = read_map(prefix)
    plan = floorplan.load_floorplan(bag)
    end_points, path = bag_truth(bag, '/scan_front', fixed='map')
    quality = grid_quality.evaluate(values, info,
                                    grid_quality.segment_samples(plan.select(), 0.01),
                                    end_points, path, sample_slack=0.005)
    print(quality)
    # The same measure from the floor plan's own distances, for the occupied cells.
    centres = cell_centres(info, values == 100)
    near = plan.distance_to_walls(centres) <= info.resolution + 0.1
    assert quality.on_walls == pytest.approx(float(np.mean(near)), abs=0.002)
    assert quality.on_walls >= 0.95
    assert quality.walls_found >= 0.90
    assert quality.path_free == 1.0


# ------------------------------------------------------------------------ Stage worlds

def stage_truth(world_path):
    """Return the true walls (world cells' faces) in odom, and the slack.

    odom is Stage's world frame (the world file's coordinates), as stageros publishes it:
    the walls need no moving, wherever the recording began.
    """
    from lab3_0036465831.standins.stage.grid import OccupancyGrid
    from lab3_0036465831.standins.stage.world import load_world
    grid = OccupancyGrid(load_world(world_path))
    samples = grid_quality.cell_samples(grid.laser, grid.x0, grid.y0, grid.resolution)
    return samples, grid.resolution * math.sqrt(0.5)


def bag_truth(bag_path, topic, fixed='odom'):
    """Return the end points and laser positions of a bag, placed with tf2 here.

    (rosbag hands back its own classes of the bag's definitions; tf2 warns that they are
    not geometry_msgs', and reads their values all the same.)
    """
    import warnings
    warnings.filterwarnings('ignore', 'translation should be of type', UserWarning)
    warnings.filterwarnings('ignore', 'rotation should be of type', UserWarning)
    import tf2_py
    core = tf2_py.BufferCore(rospy.Duration(10 ** 6))
    scans = []
    with rosbag.Bag(bag_path) as bag:
        for name, message, _ in bag.read_messages(topics=['/tf', '/tf_static', topic]):
            if name == topic:
                scans.append(message)
                continue
            for transform in message.transforms:
                transform.header.frame_id = transform.header.frame_id.lstrip('/')
                transform.child_frame_id = transform.child_frame_id.lstrip('/')
                if name == '/tf_static':
                    core.set_transform_static(transform, 'test')
                else:
                    core.set_transform(transform, 'test')
    points, path = [], []
    for scan in scans:
        try:
            t = core.lookup_transform_core(fixed, scan.header.frame_id.lstrip('/'),
                                           scan.header.stamp).transform
        except tf2_py.TransformException:
            continue
        yaw = 2 * math.atan2(t.rotation.z, t.rotation.w)
        ranges = np.array(scan.ranges)
        angles = scan.angle_min + np.arange(ranges.size) * scan.angle_increment
        valid = (np.isfinite(ranges) & (ranges > 0) & (ranges >= scan.range_min)
                 & (ranges < scan.range_max))
        points.append(np.column_stack([
            t.translation.x + ranges[valid] * np.cos(angles[valid] + yaw),
            t.translation.y + ranges[valid] * np.sin(angles[valid] + yaw)]))
        path.append((t.translation.x, t.translation.y))
    return np.vstack(points), np.array(path)


def check_stage_bag(bag_path, world_path, tmp_path):
    prefix = str(tmp_path / 'stage')
    assert run(bag_path, '-o', prefix) == 0
    values, info = read_map(prefix)
    walls, slack = stage_truth(world_path)
    end_points, path = bag_truth(bag_path, '/base_scan')
    quality = grid_quality.evaluate(values, info, walls, end_points, path, sample_slack=slack)
    print(bag_path, quality)
    assert quality.on_walls >= 0.95
    assert quality.walls_found >= 0.90
    assert quality.path_free == 1.0


def test_the_committed_stage_recording_maps_onto_its_world(tmp_path, capsys):
    bags = sorted(f for f in os.listdir(os.path.join(REPO, 'bags'))
                  if f.startswith('stage_exploration_') and f.endswith('.bag'))
    assert bags, 'no bags/stage_exploration_*.bag'
    check_stage_bag(os.path.join(REPO, 'bags', bags[-1]),
                    os.path.join(REPO, 'worlds', 'simple_rps.world'), tmp_path)


# --------------------------------------------------------------------------- real data

def real(*parts):
    path = os.path.join(REAL, *parts)
    if not os.path.exists(path):
        pytest.skip('%s is not here (the real recordings are optional)' % path)
    return path


def test_the_real_stageros_recording_maps_onto_willow(tmp_path, capsys):
    check_stage_bag(real('stage_reference', 'willow_scripted.bag'),
                    real('stage_world', 'willow-erratic.world'), tmp_path)


def test_the_real_turtle_bag_is_refused_cleanly(tmp_path, capsys):
    assert run(real('turtle_tf_chase_2014-03-31.bag'), '-o', tmp_path / 'turtle') == 1
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'has no LaserScan topic' in err
    assert os.listdir(str(tmp_path)) == []


@pytest.mark.parametrize('name', ['intel', 'aces'])
def test_the_real_carmen_logs_map_cleanly(tmp_path, capsys, name):
    log = real('%s-corrected.log.gz' % name)
    bag = str(tmp_path / ('%s.bag' % name))
    subprocess.run([sys.executable, os.path.join(REPO, 'tools', 'carmen_to_bag.py'), log, bag],
                   check=True, stdout=subprocess.DEVNULL, timeout=300)
    assert run(bag, '-o', tmp_path / name) == 0
    out = capsys.readouterr().out
    match = re.search(r'(\d+) read, (\d+) used, 0 skipped', out)
    assert match and match.group(1) == match.group(2), out
    values, info = read_map(str(tmp_path / name))
    occupied = np.count_nonzero(values == 100)
    free = np.count_nonzero(values == 0)
    assert occupied > 5000 and free > 5 * occupied
    # The corrected poses are consistent: the laser's path runs through free space.
    _, path = bag_truth(bag, '/scan_front', fixed='map')
    row = np.floor((path[:, 1] - info.y0) / info.resolution).astype(int)
    col = np.floor((path[:, 0] - info.x0) / info.resolution).astype(int)
    assert np.mean(values[row, col] == 0) >= 0.99
