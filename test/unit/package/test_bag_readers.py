"""Every bag reader of the package reads with rosbag under bagio and reports damage the same way.

make_answers.py (the answer sheet), the laser benchmark, the screenshot tool and the
submission check read bags; carmen_to_bag.py and the generators write them. Each gets a
damaged bag (or a full disk) and must end with one clear line naming the bag and what
rosbag found, as process_turtle_chase.py does (test_bag_damage.py), and leave no file
behind.
"""
import os
import re
import resource
import signal
import struct
import subprocess

import genpy
import pytest
import rosbag
from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage

from lab3_testing import bagsurgery as surgery
from lab3_testing.compiled_ros import module

import bench_laserscan
import screenshot

TOP = surgery.TOP


def scan_bag(path, scans=140):
    """A small bag of the FER bag's structure: tf map -> base_link -> laser, /scan_front."""
    with rosbag.Bag(path, 'w', chunk_threshold=4096) as bag:
        static = TransformStamped()
        static.header.stamp = genpy.Time(100)
        static.header.frame_id, static.child_frame_id = 'base_link', 'laser'
        static.transform.rotation.w = 1.0
        bag.write('/tf_static', TFMessage([static]), genpy.Time(100))
        for index in range(scans):
            t = genpy.Time(100, 100000000 * (index + 1))
            moving = TransformStamped()
            moving.header.stamp = t
            moving.header.frame_id, moving.child_frame_id = 'map', 'base_link'
            moving.transform.translation.x = 0.1 * index
            moving.transform.rotation.w = 1.0
            bag.write('/tf', TFMessage([moving]), t)
            scan = LaserScan(angle_min=-1.5, angle_max=1.5, angle_increment=0.5,
                             range_min=0.1, range_max=30.0, ranges=[1.0 + index] * 7)
            scan.header.stamp, scan.header.frame_id = t, 'laser'
            bag.write('/scan_front', scan, t)
    return path


def damage_a_scan(path):
    """Overwrite the ranges' length of the 6th scan: it no longer fits LaserScan.

    Returns the pattern of the error's text: genpy cannot deserialize the scan.
    """
    with open(path, 'rb') as f:
        buf = bytearray(f.read())
    layout = surgery.layout(path)
    conn = next(struct.unpack('<I', r.field(b'conn').value)[0] for r in layout.connections
                if r.field(b'topic').value == b'/scan_front')
    scans = [(chunk, record) for chunk in layout.chunks
             for record in surgery.message_records(buf, chunk)
             if struct.unpack('<I', record.field(b'conn').value)[0] == conn]
    chunk, record = scans[5]
    # header (seq, stamp, frame_id 'laser'), then 7 float32, then the ranges' length
    surgery.put_u32(buf, record.data_pos + 4 + 8 + 4 + 5 + 28, 1000)
    with open(path, 'wb') as f:
        f.write(buf)
    return r'cannot read bag %s: a message does not deserialize: ' % re.escape(path)


@pytest.fixture
def make_answers():
    return module('make_answers')


def test_scan_bag_reads_whole(tmp_path, make_answers):
    """The bag the tests below damage is a good one before the damage."""
    path = scan_bag(str(tmp_path / 'scans.bag'))
    out = str(tmp_path / 'answers.md')
    assert make_answers.make(path, out, jmbag='0036465831', stage_bag=path) and os.path.exists(out)


def test_make_answers_refuses_a_damaged_bag_in_one_line(tmp_path, capsys, make_answers):
    path = scan_bag(str(tmp_path / 'scans.bag'))
    pattern = damage_a_scan(path)
    out = tmp_path / 'answers.md'
    assert make_answers.main(['--bag', path, '--stage-bag', path, '--output', str(out),
                              '--jmbag', '0036465831']) == 1
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and re.match(r'make_answers\.py: ' + pattern, lines[0]), lines
    assert sorted(os.listdir(str(tmp_path))) == ['scans.bag']


def test_make_answers_on_a_bag_of_an_unknown_version(tmp_path, capsys, make_answers):
    path = scan_bag(str(tmp_path / 'scans.bag'))
    with open(path, 'r+b') as f:
        f.write(b'#ROSBAG V9.9\n')
    assert make_answers.main(['--bag', path, '--output', str(tmp_path / 'a.md')]) == 1
    assert capsys.readouterr().err == ('make_answers.py: cannot read bag %s: unknown bag '
                                       'version 909\n' % path)
    assert sorted(os.listdir(str(tmp_path))) == ['scans.bag']


def test_the_laser_benchmark_refuses_a_damaged_bag_in_one_line(tmp_path, capsys):
    module('tf2_geometry_msgs')  # the benchmark's per-scan reference
    path = scan_bag(str(tmp_path / 'scans.bag'))
    pattern = damage_a_scan(path)
    assert bench_laserscan.main(['--bag', path, '--scans', '10', '--repeats', '1',
                                 '--no-replay', '--no-live']) == 1
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and re.match(r'bench_laserscan\.py: ' + pattern, lines[0]), lines


def test_the_screenshot_tool_refuses_a_cut_bag(tmp_path):
    path = scan_bag(str(tmp_path / 'scans.bag'))
    with open(path, 'r+b') as f:
        f.truncate(os.path.getsize(path) - 30)

    class Args:
        bag = path
    # rosbag finds the index cut short: no index, as a killed recorder leaves.
    with pytest.raises(screenshot.ScreenshotError,
                       match=r'scans\.bag has no index .*: bag_recover\.py '):
        screenshot.run_fer(Args, session=None)


def test_the_submission_check_names_a_damaged_bag(tmp_path):
    from lab3_0036465831.reporting import submission as check
    path = scan_bag(str(tmp_path / 'scans.bag'))
    with open(path, 'rb') as f:
        good = f.read()
    assert check._bag_topics(good) == {'/tf', '/tf_static', '/scan_front'}
    damage_a_scan(path)
    with open(path, 'rb') as f:
        with pytest.raises(ValueError, match=r'^cannot read bag it: a message does not '):
            check._bag_topics(f.read())
    chase = surgery.write_chase_bag(str(tmp_path / 'chase.bag'))
    with open(chase, 'rb') as f:
        unindexed = surgery.drop_index(bytearray(f.read()), surgery.layout(chase))
    with pytest.raises(ValueError, match=r'^bags/x\.bag has no index .*: bag_recover\.py '
                                         r'bags/x\.bag writes '):
        check._bag_topics(bytes(unindexed), 'bags/x.bag')


def _small_file_size_limit():
    """In the child: files may not grow past 16 KB, as on a full disk (EFBIG, no signal)."""
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (16 * 1024, 16 * 1024))


def test_carmen_to_bag_on_a_full_disk_leaves_nothing(tmp_path):
    log = tmp_path / 'x.log'
    log.write_text(''.join('FLASER 180 %s %g 0 0 0 0 0 %g host %g\n'
                           % (' '.join(['2.5'] * 180), 0.1 * i, i * 0.2, i * 0.2)
                           for i in range(200)))
    out = tmp_path / 'x.bag'
    result = subprocess.run(['/usr/bin/python3', os.path.join(TOP, 'tools', 'carmen_to_bag.py'),
                             str(log), str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, universal_newlines=True, timeout=120,
                            preexec_fn=_small_file_size_limit)
    assert result.returncode == 1
    assert result.stderr == 'carmen_to_bag.py: cannot write %s: File too large\n' % out
    assert sorted(os.listdir(str(tmp_path))) == ['x.log']
