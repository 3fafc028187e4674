"""process_turtle_chase.py run as a user runs it, and what it must print and write.

Test plumbing for test/unit/package/test_process_turtle_chase*.py and the plot's tests: the
script run as its executable or its main() in this process, and the expected statistics
and statuses computed independently, with rosbag's own reader and numpy.
"""
import hashlib
import io
import math
import os
import subprocess

import numpy as np
import rosbag

from lab3_testing.in_process import run_main
from lab3_testing.paths import REAL_DATA, REPO

SCRIPT = os.path.join(REPO, 'scripts', 'process_turtle_chase.py')
REAL_BAG = os.path.join(REAL_DATA, 'turtle_tf_chase_2014-03-31.bag')
SESSION_SECONDS = '20'


def run_script(*args, cwd=None):
    """Run the script as a user does: the executable itself, in the sourced environment."""
    return subprocess.run([SCRIPT] + list(args), cwd=cwd, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, universal_newlines=True, timeout=120)


def run_chase(*args, cwd=None):
    """The script's main() on ``args`` in this process (lab3_testing.in_process): a
    CompletedProcess, as run_script gives."""
    import process_turtle_chase  # scripts/ is on the path (test/conftest.py)
    return run_main(process_turtle_chase.main, args, cwd=cwd)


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
