"""carmen and tools/carmen_to_bag.py: FLASER logs to bags of the FER bag's structure."""
import gzip
import math
import os

import numpy as np
import pytest
import rosbag

from lab3_0036465831.standins import carmen
from lab3_0036465831.errors import Lab3Error
from lab3_testing.paths import REAL_DATA

# tools/ is on the path (conftest.py): these tests drive the tool's main.
import carmen_to_bag

REAL = REAL_DATA


def _flaser(ranges, x, y, theta, timestamp):
    values = ' '.join('%g' % r for r in ranges)
    return ('FLASER %d %s %g %g %g 0 0 0 %.6f pippo %.6f\n'
            % (len(ranges), values, x, y, theta, timestamp, timestamp))


# Two scans of 180 beams: a ramp of ranges with a few max-range (50) readings.
RANGES_1 = [1.0 + 0.01 * i for i in range(180)]
RANGES_1[10] = RANGES_1[11] = 50.0
RANGES_2 = [2.0] * 180
RANGES_2[179] = 50.0
TWO_SCANS = ('# CARMEN log\nPARAM robot_frontlaser_offset 0.0 nohost 0\n'
             'ODOM 0 0 0 0 0 0 0.5 pippo 0.5\n'
             + _flaser(RANGES_1, 1.5, -2.0, 0.5, 10.25)
             + 'ODOM 0.1 0 0 0 0 0 10.3 pippo 10.3\n'
             + _flaser(RANGES_2, 2.0, -1.0, -3.0, 10.45))


@pytest.fixture(params=['plain', 'gzip'])
def two_scan_log(request, tmp_path):
    if request.param == 'plain':
        path = tmp_path / 'two.log'
        path.write_text(TWO_SCANS)
    else:
        path = tmp_path / 'two.log.gz'
        with gzip.open(str(path), 'wt') as stream:
            stream.write(TWO_SCANS)
    return str(path)


def _read(path):
    with rosbag.Bag(path) as bag:
        headers = {c.topic: c.header for c in bag._get_connections()}
        messages = [(topic, message, stamp) for topic, message, stamp in bag.read_messages()]
    return headers, messages


def test_read_log_parses_poses_times_ranges(two_scan_log):
    log = carmen.read_log(two_scan_log)
    np.testing.assert_allclose(log.times, [10.25, 10.45])
    np.testing.assert_allclose(log.poses, [(1.5, -2.0, 0.5), (2.0, -1.0, -3.0)])
    assert log.ranges.shape == (2, 180)
    assert log.ranges[0, 10] == 50.0 and log.ranges[0, 12] == pytest.approx(1.12)
    assert (log.reordered, log.dropped) == (0, 0)


def test_two_scan_log_becomes_a_bag_like_the_fer_bag(two_scan_log, tmp_path):
    out = str(tmp_path / 'two.bag')
    assert carmen_to_bag.main([two_scan_log, out]) == 0
    headers, messages = _read(out)
    assert [topic for topic, _, _ in messages] == ['/tf_static', '/tf', '/scan_front',
                                                   '/tf', '/scan_front']
    assert headers['/tf_static']['latching'] == b'1'
    static = messages[0][1].transforms[0]
    assert (static.header.frame_id, static.child_frame_id) == ('base_link', 'laser')
    assert (static.transform.translation.x, static.transform.rotation.w) == (0.0, 1.0)
    for (_, tf_message, tf_stamp), (_, scan, scan_stamp), (x, y, theta), ranges, seconds in zip(
            messages[1::2], messages[2::2], [(1.5, -2.0, 0.5), (2.0, -1.0, -3.0)],
            [RANGES_1, RANGES_2], [10.25, 10.45]):
        pose = tf_message.transforms[0]
        assert (pose.header.frame_id, pose.child_frame_id) == ('map', 'base_link')
        assert pose.transform.translation.x == pytest.approx(x)
        assert pose.transform.translation.y == pytest.approx(y)
        rotation = pose.transform.rotation
        assert 2 * math.atan2(rotation.z, rotation.w) == pytest.approx(theta)
        # Log times before 1973 are shifted by 10^9 s; tf and scan share the stamp.
        assert scan.header.stamp.to_sec() == pytest.approx(1e9 + seconds, abs=1e-6)
        assert pose.header.stamp == scan.header.stamp == scan_stamp == tf_stamp
        assert scan.header.frame_id == 'laser'
        assert len(scan.ranges) == 180
        assert scan.angle_min == pytest.approx(-math.pi / 2)
        assert scan.angle_increment == pytest.approx(math.pi / 180)
        assert scan.angle_max == pytest.approx(math.radians(89))
        assert scan.range_max == 50.0
        expected = [0.0 if r == 50.0 else r for r in ranges]
        np.testing.assert_allclose(scan.ranges, expected, rtol=1e-6)
    assert messages[2][1].ranges[10] == 0.0 and messages[4][1].ranges[179] == 0.0


def test_max_range_option_overrides_detection(two_scan_log, tmp_path):
    out = str(tmp_path / 'cut.bag')
    assert carmen_to_bag.main([two_scan_log, out, '--max-range', '2.0']) == 0
    _, messages = _read(out)
    scans = [message for topic, message, _ in messages if topic == '/scan_front']
    assert scans[0].range_max == 2.0
    assert all(r == 0.0 for r in scans[1].ranges)  # every 2.0 m reading is "max range"


def test_out_of_order_and_repeated_scans_are_sorted_and_dropped(tmp_path):
    path = tmp_path / 'order.log'
    path.write_text(_flaser([1.0] * 4, 0, 0, 0, 5.0) + _flaser([2.0] * 4, 0, 0, 0, 3.0)
                    + _flaser([3.0] * 4, 0, 0, 0, 5.0))
    log = carmen.read_log(str(path))
    np.testing.assert_array_equal(log.times, [3.0, 5.0])
    np.testing.assert_array_equal(log.ranges[:, 0], [2.0, 1.0])
    assert (log.reordered, log.dropped) == (1, 1)


def test_detect_max_range_needs_a_frequent_largest_reading():
    assert carmen.detect_max_range(np.array([[1.0, 50.0, 50.0, 2.0]])) == 50.0
    assert carmen.detect_max_range(np.array([[1.0, 7.5, 2.0, 2.0]])) is None


@pytest.mark.parametrize('beams, degrees', [(180, 1.0), (181, 1.0), (361, 0.5), (360, 0.5)])
def test_default_angle_increment(beams, degrees):
    assert carmen.default_angle_increment(beams) == pytest.approx(math.radians(degrees))


@pytest.mark.parametrize('content, match', [
    ('ODOM 0 0 0 0 0 0 1 pippo 1\n', 'no FLASER lines'),
    ('FLASER 3 1 2\n', 'line 1: malformed FLASER line'),
    ('FLASER x 1 2\n', 'line 1: malformed FLASER line'),
    ('# c\n' + _flaser([1.0] * 3, 0, 0, 0, 1) + _flaser([1.0] * 4, 0, 0, 0, 2),
     'line 3: FLASER line has 4 beams, earlier ones 3'),
])
def test_bad_logs_give_one_clear_line(tmp_path, capsys, content, match):
    path = tmp_path / 'bad.log'
    path.write_text(content)
    out = tmp_path / 'bad.bag'
    assert carmen_to_bag.main([str(path), str(out)]) == 1
    error = capsys.readouterr().err
    assert match in error and error.count('\n') == 1 and 'Traceback' not in error
    assert not out.exists()


def test_missing_log_and_bad_output_name(tmp_path, capsys):
    assert carmen_to_bag.main([str(tmp_path / 'none.log'), str(tmp_path / 'x.bag')]) == 1
    assert 'cannot read' in capsys.readouterr().err
    assert carmen_to_bag.main([str(tmp_path), str(tmp_path / 'x.bag')]) == 1
    assert 'is a directory' in capsys.readouterr().err
    assert carmen_to_bag.main([str(tmp_path / 'none.log'), str(tmp_path / 'x.txt')]) == 1
    assert 'must be a .bag' in capsys.readouterr().err


def _scan_points(messages, mirror=False):
    """Project every scan into the map with the bag's tf (the pose at the scan's stamp)."""
    poses = {}
    clouds = []
    for topic, message, _ in messages:
        if topic == '/tf':
            pose = message.transforms[0]
            rotation = pose.transform.rotation
            poses[pose.header.stamp] = (pose.transform.translation.x,
                                        pose.transform.translation.y,
                                        2 * math.atan2(rotation.z, rotation.w))
        elif topic == '/scan_front':
            x, y, yaw = poses[message.header.stamp]
            ranges = np.array(message.ranges)
            angles = message.angle_min + np.arange(ranges.size) * message.angle_increment
            angles = yaw + (-angles if mirror else angles)
            keep = ranges > 0.0
            clouds.append(np.column_stack([x + ranges[keep] * np.cos(angles[keep]),
                                           y + ranges[keep] * np.sin(angles[keep])]))
    return clouds


def _overlap(clouds, cell=0.1, step=5):
    """Mean share of a scan's points that fall next to the points of the scan before it."""
    shares = []
    for previous, current in zip(clouds[::step], clouds[1::step]):
        cells = np.floor(previous / cell).astype(np.int64)
        near = {(cx + dx, cy + dy) for cx, cy in map(tuple, cells)
                for dx in (-1, 0, 1) for dy in (-1, 0, 1)}
        hits = [tuple(c) in near for c in np.floor(current / cell).astype(np.int64)]
        shares.append(np.mean(hits))
    return float(np.mean(shares))


@pytest.mark.parametrize('name, scans, max_range', [('intel', 910, 81.83), ('aces', 440, 50.0)])
def test_real_log_converts_into_a_consistent_map(tmp_path, name, scans, max_range):
    log_path = os.path.join(REAL, '%s-corrected.log.gz' % name)
    if not os.path.isfile(log_path):
        pytest.skip('real CARMEN log not available: %s (../shared/data/real is absent)'
                    % log_path)
    out = str(tmp_path / ('%s.bag' % name))
    assert carmen_to_bag.main([log_path, out]) == 0
    headers, messages = _read(out)
    scan_messages = [m for topic, m, _ in messages if topic == '/scan_front']
    assert len(scan_messages) == scans
    assert headers['/tf_static']['latching'] == b'1'
    assert all(len(m.ranges) == 180 and m.range_max == pytest.approx(max_range)
               for m in scan_messages)
    ranges = np.array([m.ranges for m in scan_messages])
    assert np.count_nonzero(ranges == 0.0) > 100
    assert ranges.max() < max_range
    times = [stamp.to_sec() for _, _, stamp in messages]
    assert times == sorted(times)
    # The corrected poses are the laser's: consecutive scans projected with them overlap,
    # and far better than with the beams taken in the opposite direction.
    correct = _overlap(_scan_points(messages))
    mirrored = _overlap(_scan_points(messages, mirror=True))
    assert correct > 0.7
    assert correct > mirrored + 0.2


def test_read_log_raises_the_package_error(tmp_path):
    path = tmp_path / 'empty.log'
    path.write_text('')
    with pytest.raises(Lab3Error, match='no FLASER lines'):
        carmen.read_log(str(path))
