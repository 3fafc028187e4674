"""process_turtle_chase.py run as a user runs it, checked against an independent computation.

Bags are generated with tools/make_chase_bags.py (both session kinds, several target types,
compressed) or written by hand in the test; the expected statistics and statuses are
computed here with rosbag's own reader and numpy.
"""
import hashlib
import io
import math
import os
import pty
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
from lab3_testing.paths import REAL_DATA, REPO
from lab3_testing.processes import without_read_override

SCRIPT = os.path.join(REPO, 'scripts', 'process_turtle_chase.py')
GENERATOR = os.path.join(REPO, 'tools', 'make_chase_bags.py')
REAL_BAG = os.path.join(REAL_DATA, 'turtle_tf_chase_2014-03-31.bag')
PYTHON = '/usr/bin/python3'
SESSION_SECONDS = '20'


def run_script(*args, cwd=None, stderr=subprocess.PIPE):
    """Run the script as a user does: the executable itself, in the sourced environment."""
    return subprocess.run([SCRIPT] + list(args), cwd=cwd, stdout=subprocess.PIPE,
                          stderr=stderr, universal_newlines=True, timeout=120)


def generate(out_dir, kind, seed=5, *options):
    result = subprocess.run([PYTHON, GENERATOR, '--kind', kind, '--seed', str(seed),
                             '--duration', SESSION_SECONDS, '--out-dir', str(out_dir)]
                            + list(options), stdout=subprocess.PIPE, check=True,
                            universal_newlines=True, timeout=120)
    return result.stdout.strip()


def position(message):
    """The planar position of each target type, spelled out type by type."""
    kind = message._type
    if kind in ('turtlesim/Pose', 'geometry_msgs/Point', 'geometry_msgs/Pose2D'):
        return message.x, message.y
    if kind == 'geometry_msgs/PoseStamped':
        return message.pose.position.x, message.pose.position.y
    if kind == 'nav_msgs/Odometry':
        return message.pose.pose.position.x, message.pose.pose.position.y
    raise AssertionError('no position in %s' % kind)


def independent_expectation(bag_path, target_topic):
    """Compute what the script must print and write, with rosbag's reader and numpy."""
    times, xs, ys, targets, raw_poses = [], [], [], [], []
    target = None
    with rosbag.Bag(bag_path) as bag:
        for topic, message, t in bag.read_messages(topics=['/turtle1/pose', target_topic]):
            if topic == '/turtle1/pose':
                times.append(t.to_nsec())
                xs.append(message.x)
                ys.append(message.y)
                targets.append(target)
                buffer = io.BytesIO()
                message.serialize(buffer)
                raw_poses.append(buffer.getvalue())
            if topic == target_topic:
                target = position(message)
    xs, ys = np.array(xs), np.array(ys)
    travelled = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(xs), np.diff(ys)))])
    to_target = np.array([-1.0 if tgt is None else math.hypot(tgt[0] - x, tgt[1] - y)
                          for tgt, x, y in zip(targets, xs, ys)])
    duration = (times[-1] - times[0]) / 1e9
    velocity = travelled[-1] / duration if duration > 0 else 0.0
    return dict(times=times, travelled=travelled, to_target=to_target, duration=duration,
                velocity=velocity, raw_poses=raw_poses)


def expected_stdout(bag_arg, topic, expected, output):
    return [
        'Processing input bag: %s' % bag_arg,
        'Target pose topic: %s' % topic,
        'Chaser turtle statistics:',
        'Covered distance: %.2f TurtleSim units' % expected['travelled'][-1],
        'Average velocity: %.2f TurtleSim units/s' % expected['velocity'],
        'Chase session duration: %.2f s' % expected['duration'],
        'Wrote %d messages to %s' % (2 * len(expected['times']), output),
    ]


def check_processed_bag(path, expected):
    with rosbag.Bag(path) as bag:
        info = bag.get_type_and_topic_info()
        assert set(info.topics) == {'/chaser/pose', '/chaser/status'}
        assert info.topics['/chaser/pose'].msg_type == 'turtlesim/Pose'
        assert info.msg_types['turtlesim/Pose'] == '863b248d5016ca62ea2e895ae5265cf9'
        assert info.topics['/chaser/status'].msg_type == 'lab3_0036465831/ChaserStatus'
        poses = [(t.to_nsec(), raw[1]) for _, raw, t in
                 bag.read_messages(topics=['/chaser/pose'], raw=True)]
        statuses = [(t.to_nsec(), m) for _, m, t in bag.read_messages(topics=['/chaser/status'])]
    assert [t for t, _ in poses] == expected['times']
    assert [data for _, data in poses] == expected['raw_poses']
    assert [t for t, _ in statuses] == expected['times']
    travelled = np.array([m.distance_travelled for _, m in statuses])
    to_target = np.array([m.distance_to_target for _, m in statuses])
    assert travelled[0] == 0.0
    np.testing.assert_allclose(travelled, expected['travelled'], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(to_target, expected['to_target'], rtol=1e-12, atol=1e-12)
    assert np.all(np.diff(travelled) >= 0.0)
    return travelled, to_target


def digest(path):
    with open(path, 'rb') as bag_file:
        return hashlib.sha256(bag_file.read()).hexdigest()


@pytest.fixture(scope='module')
def sessions(tmp_path_factory):
    """One generated recording of each kind, in its own directory."""
    made = {}
    for kind in chase_recording.SESSION_KINDS:
        directory = tmp_path_factory.mktemp(kind)
        made[kind] = generate(directory, kind)
    return made


@pytest.mark.parametrize('kind', chase_recording.SESSION_KINDS)
def test_both_session_kinds_print_and_write_exactly(sessions, kind):
    bag_path = sessions[kind]
    directory, name = os.path.split(bag_path)
    topic = chase_recording.TARGET_TOPICS[kind]
    before = digest(bag_path)
    result = run_script(name, topic, cwd=directory)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ''
    expected = independent_expectation(bag_path, topic)
    output = name[:-len('.bag')] + '_processed.bag'
    assert result.stdout.splitlines() == expected_stdout(name, topic, expected, output)
    travelled, to_target = check_processed_bag(os.path.join(directory, output), expected)
    assert '%.2f' % travelled[-1] == result.stdout.splitlines()[3].split()[2]
    assert to_target[0] == -1.0 and to_target[-1] >= 0.0  # the target comes later
    assert digest(bag_path) == before  # the input is never modified
    assert [f for f in os.listdir(directory) if '.tmp' in f] == []


def test_absolute_and_nested_paths_are_printed_as_given(sessions, tmp_path):
    bag_path = sessions['second_turtle']
    result = run_script(bag_path, '/turtle2/pose', cwd=str(tmp_path))
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == 'Processing input bag: %s' % bag_path
    assert lines[-1].endswith(' messages to %s_processed.bag' % bag_path[:-4])


def test_a_second_run_replaces_the_processed_bag(sessions):
    bag_path = sessions['mouse']
    first = run_script(bag_path, '/mouse/pose')
    output = bag_path[:-4] + '_processed.bag'
    first_digest = digest(output)
    second = run_script(bag_path, '/mouse/pose')
    assert second.returncode == 0 and second.stdout == first.stdout
    assert digest(output) == first_digest  # deterministic


@pytest.mark.parametrize('target_type', chase_recording.TARGET_TYPES[1:])
def test_any_target_type_with_a_position(tmp_path, target_type):
    bag_path = generate(tmp_path, 'mouse', 6, '--target-type', target_type)
    result = run_script(bag_path, '/mouse/pose')
    assert result.returncode == 0, result.stderr
    expected = independent_expectation(bag_path, '/mouse/pose')
    output = bag_path[:-4] + '_processed.bag'
    assert result.stdout.splitlines() == expected_stdout(bag_path, '/mouse/pose', expected,
                                                         output)
    check_processed_bag(output, expected)


@pytest.mark.parametrize('compression', ['bz2', 'lz4'])
def test_compressed_input_gives_the_same_result(tmp_path, compression):
    plain = generate(tmp_path / 'plain', 'second_turtle', 8)
    packed = generate(tmp_path / compression, 'second_turtle', 8, '--compression', compression)
    with rosbag.Bag(packed) as bag:
        assert bag.get_compression_info().compression == compression
    plain_result = run_script(plain, '/turtle2/pose')
    packed_result = run_script(packed, '/turtle2/pose')
    assert packed_result.returncode == 0, packed_result.stderr
    assert packed_result.stdout.splitlines()[1:-1] == plain_result.stdout.splitlines()[1:-1]
    check_processed_bag(packed[:-4] + '_processed.bag',
                        independent_expectation(packed, '/turtle2/pose'))


@pytest.mark.skipif(not os.path.exists(REAL_BAG), reason='the real recording %s is absent '
                    '(only in the development tree)' % REAL_BAG)
def test_real_turtlesim_recording(tmp_path):
    link = tmp_path / 'turtle_tf_chase_2014-03-31.bag'
    link.symlink_to(REAL_BAG)  # the output goes beside the input, not into shared data
    result = run_script(link.name, '/turtle2/pose', cwd=str(tmp_path))
    assert result.returncode == 0, result.stderr
    expected = independent_expectation(REAL_BAG, '/turtle2/pose')
    assert len(expected['times']) == 1344
    assert result.stdout.splitlines() == expected_stdout(
        link.name, '/turtle2/pose', expected, 'turtle_tf_chase_2014-03-31_processed.bag')
    check_processed_bag(str(tmp_path / 'turtle_tf_chase_2014-03-31_processed.bag'), expected)


def test_progress_bar_on_a_terminal_and_stdout_stays_exact(sessions):
    bag_path = sessions['second_turtle']
    plain = run_script(bag_path, '/turtle2/pose')
    master, slave = pty.openpty()
    try:
        result = run_script(bag_path, '/turtle2/pose', stderr=slave)
    finally:
        os.close(slave)
    terminal = b''
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # EIO: the other side is closed
            break
        if not chunk:
            break
        terminal += chunk
    os.close(master)
    assert result.returncode == 0
    assert result.stdout == plain.stdout
    assert b'reading [' in terminal and b'100%' in terminal
    assert plain.stderr == ''  # not a terminal: no progress bar


def test_committed_processed_bags_are_up_to_date(tmp_path):
    with open(os.path.join(REPO, 'mk', 'chase.mk')) as mk:
        text = mk.read()
    seed = re.search(r'^CHASE_SEED := (\d+)$', text, re.M).group(1)
    duration = re.search(r'^CHASE_DURATION := (\d+)$', text, re.M).group(1)
    for kind in chase_recording.SESSION_KINDS:
        raw = subprocess.run([PYTHON, GENERATOR, '--kind', kind, '--seed', seed, '--duration',
                              duration, '--out-dir', str(tmp_path)], stdout=subprocess.PIPE,
                             check=True, universal_newlines=True).stdout.strip()
        assert run_script(raw, chase_recording.TARGET_TOPICS[kind]).returncode == 0
        name = os.path.basename(raw)[:-4] + '_processed.bag'
        committed = os.path.join(REPO, 'bags', name)
        assert os.path.exists(committed), 'run make chase-bags'
        assert digest(committed) == digest(os.path.join(str(tmp_path), name)), \
            'bags/%s is stale: run make chase-bags' % name


# Bad input: one clear line on stderr, no traceback, no partial or clobbered output.

def assert_one_line_error(result, pattern, status=1):
    assert result.returncode == status
    assert result.stdout == ''
    assert 'Traceback' not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert re.search(pattern, lines[0]), lines[0]


@pytest.mark.parametrize('args', [[], ['only_a.bag'], ['a.bag', '/turtle2/pose', 'extra']])
def test_wrong_number_of_arguments(args):
    result = run_script(*args)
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
    assert_one_line_error(run_script(bag_path, '/mouse/pose'), 'a directory of that name')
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
    result = run_script(str(tmp_path / 'nothing.bag'), '/turtle2/pose')
    assert_one_line_error(result, r'error: no such file: .*nothing\.bag')
    assert os.listdir(str(tmp_path)) == []


def test_directory_instead_of_a_bag(tmp_path):
    (tmp_path / 'folder.bag').mkdir()
    assert_one_line_error(run_script(str(tmp_path / 'folder.bag'), '/t'), 'is a directory')


def test_empty_file(tmp_path):
    bag_path = tmp_path / 'empty.bag'
    bag_path.write_bytes(b'')
    output = prepared_output(bag_path)
    assert_one_line_error(run_script(str(bag_path), '/t'), r'empty \(0 bytes\)')
    assert_untouched(output, tmp_path)


def test_not_a_bag(tmp_path):
    bag_path = tmp_path / 'notes.bag'
    bag_path.write_text('these are my notes, not a recording\n' * 50)
    output = prepared_output(bag_path)
    assert_one_line_error(run_script(str(bag_path), '/t'), r'notes\.bag is not a bag file')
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
    result = run_script(str(killed), '/turtle2/pose')
    assert result.returncode == 0, result.stderr
    warnings = result.stderr.splitlines()
    assert len(warnings) == 2, result.stderr  # the bag's, and the absent target topic's
    assert re.match(r'process_turtle_chase.py: warning: .*killed\.bag has no index \(its '
                    r'recorder was stopped before it closed the bag\): read 300 messages',
                    warnings[0])
    assert result.stdout.splitlines()[3] == 'Covered distance: 2.99 TurtleSim units'
    assert digest(str(killed)) == before  # read, never repaired in place


def test_bag_without_the_chaser_pose(tmp_path):
    bag_path = write_bag(tmp_path / 'no_chaser.bag',
                         [('/turtle2/pose', chaser_pose(1, 1), 100 + i) for i in range(5)])
    output = prepared_output(bag_path)
    result = run_script(bag_path, '/turtle2/pose')
    assert_one_line_error(result, r'has no /turtle1/pose messages.*topics in it: /turtle2/pose')
    assert_untouched(output, tmp_path)


def test_target_of_a_type_without_a_position(tmp_path):
    bag_path = write_bag(tmp_path / 'twist.bag',
                         [('/turtle1/pose', chaser_pose(1, 1), 100),
                          ('/turtle1/cmd_vel', Twist(), 100.5),
                          ('/turtle1/pose', chaser_pose(2, 1), 101)])
    output = prepared_output(bag_path)
    result = run_script(bag_path, '/turtle1/cmd_vel')
    assert_one_line_error(result, 'geometry_msgs/Twist, which has no x and y')
    assert_untouched(output, tmp_path)


def test_target_type_with_a_broken_definition(tmp_path):
    bag_path = str(tmp_path / 'broken.bag')
    with rosbag.Bag(bag_path, 'w') as bag:
        bag.write('/turtle1/pose', chaser_pose(1, 1), genpy.Time(100))
        bag.write('/target', chaser_pose(2, 2), genpy.Time(101), connection_header={
            'topic': '/target', 'type': 'turtlesim/Pose', 'md5sum': chase_recording.POSE_MD5SUM,
            'message_definition': 'this is no message definition'})
    output = prepared_output(bag_path)
    assert_one_line_error(run_script(bag_path, '/target'),
                          'cannot decode the type turtlesim/Pose of topic /target')
    assert_untouched(output, tmp_path)


def test_damaged_bag_leaves_no_output(tmp_path, sessions):
    bag_path = tmp_path / 'damaged.bag'
    subprocess.run([PYTHON, GENERATOR, '--kind', 'second_turtle', '--seed', '9', '--duration',
                    '8', '--out-dir', str(tmp_path / 'src'), '--compression', 'bz2'], check=True,
                   stdout=subprocess.PIPE)
    source = os.path.join(str(tmp_path / 'src'), os.listdir(str(tmp_path / 'src'))[0])
    shutil.copyfile(source, str(bag_path))
    with rosbag.Bag(str(bag_path)) as bag:
        header = bag._chunk_headers[bag._chunks[-1].pos]
    with open(str(bag_path), 'r+b') as bag_file:
        bag_file.seek(header.data_pos + header.compressed_size // 2)
        bag_file.write(b'\xff' * 256)
    output = prepared_output(bag_path)
    assert_one_line_error(run_script(str(bag_path), '/turtle2/pose'),
                          r'damaged\.bag is damaged: the bz2 chunk at byte \d+ '
                          r'(does not decompress|decompresses to)')
    assert_untouched(output, tmp_path)


def test_target_topic_absent_warns_and_every_status_is_minus_one(sessions, tmp_path):
    bag_path = str(tmp_path / 'chase.bag')
    shutil.copyfile(sessions['second_turtle'], bag_path)
    result = run_script(bag_path, '/turtle3/pose')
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
    result = run_script(bag_path, '/turtle2/pose')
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
    result = run_script(bag_path, 'turtle2/pose')  # a relative topic name works too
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


if __name__ == '__main__':
    sys.exit(pytest.main([__file__]))
