"""process_turtle_chase.py on bad input: one clear line on stderr, no traceback, no partial
or clobbered output; and small hand-made chases whose statistics are computed by hand.

The script's main() runs in this process (lab3_testing.in_process), except where the
process is the point: a limit set on it (a full disk), root's read override dropped from it,
and rosbag's per-process message types (the broken definitions).
"""
import math
import os
import re
import resource
import shutil
import signal
import subprocess
import sys

import genpy
import numpy as np
import pytest
import rosbag
from geometry_msgs.msg import Twist

from lab3_0036465831.standins import chase_recording
from lab3_testing.processes import without_read_override
from lab3_testing.chase_runs import (SCRIPT, check_processed_bag, digest, expected_stdout,
                                     independent_expectation, run_chase, run_script)
from lab3_testing.in_process import generate_chase


def assert_one_line_error(result, pattern, status=1):
    assert result.returncode == status
    assert result.stdout == ''
    assert 'Traceback' not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert re.search(pattern, lines[0]), lines[0]


@pytest.mark.parametrize('args', [[], ['only_a.bag'], ['a.bag', '/turtle2/pose', 'extra']])
def test_wrong_number_of_arguments(args):
    result = run_chase(*args)
    assert result.returncode == 2
    assert result.stdout == ''
    assert result.stderr.startswith(
        'usage: process_turtle_chase.py [-h] [--plot OUT.png] bag target_topic')


def write_bag(path, messages):
    with rosbag.Bag(str(path), 'w') as bag:
        for topic, message, seconds in messages:
            bag.write(topic, message, genpy.Time.from_sec(seconds))
    return str(path)


def chaser_pose(x, y):
    return chase_recording.pose_class()(x=x, y=y)


def prepared_output(path):
    """Put a previous processed bag in place; the failing run must leave it alone."""
    output = str(path)[:-4] + '_processed.bag'
    with open(output, 'wb') as previous:
        previous.write(b'previous result')
    return output


def assert_untouched(output, directory):
    with open(output, 'rb') as previous:
        assert previous.read() == b'previous result'
    assert [f for f in os.listdir(str(directory)) if '.tmp' in f] == []


def test_a_directory_in_the_way_of_the_output(sessions, tmp_path):
    bag_path = str(tmp_path / 'chase.bag')
    shutil.copyfile(sessions['mouse'], bag_path)
    os.mkdir(bag_path[:-4] + '_processed.bag')
    assert_one_line_error(run_chase(bag_path, '/mouse/pose'), 'a directory of that name')
    assert sorted(os.listdir(str(tmp_path))) == ['chase.bag', 'chase_processed.bag']


def _small_file_size_limit():
    """In the child: files may not grow past 64 KB, as on a full disk (EFBIG, no signal)."""
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (64 * 1024, 64 * 1024))


def test_full_disk_leaves_no_partial_output(sessions, tmp_path):
    bag_path = str(tmp_path / 'chase.bag')
    shutil.copyfile(sessions['second_turtle'], bag_path)
    output = prepared_output(bag_path)
    result = subprocess.run([SCRIPT, bag_path, '/turtle2/pose'], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, universal_newlines=True, timeout=120,
                            preexec_fn=_small_file_size_limit)
    assert_one_line_error(result, r'cannot write .*chase_processed\.bag: File too large')
    assert_untouched(output, tmp_path)


def test_missing_bag(tmp_path):
    result = run_chase(str(tmp_path / 'nothing.bag'), '/turtle2/pose')
    assert_one_line_error(result, r'error: no such file: .*nothing\.bag')
    assert os.listdir(str(tmp_path)) == []
    # The bag is named before its output (whose folder is missing too).
    result = run_chase(str(tmp_path / 'no_folder' / 'nothing.bag'), '/turtle2/pose')
    assert_one_line_error(result, r'error: no such file: .*no_folder/nothing\.bag$')


def test_every_spelling_of_a_topic_is_read(tmp_path):
    """'/turtle1/pose' and 'turtle1/pose' are one topic, as ROS resolves names."""
    poses = [('/turtle1/pose' if i < 3 else 'turtle1/pose', chaser_pose(i, 0), 100 + i)
             for i in range(6)]
    target = [('turtle2/pose', chaser_pose(0, 4), 99)]
    bag_path = write_bag(tmp_path / 'spelt.bag', target + poses)
    result = run_chase(bag_path, '/turtle2/pose')
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines()[3] == 'Covered distance: 5.00 TurtleSim units'
    with rosbag.Bag(bag_path[:-4] + '_processed.bag') as processed:
        statuses = [m for _, m, _ in processed.read_messages(topics=['/chaser/status'])]
    assert [s.distance_to_target for s in statuses] == pytest.approx(
        [math.hypot(i, 4) for i in range(6)])


def test_directory_instead_of_a_bag(tmp_path):
    (tmp_path / 'folder.bag').mkdir()
    assert_one_line_error(run_chase(str(tmp_path / 'folder.bag'), '/t'), 'is a directory')


def test_empty_file(tmp_path):
    bag_path = tmp_path / 'empty.bag'
    bag_path.write_bytes(b'')
    output = prepared_output(bag_path)
    assert_one_line_error(run_chase(str(bag_path), '/t'),
                          r'cannot read bag .*empty\.bag: empty file')
    assert_untouched(output, tmp_path)


def test_not_a_bag(tmp_path):
    bag_path = tmp_path / 'notes.bag'
    bag_path.write_text('these are my notes, not a recording\n' * 50)
    output = prepared_output(bag_path)
    assert_one_line_error(run_chase(str(bag_path), '/t'),
                          r'cannot read bag .*notes\.bag: This does not appear to be a bag file')
    assert_untouched(output, tmp_path)


def test_unreadable_bag(sessions, tmp_path):
    bag_path = tmp_path / 'locked.bag'
    shutil.copyfile(sessions['mouse'], str(bag_path))
    bag_path.chmod(0)
    # Without root's read override, so that the mode binds in CI (root) too.
    result = subprocess.run(without_read_override([SCRIPT, str(bag_path), '/mouse/pose']),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            universal_newlines=True, timeout=120)
    assert_one_line_error(result, 'permission denied')


def test_unindexed_bag_left_by_a_killed_recorder(tmp_path):
    recording = str(tmp_path / 'recording.bag')
    killed = tmp_path / 'killed.bag'
    bag = rosbag.Bag(recording, 'w', chunk_threshold=1024)
    for index in range(300):
        bag.write('/turtle1/pose', chaser_pose(index * 0.01, 1.0), genpy.Time(100, index))
    bag.flush()
    shutil.copyfile(recording, str(killed))
    bag.close()
    before = digest(str(killed))
    output = prepared_output(str(killed))
    assert_one_line_error(run_chase(str(killed), '/turtle2/pose'),
                          r'killed\.bag has no index that rosbag can read .*: bag_recover\.py '
                          r'.*killed\.bag writes .* \(rosbag reindex keeps only')
    assert_untouched(output, tmp_path)
    assert digest(str(killed)) == before  # read, never repaired in place


def test_bag_without_the_chaser_pose(tmp_path):
    bag_path = write_bag(tmp_path / 'no_chaser.bag',
                         [('/turtle2/pose', chaser_pose(1, 1), 100 + i) for i in range(5)])
    output = prepared_output(bag_path)
    result = run_chase(bag_path, '/turtle2/pose')
    assert_one_line_error(result, r'has no /turtle1/pose messages.*topics in it: /turtle2/pose')
    assert_untouched(output, tmp_path)


def test_target_of_a_type_without_a_position(tmp_path):
    bag_path = write_bag(tmp_path / 'twist.bag',
                         [('/turtle1/pose', chaser_pose(1, 1), 100),
                          ('/turtle1/cmd_vel', Twist(), 100.5),
                          ('/turtle1/pose', chaser_pose(2, 1), 101)])
    output = prepared_output(bag_path)
    result = run_chase(bag_path, '/turtle1/cmd_vel')
    assert_one_line_error(result, 'geometry_msgs/Twist, which has no x and y')
    assert_untouched(output, tmp_path)


def _write_target_with_definition(bag_path, md5sum, definition):
    with rosbag.Bag(bag_path, 'w') as bag:
        bag.write('/turtle1/pose', chaser_pose(1, 1), genpy.Time(100))
        bag.write('/target', chaser_pose(2, 2), genpy.Time(101), connection_header={
            'topic': '/target', 'type': 'turtlesim/Pose', 'md5sum': md5sum,
            'message_definition': definition})
        bag.write('/turtle1/pose', chaser_pose(1, 3), genpy.Time(102))


def test_target_type_with_a_broken_definition(tmp_path):
    bag_path = str(tmp_path / 'broken.bag')
    _write_target_with_definition(bag_path, '0' * 32, 'this is no message definition')
    output = prepared_output(bag_path)
    result = run_script(bag_path, '/target')
    assert result.returncode == 1 and result.stdout == '', result.stderr
    # rosbag's own warning, then the command's one error line.
    lines = result.stderr.splitlines()
    assert 'invalid message definition' in lines[0] and len(lines) == 2, result.stderr
    assert re.search('broken.bag: the definition of turtlesim/Pose on /target in the bag '
                     'does not parse$', lines[1]), lines[1]
    assert_untouched(output, tmp_path)


def test_a_broken_definition_of_a_known_md5sum_is_read_by_that_md5sum(tmp_path):
    """rosbag builds a type once per md5sum: the chaser's definition serves the target."""
    bag_path = str(tmp_path / 'broken_known.bag')
    _write_target_with_definition(bag_path, chase_recording.POSE_MD5SUM, 'no definition')
    result = run_script(bag_path, '/target')
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines()[3] == 'Covered distance: 2.00 TurtleSim units'
    with rosbag.Bag(bag_path[:-4] + '_processed.bag') as processed:
        statuses = [m for _, m, _ in processed.read_messages(topics=['/chaser/status'])]
    assert [s.distance_to_target for s in statuses] == [-1.0, pytest.approx(math.sqrt(2))]


def test_damaged_bag_leaves_no_output(tmp_path):
    bag_path = tmp_path / 'damaged.bag'
    source = generate_chase(tmp_path / 'src', 'second_turtle', 9, 8, '--compression', 'bz2')
    shutil.copyfile(source, str(bag_path))
    with rosbag.Bag(str(bag_path)) as bag:
        header = bag._chunk_headers[bag._chunks[-1].pos]
    with open(str(bag_path), 'r+b') as bag_file:
        bag_file.seek(header.data_pos + header.compressed_size // 2)
        bag_file.write(b'\xff' * 256)
    output = prepared_output(bag_path)
    assert_one_line_error(run_chase(str(bag_path), '/turtle2/pose'),
                          r'cannot read bag .*damaged\.bag: OSError: Invalid data stream')
    assert_untouched(output, tmp_path)


def test_target_topic_absent_warns_and_every_status_is_minus_one(sessions, tmp_path):
    bag_path = str(tmp_path / 'chase.bag')
    shutil.copyfile(sessions['second_turtle'], bag_path)
    result = run_chase(bag_path, '/turtle3/pose')
    assert result.returncode == 0
    warning = result.stderr.strip().splitlines()
    assert len(warning) == 1 and 'Traceback' not in result.stderr
    assert re.search(r'warning: topic /turtle3/pose is not in .*every distance_to_target is -1',
                     warning[0])
    expected = independent_expectation(bag_path, '/turtle3/pose')
    assert np.all(expected['to_target'] == -1.0)
    output = bag_path[:-4] + '_processed.bag'
    assert result.stdout.splitlines() == expected_stdout(bag_path, '/turtle3/pose', expected,
                                                         output)
    check_processed_bag(output, expected)


def test_one_single_chaser_pose(tmp_path):
    bag_path = write_bag(tmp_path / 'single.bag', [('/turtle2/pose', chaser_pose(4, 5), 99.5),
                                                   ('/turtle1/pose', chaser_pose(1, 1), 100)])
    result = run_chase(bag_path, '/turtle2/pose')
    assert result.returncode == 0
    assert result.stdout.splitlines()[3:] == [
        'Covered distance: 0.00 TurtleSim units',
        'Average velocity: 0.00 TurtleSim units/s',
        'Chase session duration: 0.00 s',
        'Wrote 2 messages to %s_processed.bag' % bag_path[:-4]]
    assert re.search(r'warning: the chase session lasts 0 s \(1 chaser pose\)', result.stderr)
    with rosbag.Bag(bag_path[:-4] + '_processed.bag') as bag:
        (status,) = [m for _, m, _ in bag.read_messages(topics=['/chaser/status'])]
    assert (status.distance_travelled, status.distance_to_target) == (0.0, 5.0)


def test_hand_computed_chase(tmp_path):
    """A tiny chase worked out by hand: 3-4-5 steps, targets arriving between poses."""
    bag_path = write_bag(tmp_path / 'hand.bag', [
        ('/turtle1/pose', chaser_pose(1, 1), 10.0),   # no target yet: -1
        ('/turtle2/pose', chaser_pose(4, 5), 10.5),
        ('/turtle1/pose', chaser_pose(4, 5), 11.0),   # travelled 5, on the target: 0
        ('/turtle2/pose', chaser_pose(4, 9), 11.5),
        ('/turtle1/pose', chaser_pose(7, 9), 14.0),   # travelled 10, 3 from the target
    ])
    result = run_chase(bag_path, 'turtle2/pose')  # a relative topic name works too
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines()[1:6] == [
        'Target pose topic: turtle2/pose',
        'Chaser turtle statistics:',
        'Covered distance: 10.00 TurtleSim units',
        'Average velocity: 2.50 TurtleSim units/s',
        'Chase session duration: 4.00 s']
    with rosbag.Bag(bag_path[:-4] + '_processed.bag') as bag:
        statuses = [(t.to_sec(), m.distance_travelled, m.distance_to_target)
                    for _, m, t in bag.read_messages(topics=['/chaser/status'])]
    assert statuses == [(10.0, 0.0, -1.0), (11.0, 5.0, 0.0), (14.0, 10.0, 3.0)]


def test_non_finite_poses_are_left_out_with_one_warning(tmp_path):
    """A NaN or inf x/y is no position: the distance skips it (measured on from the last
    finite pose), a NaN target is ignored, and one warning says so; no 'nan' statistics."""
    nan, inf = float('nan'), float('inf')
    bag_path = write_bag(tmp_path / 'nan.bag', [
        ('/turtle2/pose', chaser_pose(4, 5), 9.0),
        ('/turtle1/pose', chaser_pose(1, 1), 10.0),    # 5 from the target
        ('/turtle2/pose', chaser_pose(nan, 5), 10.5),  # ignored: the target stays (4, 5)
        ('/turtle1/pose', chaser_pose(nan, 5), 11.0),  # no position: -1, travelled stays 0
        ('/turtle1/pose', chaser_pose(4, inf), 12.0),  # the same
        ('/turtle1/pose', chaser_pose(4, 5), 14.0),    # 5 from (1, 1); on the target
    ])
    result = run_chase(bag_path, '/turtle2/pose')
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines()[3:6] == [
        'Covered distance: 5.00 TurtleSim units',
        'Average velocity: 1.25 TurtleSim units/s',
        'Chase session duration: 4.00 s']
    warning = result.stderr.strip().splitlines()
    assert len(warning) == 1 and 'Traceback' not in result.stderr, result.stderr
    assert re.search(r'warning: 2 chaser poses and 1 target pose with a non-finite x or y '
                     r'\(NaN or inf\) were left out', warning[0]), warning[0]
    with rosbag.Bag(bag_path[:-4] + '_processed.bag') as bag:
        statuses = [(t.to_sec(), m.distance_travelled, m.distance_to_target)
                    for _, m, t in bag.read_messages(topics=['/chaser/status'])]
        poses = sum(1 for _ in bag.read_messages(topics=['/chaser/pose']))
    assert statuses == [(10.0, 0.0, 5.0), (11.0, 0.0, -1.0), (12.0, 0.0, -1.0),
                        (14.0, 5.0, 0.0)]
    assert poses == 4


if __name__ == '__main__':
    sys.exit(pytest.main([__file__]))
