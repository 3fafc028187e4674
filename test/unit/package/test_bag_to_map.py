"""scripts/bag_to_map.py on bags written here, on the stand-ins' ground truth and real data.

The map is read back from the PGM and YAML the script wrote (parsed here), and measured
against the truth the bag was made from: the FER floor plan's walls, the scan end points
and the laser's positions computed here from the simulated poses (not through tf).
"""
import os
import re
import subprocess
from io import BytesIO

import numpy as np
import pytest
import rosbag
import rospy
from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage

from lab3_0036465831.core.occupancy_grid import cell_centres
from lab3_0036465831.reporting import grid_quality
from lab3_0036465831.ros_io import bagio
from lab3_0036465831.standins.fer import floorplan, mission
from lab3_testing.bags import drop_index
from lab3_testing.compiled_ros import module
from lab3_testing.grid_maps import read_map
from lab3_testing.paths import REPO

# scripts/ is on the path (conftest.py): these tests drive the script's main.
bag_to_map = module('bag_to_map')

SCRIPT = os.path.join(REPO, 'scripts', 'bag_to_map.py')

START = mission.START_TIME
# A short stretch of the FER mission: the main corridor, into a south room and round it.
WAYPOINTS = ((3.0, 11.5), (27.5, 11.5), (27.5, 8.0), (29.5, 5.5), (27.5, 3.0), (25.5, 5.5))


def run(*args):
    """Run main() in this process; return (exit status, stdout, stderr)."""
    return bag_to_map.main([str(arg) for arg in args])


@pytest.fixture(scope='module')
def fer_mission(tmp_path_factory):
    """A short FER-like mission bag, with its truth: (bag path, MissionData, plan)."""
    plan = floorplan.ground_floor()
    trajectory = mission.mission(WAYPOINTS, still_start=1.0, still_end=0.5)
    data = mission.simulate(plan, trajectory, seed=7)
    path = str(tmp_path_factory.mktemp('fer') / 'corridor.bag')
    with rosbag.Bag(path, 'w') as bag:
        mission.write_bag(bag, data)
    return path, data, plan, trajectory


def truth_of(data, trajectory):
    """Return the scans' end points and the laser's positions, from the simulation."""
    origins, headings = mission.laser_poses(*trajectory.at(data.scan_times))
    angles = mission.ANGLE_MIN + np.arange(mission.BEAM_COUNT) * mission.ANGLE_INCREMENT
    ranges = data.scan_ranges.astype(np.float64)
    valid = (ranges > 0) & (ranges >= mission.RANGE_MIN) & (ranges < mission.RANGE_MAX)
    directions = headings[:, None] + angles[None, :]
    x = origins[:, 0:1] + ranges * np.cos(directions)
    y = origins[:, 1:2] + ranges * np.sin(directions)
    return np.column_stack([x[valid], y[valid]]), origins


def test_a_fer_like_mission_maps_onto_the_floor_plan(fer_mission, tmp_path, capsys):
    bag, data, plan, trajectory = fer_mission
    prefix = str(tmp_path / 'corridor')
    assert run(bag, '-o', prefix) == 0
    out = capsys.readouterr().out
    assert 'Scans on /scan_front (frame laser): %d read, %d used' % (
        data.scan_times.size, data.scan_times.size) in out
    assert re.search(r'Map in frame map: \d+ x \d+ cells of 0\.050 m', out)
    values, info = read_map(prefix)
    end_points, laser_path = truth_of(data, trajectory)
    quality = grid_quality.evaluate(
        values, info, grid_quality.segment_samples(plan.select(), 0.01), end_points,
        laser_path, sample_slack=0.005)
    print(quality)
    assert quality.occupied_cells > 1000
    assert quality.on_walls >= 0.95
    assert quality.walls_found >= 0.90
    assert quality.path_free == 1.0


def test_the_files_are_map_saver_s(fer_mission, tmp_path, capsys):
    bag = fer_mission[0]
    prefix = str(tmp_path / 'out')
    assert run(bag, '-o', prefix + '.yaml', '--resolution', '0.1') == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[-1] == 'Wrote %s.pgm, %s.yaml, %s.png' % (prefix, prefix, prefix)
    with open(prefix + '.yaml') as stream:
        text = stream.read()
    assert re.fullmatch(r'image: out\.pgm\nresolution: 0\.100000\n'
                        r'origin: \[-?\d+\.\d{6}, -?\d+\.\d{6}, 0\.000000\]\nnegate: 0\n'
                        r'occupied_thresh: 0\.65\nfree_thresh: 0\.196\n\n', text), text
    values, info = read_map(prefix)
    occupied = np.count_nonzero(values == 100)
    assert 'Cells: %d occupied, %d free, %d unknown' % (
        occupied, np.count_nonzero(values == 0), np.count_nonzero(values == -1)) in lines
    from PIL import Image
    picture = np.asarray(Image.open(prefix + '.png').convert('RGB'))
    red = (picture[..., 0] > 200) & (picture[..., 1] < 60) & (picture[..., 2] < 60)
    assert red.sum() > 100
    assert sorted(os.listdir(str(tmp_path))) == ['out.pgm', 'out.png', 'out.yaml']


def tf_bag(path, scans, tf_stamps, tf_class=TFMessage, slash='', frames=('map', 'laser'),
           scan_topic='/scan', extra_topics=()):
    """Write a bag: a laser moving along x in ``frames[0]``, scans of a wall at x = 5."""
    parent, child = frames
    with rosbag.Bag(path, 'w') as bag:
        for stamp in tf_stamps:
            transform = TransformStamped()
            transform.header.stamp = rospy.Time.from_sec(stamp)
            transform.header.frame_id = slash + parent
            transform.child_frame_id = slash + child
            transform.transform.translation.x = 0.1 * (stamp - 100.0)
            transform.transform.rotation.w = 1.0
            bag.write('/tf', tf_class(transforms=[transform]), rospy.Time.from_sec(stamp))
        for stamp in scans:
            for topic in (scan_topic,) + tuple(extra_topics):
                scan = LaserScan()
                scan.header.stamp = rospy.Time.from_sec(stamp)
                scan.header.frame_id = slash + child
                scan.angle_min = -0.5
                scan.angle_increment = 0.01
                scan.angle_max = 0.5
                scan.range_min = 0.1
                scan.range_max = 20.0
                x = 0.1 * (stamp - 100.0)
                angles = -0.5 + 0.01 * np.arange(101)
                ranges = (5.0 - x) / np.cos(angles)
                ranges[::7] = np.nan
                ranges[3::11] = 0.0
                ranges[5::13] = np.inf
                scan.ranges = ranges.tolist()
                bag.write(topic, scan, rospy.Time.from_sec(stamp))
    return path


def test_progress_runs_from_the_tf_to_the_last_scan(tmp_path):
    from lab3_0036465831.ros_io.bag_map import map_from_bag
    scans = [100.05 + 0.1 * index for index in range(20)]
    bag = tf_bag(str(tmp_path / 'p.bag'), scans, [100.0 + 0.1 * index for index in range(25)])
    fractions = []
    map_from_bag(bag, progress=fractions.append)
    assert fractions == sorted(fractions) and 0.0 <= fractions[0] < 0.25
    assert 0.25 in fractions and fractions[-1] == 1.0
    # Each scan moves the bar on: it follows the reading, not only the passes' ends.
    assert len({f for f in fractions if f > 0.25}) >= 15


def test_tf1_era_bags_map_the_same(tmp_path, capsys):
    from tf.msg import tfMessage
    scans = [100.05 + 0.1 * index for index in range(20)]
    stamps = [100.0 + 0.1 * index for index in range(22)]
    modern = tf_bag(str(tmp_path / 'modern.bag'), scans, stamps)
    old = tf_bag(str(tmp_path / 'old.bag'), scans, stamps, tf_class=tfMessage, slash='/')
    assert run(modern, '-o', tmp_path / 'modern') == 0
    assert run(old, '-o', tmp_path / 'old', '--fixed-frame', '/map') == 0
    capsys.readouterr()
    for extension in ('.pgm', '.yaml'):
        with open(str(tmp_path / ('modern' + extension)), 'rb') as first, \
                open(str(tmp_path / ('old' + extension)), 'rb') as second:
            assert first.read() == second.read().replace(b'old.pgm', b'modern.pgm')
    values, info = read_map(str(tmp_path / 'modern'))
    centres = cell_centres(info, values == 100)
    assert centres.shape[0] > 5
    assert np.all(np.abs(centres[:, 0] - 5.0) <= 0.05 + 0.1)


def test_scans_the_tf_does_not_cover_are_skipped_and_counted(tmp_path, capsys):
    scans = [99.0, 99.5] + [100.05 + 0.1 * index for index in range(10)] + [105.0, 106.0]
    stamps = [100.0 + 0.1 * index for index in range(12)]
    bag = tf_bag(str(tmp_path / 'gaps.bag'), scans, stamps)
    assert run(bag, '-o', tmp_path / 'gaps', '--every-n', '1') == 0
    out = capsys.readouterr().out
    assert 'Scans on /scan (frame laser): 14 read, 10 used, 4 skipped' in out
    assert '  skipped: 2 after the last tf' in out
    assert '  skipped: 2 before the first tf' in out
    assert run(bag, '-o', tmp_path / 'half', '--every-n', '2') == 0
    out = capsys.readouterr().out
    assert '14 read, 5 used, 2 skipped, 7 passed over (--every-n)' in out


def test_several_scan_topics_need_a_choice(tmp_path, capsys):
    scans = [100.05 + 0.1 * index for index in range(5)]
    stamps = [100.0 + 0.1 * index for index in range(7)]
    bag = tf_bag(str(tmp_path / 'two.bag'), scans, stamps, extra_topics=('/scan_rear',))
    assert run(bag, '-o', tmp_path / 'm') == 1
    err = capsys.readouterr().err
    assert err.count('\n') == 1
    assert 'has 2 LaserScan topics (/scan, /scan_rear); choose one with --scan-topic' in err
    assert run(bag, '-o', tmp_path / 'm', '--scan-topic', 'scan_rear') == 0
    assert 'Scans on /scan_rear' in capsys.readouterr().out


def test_two_robots_in_one_tree_map_into_its_root(tmp_path, capsys):
    path = str(tmp_path / 'robots.bag')
    with rosbag.Bag(path, 'w') as bag:
        for index in range(12):
            stamp = rospy.Time.from_sec(100.0 + 0.1 * index)
            transforms = []
            for name, y in (('r1', 0.0), ('r2', 3.0)):
                for parent, child, dx in (('map', name + '/odom', 0.0),
                                          (name + '/odom', name + '/laser', 0.05 * index)):
                    transform = TransformStamped()
                    transform.header.stamp = stamp
                    transform.header.frame_id = parent
                    transform.child_frame_id = child
                    transform.transform.translation.x = dx
                    transform.transform.translation.y = y if parent == 'map' else 0.0
                    transform.transform.rotation.w = 1.0
                    transforms.append(transform)
            bag.write('/tf', TFMessage(transforms=transforms), stamp)
            if 0 < index < 11:
                for name in ('r1', 'r2'):
                    scan = LaserScan()
                    scan.header.stamp = stamp
                    scan.header.frame_id = name + '/laser'
                    scan.angle_min, scan.angle_increment = -0.3, 0.01
                    scan.range_min, scan.range_max = 0.1, 10.0
                    scan.ranges = [4.0] * 61
                    bag.write('/%s/scan' % name, scan, stamp)
    for name, y in (('r1', 0.0), ('r2', 3.0)):
        assert run(path, '-o', tmp_path / name, '--scan-topic', '/%s/scan' % name) == 0
        out = capsys.readouterr().out
        assert 'Map in frame map:' in out and '10 used' in out
        values, info = read_map(str(tmp_path / name))
        walls = cell_centres(info, values == 100)
        assert walls.shape[0] > 0
        assert np.all(np.abs(walls[:, 1] - y) < 1.5)


def no_scans_bag(path):
    with rosbag.Bag(path, 'w') as bag:
        transform = TransformStamped()
        transform.header.stamp = rospy.Time(100)
        transform.header.frame_id, transform.child_frame_id = 'map', 'base'
        transform.transform.rotation.w = 1.0
        bag.write('/tf', TFMessage(transforms=[transform]), rospy.Time(100))
    return path


def no_tf_bag(path):
    with rosbag.Bag(path, 'w') as bag:
        scan = LaserScan()
        scan.header.stamp = rospy.Time(100)
        scan.header.frame_id = 'laser'
        scan.angle_increment, scan.range_max = 0.01, 10.0
        scan.ranges = [1.0] * 10
        bag.write('/scan', scan, rospy.Time(100))
    return path


def cycle_bag(path):
    """A tf with a loop above the laser (map -> laser, laser -> map): no root to map into."""
    tf_bag(path, [100.05], [100.0, 100.1])
    with rosbag.Bag(path, 'a') as bag:
        transform = TransformStamped()
        transform.header.stamp = rospy.Time.from_sec(100.0)
        transform.header.frame_id = 'laser'
        transform.child_frame_id = 'map'
        transform.transform.rotation.w = 1.0
        bag.write('/tf', TFMessage(transforms=[transform]), rospy.Time.from_sec(100.0))
    return path


def odd_scan_bag(path):
    """A bag whose /scan says sensor_msgs/LaserScan but has another definition (and md5)."""
    import genpy.dynamic
    odd = genpy.dynamic.generate_dynamic('sensor_msgs/LaserScan', 'float32[] ranges\n')
    odd_class = odd['sensor_msgs/LaserScan']
    header = {'topic': '/scan', 'type': 'sensor_msgs/LaserScan', 'md5sum': odd_class._md5sum,
              'message_definition': 'float32[] ranges\n'}
    tf_bag(path, [], [100.0, 100.1])
    with rosbag.Bag(path, 'a') as bag:
        buffer = BytesIO()
        odd_class(ranges=[1.0] * 10).serialize(buffer)
        bag.write('/scan', ('sensor_msgs/LaserScan', buffer.getvalue(), odd_class._md5sum,
                            odd_class), rospy.Time.from_sec(100.05), raw=True,
                  connection_header=header)
    return path, odd_class._md5sum


def garbage(path, content):
    with open(path, 'wb') as stream:
        stream.write(content)
    return path


@pytest.mark.parametrize('make, options, message', [
    (lambda d: str(d / 'missing.bag'), [], 'no such file'),
    (lambda d: garbage(str(d / 'empty.bag'), b''), [], 'empty.bag: empty file'),
    (lambda d: garbage(str(d / 'text.bag'), b'not a bag at all\n' * 100), [],
     'text.bag: This does not appear to be a bag file'),
    (lambda d: drop_index(tf_bag(str(d / 'killed.bag'), [100.05], [100.0, 100.1])), [],
     'killed.bag has no index'),
    (lambda d: odd_scan_bag(str(d / 'odd.bag'))[0], [],
     'odd.bag: sensor_msgs/LaserScan on /scan has an unknown definition (md5 '),
    (lambda d: no_scans_bag(str(d / 'tfonly.bag')), [], 'has no LaserScan topic'),
    (lambda d: no_tf_bag(str(d / 'notf.bag')), [], 'has no tf'),
    (lambda d: tf_bag(str(d / 'ok.bag'), [100.05], [100.0, 100.1]),
     ['--scan-topic', '/nope'], 'has no topic /nope; its LaserScan topics: /scan'),
    (lambda d: tf_bag(str(d / 'ok.bag'), [100.05], [100.0, 100.1]),
     ['--scan-topic', '/tf'], 'carries tf2_msgs/TFMessage'),
    (lambda d: tf_bag(str(d / 'ok.bag'), [100.05], [100.0, 100.1]),
     ['--fixed-frame', 'odom'], 'frame odom is not in the tf'),
    (lambda d: cycle_bag(str(d / 'cycle.bag')), [],
     'the tf above the scans\' frame laser has a cycle (laser, map); give --fixed-frame'),
    (lambda d: tf_bag(str(d / 'late.bag'), [200.0], [100.0, 100.1]), [],
     'no scan on /scan could be placed in frame map (1 after the last tf)'),
])
def test_bad_input_is_one_line_and_no_output(tmp_path, capsys, make, options, message):
    bag = make(tmp_path)
    out_dir = tmp_path / 'out'
    out_dir.mkdir()
    (out_dir / 'm.pgm').write_bytes(b'old')
    assert run(bag, '-o', out_dir / 'm', *options) == 1
    captured = capsys.readouterr()
    assert captured.out == ''
    assert captured.err.startswith('bag_to_map.py: error: ')
    assert captured.err.count('\n') == 1 and message in captured.err, captured.err
    assert sorted(os.listdir(str(out_dir))) == ['m.pgm']
    assert (out_dir / 'm.pgm').read_bytes() == b'old'


def test_an_unindexed_bag_names_bag_recover(tmp_path, capsys):
    bag = drop_index(tf_bag(str(tmp_path / 'killed.bag'), [100.05], [100.0, 100.1]))
    assert run(bag, '-o', tmp_path / 'm') == 1
    err = capsys.readouterr().err
    assert err == 'bag_to_map.py: error: %s\n' % (bagio.UNINDEXED % (bag, bag))
    assert 'bag_recover.py %s' % bag in err


def test_a_scan_of_another_definition_is_named_with_its_md5(tmp_path, capsys):
    bag, md5sum = odd_scan_bag(str(tmp_path / 'odd.bag'))
    assert run(bag, '-o', tmp_path / 'm') == 1
    assert capsys.readouterr().err == (
        'bag_to_map.py: error: %s: sensor_msgs/LaserScan on /scan has an unknown definition '
        '(md5 %s)\n' % (bag, md5sum))


def test_the_script_itself_exits_cleanly(tmp_path):
    result = subprocess.run([SCRIPT, str(tmp_path / 'none.bag'), '-o', str(tmp_path / 'x')],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            universal_newlines=True, timeout=120)
    assert result.returncode == 1
    assert result.stderr == 'bag_to_map.py: error: no such file: %s\n' % (tmp_path / 'none.bag')
    result = subprocess.run([SCRIPT, 'x.bag', '-o', 'y', '--resolution', '-1'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            universal_newlines=True, timeout=120)
    assert result.returncode == 2 and 'must be a positive number' in result.stderr
    assert 'Traceback' not in result.stderr


def test_an_unwritable_output_leaves_nothing(fer_mission, tmp_path, capsys):
    (tmp_path / 'm.png').mkdir()
    assert run(fer_mission[0], '-o', tmp_path / 'm', '--resolution', '0.2') == 1
    assert 'a directory of that name is in the way' in capsys.readouterr().err
    assert sorted(os.listdir(str(tmp_path))) == ['m.png']
    assert run(fer_mission[0], '-o', tmp_path / 'nodir' / 'm') == 1
    assert 'does not exist' in capsys.readouterr().err
