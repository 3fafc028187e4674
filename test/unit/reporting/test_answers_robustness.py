"""answers and make_answers.py on bags unlike the FER one: tf1-era, long chains, lasers."""
import math

import numpy as np
import pytest
import rosbag
import rospy
from genpy.dynamic import generate_dynamic
from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage

from lab3_0036465831.errors import Lab3Error
from lab3_testing.compiled_ros import module

answers = module('lab3_0036465831.reporting.answers')
bag_facts = module('lab3_0036465831.reporting.bag_facts')
# tools/ is on the path (conftest.py): these tests drive the tool's main.
make_answers = module('make_answers')
tf2_ros = module('tf2_ros')

# tf1's message: the same fields and md5sum as tf2_msgs/TFMessage, another type name.
TF1_MESSAGE = generate_dynamic('tf/tfMessage', TFMessage._full_text)['tf/tfMessage']
START = 500.0


def _quaternion(roll, pitch, yaw):
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def _transform(stamp, parent, child, translation, rotation):
    transform = TransformStamped()
    transform.header.stamp = rospy.Time.from_sec(stamp)
    transform.header.frame_id = parent
    transform.child_frame_id = child
    (transform.transform.translation.x, transform.transform.translation.y,
     transform.transform.translation.z) = translation
    (transform.transform.rotation.x, transform.transform.rotation.y,
     transform.transform.rotation.z, transform.transform.rotation.w) = rotation
    return transform


def _scan(stamp, frame, beams=20):
    scan = LaserScan()
    scan.header.stamp = rospy.Time.from_sec(stamp)
    scan.header.frame_id = frame
    scan.angle_min = -1.5
    scan.angle_increment = 3.0 / (beams - 1)
    scan.angle_max = 1.5
    scan.range_min = 0.1
    scan.range_max = 20.0
    scan.ranges = [2.0] * beams
    return scan


# A tf1-era robot: /map -> /odom (2 Hz) -> /base_footprint (20 Hz, moving after 2 s) ->
# /base_link (identity) -> /laser_mount -> /base_laser, the last three fixed, repeated
# on /tf at 10 Hz (tf1 had no /tf_static), every id with a leading '/'.
MOUNT = ((0.2, -0.1, 0.3), _quaternion(0.1, -0.2, 0.7))
LASER = ((0.05, 0.02, 0.1), _quaternion(math.pi, 0.0, -2.0))


def _tf1_bag(path, compression='bz2', scans=150, extra_scan_topic=None):
    with rosbag.Bag(path, 'w', compression=compression, chunk_threshold=2048) as bag:
        for tick in range(scans):
            stamp = START + 0.05 * tick
            transforms = [_transform(stamp, '/odom', '/base_footprint',
                                     (max(0.0, stamp - START - 2.0), 0.0, 0.0),
                                     _quaternion(0, 0, 0.1 * max(0.0, stamp - START - 2.0)))]
            if tick % 10 == 0:
                transforms.append(_transform(stamp, '/map', '/odom', (1.0, 2.0, 0.0),
                                             _quaternion(0, 0, 0.3)))
            bag.write('/tf', TF1_MESSAGE(transforms=transforms), rospy.Time.from_sec(stamp))
            if tick % 2 == 0:
                fixed = [_transform(stamp, '/base_footprint', '/base_link', (0, 0, 0),
                                    (0, 0, 0, 1)),
                         _transform(stamp, '/base_link', '/laser_mount', *MOUNT),
                         _transform(stamp, '/laser_mount', '/base_laser', *LASER)]
                bag.write('/tf', TF1_MESSAGE(transforms=fixed), rospy.Time.from_sec(stamp))
            # Scans stamped slightly after the last tf.
            bag.write('/base_scan', _scan(stamp + 0.01, '/base_laser'),
                      rospy.Time.from_sec(stamp + 0.01))
            if extra_scan_topic:
                bag.write(extra_scan_topic, _scan(stamp + 0.02, '/base_laser', beams=40),
                          rospy.Time.from_sec(stamp + 0.02))


def _tf2_mount():
    """The base_link -> base_laser transform as tf2 composes it."""
    core = tf2_ros.BufferCore()
    core.set_transform_static(_transform(0, 'base_link', 'laser_mount', *MOUNT), 'test')
    core.set_transform_static(_transform(0, 'laser_mount', 'base_laser', *LASER), 'test')
    transform = core.lookup_transform_core('base_link', 'base_laser', rospy.Time()).transform
    return ((transform.translation.x, transform.translation.y, transform.translation.z),
            (transform.rotation.x, transform.rotation.y, transform.rotation.z,
             transform.rotation.w))


@pytest.mark.parametrize('compression', ['bz2', 'lz4'])
def test_tf1_era_bag_with_a_long_chain(tmp_path, compression):
    path = str(tmp_path / 'old_robot.bag')
    _tf1_bag(path, compression)
    facts = bag_facts.read_bag_facts(path, 131)
    assert facts.scan_frame == 'base_laser'  # the header's '/base_laser'
    assert facts.root == 'map'
    assert facts.robot_frame == 'base_link'
    assert facts.chain('base_laser') == ['map', 'odom', 'base_footprint', 'base_link',
                                         'laser_mount', 'base_laser']
    # Standing still until base_footprint moves at 2 s (not the fixed edges' 7.5 s).
    assert facts.still_seconds == pytest.approx(2.05)
    out = tmp_path / 'answers.md'
    text = make_answers.make(path, str(out), jmbag='0036465831')
    assert '_fixed_frame_id:=map _robot_frame_id:=base_link\n' in text
    assert '`base_link -> base_laser`, the composition of the fixed transforms' in text
    assert 'laserscan_to_points.py scan:=/base_scan\n' in text
    assert 'rosbag play --clock --start 2 old_robot.bag' in text
    assert '`/base_laser` (tf2 names this frame `base_laser`' in text  # as the header has it
    translation, rotation = _tf2_mount()
    line = next(line for line in text.splitlines() if line.startswith('- Translation'))
    values = [float(v) for v in line.split(': ')[1].strip('()').split(', ')]
    assert values == pytest.approx(translation, abs=1e-12)
    line = next(line for line in text.splitlines() if line.startswith('- Rotation'))
    values = [float(v) for v in line.split(': ')[1].split(') ')[0].strip('(').split(', ')]
    sign = 1.0 if np.dot(values, rotation) > 0 else -1.0
    assert [sign * v for v in values] == pytest.approx(rotation, abs=1e-12)


def _mount_on_tf_bag(path, mount_at):
    """14 s of a robot driving in odom, its laser mount (``mount_at(tick)``) on /tf only."""
    with rosbag.Bag(path, 'w') as bag:
        for tick in range(140):
            stamp = START + 0.1 * tick
            bag.write('/tf', TFMessage([
                _transform(stamp, 'odom', 'base_link', (0.01 * tick, 0, 0), (0, 0, 0, 1)),
                _transform(stamp, 'base_link', 'laser', *mount_at(tick))]),
                rospy.Time.from_sec(stamp))
            bag.write('/scan', _scan(stamp, 'laser'), rospy.Time.from_sec(stamp))
    return path


def test_mount_constant_on_tf_alone(tmp_path):
    """A fixed laser mount published on /tf only, as stageros and tf1 robots do."""
    path = _mount_on_tf_bag(str(tmp_path / 'plain.bag'), lambda tick: MOUNT)
    text = make_answers.make(path, str(tmp_path / 'answers.md'), jmbag='0036465831')
    assert '`base_link -> laser`, published on `/tf` (the same values in every message)' in text
    assert '- Translation (x, y, z) [m]: (0.2, -0.1, 0.3)' in text


def test_moving_laser_mount_is_refused(tmp_path):
    path = _mount_on_tf_bag(str(tmp_path / 'moving.bag'),
                            lambda tick: ((0, 0, 0), _quaternion(0, 0, 0.01 * tick)))
    with pytest.raises(Lab3Error, match='neither on /tf_static nor constant on /tf'):
        make_answers.make(path, str(tmp_path / 'answers.md'), jmbag='0036465831')
    assert not (tmp_path / 'answers.md').exists()


def test_several_laser_topics_need_scan_topic(tmp_path, capsys):
    path = str(tmp_path / 'two.bag')
    _tf1_bag(path, 'none', extra_scan_topic='/scan_rear')
    tool = make_answers
    out = str(tmp_path / 'answers.md')
    assert tool.main(['--bag', path, '--output', out, '--jmbag', '0036465831']) == 1
    error = capsys.readouterr().err
    assert '2 LaserScan topics (/base_scan, /scan_rear)' in error and '--scan-topic' in error
    assert error.count('\n') == 1
    assert tool.main(['--bag', path, '--output', out, '--jmbag', '0036465831',
                      '--scan-topic', 'scan_rear']) == 0
    with open(out) as stream:
        text = stream.read()
    assert 'laserscan_to_points.py scan:=/scan_rear\n' in text
    assert 'it is the one asked for of its 2 `sensor_msgs/LaserScan` topics' in text
    assert '- Each scan has 40 measurements' in text
    assert tool.main(['--bag', path, '--output', out, '--jmbag', '0036465831',
                      '--scan-topic', '/nope']) == 1
    assert 'has no topic /nope; its LaserScan topics' in capsys.readouterr().err


@pytest.mark.parametrize('seed', range(5))
def test_compose_matches_tf2(seed):
    rng = np.random.default_rng(seed)
    first = (tuple(rng.uniform(-2, 2, 3)), _quaternion(*rng.uniform(-3, 3, 3)))
    second = (tuple(rng.uniform(-2, 2, 3)), _quaternion(*rng.uniform(-3, 3, 3)))
    core = tf2_ros.BufferCore()
    core.set_transform_static(_transform(0, 'a', 'b', *first), 'test')
    core.set_transform_static(_transform(0, 'b', 'c', *second), 'test')
    expected = core.lookup_transform_core('a', 'c', rospy.Time()).transform
    composed = answers._compose(answers.Transform(*first), answers.Transform(*second))
    assert composed.translation == pytest.approx(
        (expected.translation.x, expected.translation.y, expected.translation.z), abs=1e-12)
    rotation = (expected.rotation.x, expected.rotation.y, expected.rotation.z,
                expected.rotation.w)
    sign = 1.0 if np.dot(composed.rotation, rotation) > 0 else -1.0
    assert [sign * v for v in composed.rotation] == pytest.approx(rotation, abs=1e-12)


def test_unconnected_trees_beside_the_lasers(tmp_path):
    """A real robot's bag with frames outside the laser's tree (here a camera rig)."""
    path = str(tmp_path / 'extras.bag')
    with rosbag.Bag(path, 'w') as bag:
        stamp = rospy.Time.from_sec(START)
        bag.write('/tf_static', TFMessage([_transform(START, 'base_link', 'laser', *MOUNT),
                                           _transform(START, 'rig', 'camera', *LASER)]), stamp)
        for tick in range(140):
            stamp = START + 0.1 * tick
            bag.write('/tf', TFMessage([
                _transform(stamp, 'map', 'base_link', (0.01 * tick, 0, 0), (0, 0, 0, 1)),
                _transform(stamp, 'camera', 'camera_optical', (0, 0, 0), (0, 0, 0, 1))]),
                rospy.Time.from_sec(stamp))
            bag.write('/scan', _scan(stamp, 'laser'), rospy.Time.from_sec(stamp))
    text = make_answers.make(path, str(tmp_path / 'answers.md'), jmbag='0036465831')
    assert '- Frames in the tree: `map`, `base_link`, `laser`\n' in text
    assert '- Root (world) frame: `map`\n' in text
    assert '- Leaf frame (no children): `laser`\n' in text
    assert ('- Unconnected to it (other trees in the bag): `rig`, `camera`, `camera_optical`\n'
            in text)
    assert '_fixed_frame_id:=map _robot_frame_id:=base_link\n' in text


def test_scan_topic_named_either_way(tmp_path):
    """A bag whose topic lacks the leading slash (written by a script, not a recorder)."""
    path = str(tmp_path / 'noslash.bag')
    with rosbag.Bag(path, 'w') as bag:
        stamp = rospy.Time.from_sec(START)
        bag.write('/tf_static', TFMessage([_transform(START, 'base_link', 'laser', *MOUNT)]),
                  stamp)
        for tick in range(140):
            stamp = rospy.Time.from_sec(START + 0.1 * tick)
            bag.write('/tf', TFMessage([_transform(START + 0.1 * tick, 'map', 'base_link',
                                                   (0.01 * tick, 0, 0), (0, 0, 0, 1))]), stamp)
            bag.write('front_scan', _scan(START + 0.1 * tick, 'laser'), stamp)
            bag.write('/rear_scan', _scan(START + 0.1 * tick, 'laser'), stamp)
    for given in ('front_scan', '/front_scan'):
        facts = bag_facts.read_bag_facts(path, 131, given)
        assert facts.scan_topic == 'front_scan'
    assert bag_facts.read_bag_facts(path, 131, 'rear_scan').scan_topic == '/rear_scan'
