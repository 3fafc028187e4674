"""The answer sheet on bags no one here made: what it says must be what the tools show.

Each bag is written here; the references are rosbag's own reading of the header (what
``rostopic echo`` prints), tf's ``euler_from_quaternion`` (the RPY that ``tf_echo``
prints) and the shell's own word splitting (``shlex``) of every command line.
"""
import math
import re
import shlex

import pytest
import rosbag
import rospy
from genpy.dynamic import generate_dynamic
from tf2_msgs.msg import TFMessage

from lab3_0036465831.ros_io.msgs import connection_header, laser_scan, planar_transform
from lab3_testing.compiled_ros import module

answers = module('lab3_0036465831.reporting.answers')
bag_facts = module('lab3_0036465831.reporting.bag_facts')
transformations = module('tf.transformations')

# tf1's message type: tf2_msgs/TFMessage's fields and md5sum under the old name.
TF1_MESSAGE = generate_dynamic('tf/tfMessage', TFMessage._full_text)['tf/tfMessage']
JMBAG = '0036465801'  # j = 101
SCANS = 110


def _transform(stamp, parent, child, translation, rotation=(0.0, 0.0, 0.0, 1.0)):
    transform = planar_transform(rospy.Time.from_sec(stamp), parent, child, *translation,
                                 0.0)
    q = transform.transform.rotation
    q.x, q.y, q.z, q.w = rotation
    return transform


def _robot_bag(path, world='map', base='base_link', laser='laser', header_laser=None,
               mount_rotation=(0.0, 0.0, 0.0, 1.0), tf_class=TFMessage):
    """world -> base moving on /tf at 10 Hz, base -> laser on /tf_static, SCANS scans."""
    with rosbag.Bag(path, 'w') as bag:
        start = 50.0
        bag.write('/tf_static', tf_class(transforms=[
            _transform(start, base, laser, (0.1, -0.05, 0.3), mount_rotation)]),
            rospy.Time.from_sec(start))
        for tick in range(SCANS):
            stamp = start + 0.1 * tick
            bag.write('/tf', tf_class(transforms=[
                _transform(stamp, world, base, (0.05 * tick, 0.0, 0.0))]),
                rospy.Time.from_sec(stamp))
            scan = laser_scan(rospy.Time.from_sec(stamp), header_laser or laser, [1.0] * 30,
                              -1.0, 0.05, 0.1, 10.0)
            bag.write('/scan', scan, rospy.Time.from_sec(stamp))


def _tf_chain_bag(path, position_of, beams=30):
    """map -> base_link at position_of(tick) and base_link -> laser, both on /tf at 10 Hz,
    SCANS scans of ``beams`` ranges."""
    with rosbag.Bag(path, 'w') as bag:
        for tick in range(SCANS):
            stamp = 50.0 + 0.1 * tick
            bag.write('/tf', TFMessage(transforms=[
                _transform(stamp, 'map', 'base_link', position_of(tick)),
                _transform(stamp, 'base_link', 'laser', (0.1, 0.0, 0.2))]),
                rospy.Time.from_sec(stamp))
            bag.write('/scan', laser_scan(rospy.Time.from_sec(stamp), 'laser', [1.0] * beams,
                                          -1.0, 0.004, 0.1, 10.0), rospy.Time.from_sec(stamp))


def _sheet(path):
    facts = bag_facts.read_bag_facts(path, answers.j_of(JMBAG))
    return answers.render('lab3_' + JMBAG, JMBAG, facts, bag_facts.stage_conventions(),
                          'the conventions')


def _header_frame_id(path):
    """The frame id of the first scan as rosbag reads it (rostopic echo prints this)."""
    with rosbag.Bag(path) as bag:
        for _, scan, _ in bag.read_messages(topics=['/scan']):
            return scan.header.frame_id


def _commands(text):
    """Every line inside the sheet's ``` blocks."""
    return re.findall(r'```\n(.*?)\n```', text, re.S)


def test_tf1_scan_frame_id_is_answered_as_the_header_has_it(tmp_path):
    """Task 3 h) asks for the header's frame id: a tf1-era '/laser' stays '/laser'."""
    path = str(tmp_path / 'old_robot.bag')
    _robot_bag(path, '/map', '/base_link', '/laser', tf_class=TF1_MESSAGE)
    text = _sheet(path)
    header = _header_frame_id(path)
    assert header == '/laser'
    section = text.split('### h) The frame id of the LaserScan messages')[1]
    assert section.split('\n\n')[1].startswith('`%s`' % header)
    # tf names the frame without the slash: the tree and tf_echo keep that name.
    assert 'rosrun tf tf_echo base_link laser' in text


def test_scan_frame_id_without_slash_is_unchanged(tmp_path):
    path = str(tmp_path / 'robot.bag')
    _robot_bag(path)
    section = _sheet(path).split('### h) The frame id of the LaserScan messages')[1]
    assert section.split('\n\n')[1] == '`laser`, examined with'


@pytest.mark.parametrize('rpy', [(math.pi, 0.0, 0.0), (math.pi, 0.0, 0.5),
                                 (0.1, -0.2, 0.7), (0.0, math.pi / 2 - 1e-3, -2.0)])
def test_rolled_or_pitched_mount_has_the_rpy_tf_echo_shows(tmp_path, rpy):
    """A laser mounted upside down (roll pi) or tilted: its yaw is not 2 atan2(z, w)."""
    path = str(tmp_path / 'upside_down.bag')
    rotation = tuple(transformations.quaternion_from_euler(*rpy))
    _robot_bag(path, mount_rotation=rotation)
    line = next(line for line in _sheet(path).splitlines()
                if line.startswith('- Rotation quaternion'))
    shown = re.search(r'\(roll (\S+), pitch (\S+), yaw (\S+) degrees\)', line)
    assert shown, line
    expected = [math.degrees(angle) for angle in transformations.euler_from_quaternion(rotation)]
    assert [float(value) for value in shown.groups()] == pytest.approx(expected, abs=1e-6)


def test_yaw_only_mount_keeps_the_assignments_yaw(tmp_path):
    path = str(tmp_path / 'robot.bag')
    _robot_bag(path, mount_rotation=(0.0, 0.0, math.sin(0.35), math.cos(0.35)))
    line = next(line for line in _sheet(path).splitlines()
                if line.startswith('- Rotation quaternion'))
    assert line.endswith('(yaw %r degrees)' % round(math.degrees(0.7), 9))


def test_command_lines_keep_odd_names_whole_in_the_shell(tmp_path):
    """Frames and a bag named with spaces, quotes and shell characters: one word each."""
    world, base, laser = 'wörld map', 'base "link"', "laser's $front&(1)"
    path = str(tmp_path / 'my robot (1).bag')
    _robot_bag(path, world, base, laser)
    text = _sheet(path)
    words = [shlex.split(line) for block in _commands(text) for line in block.splitlines()]
    assert ['rosbag', 'play', '--clock', 'my robot (1).bag'] in words
    assert ['rostopic', 'echo', '-b', 'my robot (1).bag', '-n', '101',
            '/scan/angle_min'] in words
    assert ['rosrun', 'lab3_' + JMBAG, 'trajectory_visualization.py',
            '_fixed_frame_id:=' + world, '_robot_frame_id:=' + base] in words
    assert ['rosrun', 'lab3_' + JMBAG, 'laserscan_to_points.py', 'scan:=/scan',
            '_fixed_frame_id:=' + world] in words
    tf_echo = re.search(r'`(rosrun tf tf_echo [^`]*)` shows it', text).group(1)
    assert shlex.split(tf_echo) == ['rosrun', 'tf', 'tf_echo', base, laser]
    # The plain names read as before.
    assert '- Root (world) frame: `%s`' % world in text


def _still_then_moving_bag(path, latched):
    """/tf_static written first (latched or not), the robot still for 3 s, then moving."""
    with rosbag.Bag(path, 'w') as bag:
        start = 50.0
        header = connection_header('/tf_static', TFMessage, '/static_publisher',
                                   latching=latched)
        bag.write('/tf_static', TFMessage(transforms=[
            _transform(start, 'base_link', 'laser', (0.1, 0.0, 0.3))]),
            rospy.Time.from_sec(start), connection_header=header)
        for tick in range(SCANS):
            stamp = start + 0.1 * tick
            x = max(0.0, 0.1 * tick - 3.0)
            bag.write('/tf', TFMessage(transforms=[_transform(stamp, 'map', 'base_link',
                                                              (x, 0.0, 0.0))]),
                      rospy.Time.from_sec(stamp))
            bag.write('/scan', laser_scan(rospy.Time.from_sec(stamp), 'laser', [1.0] * 30,
                                          -1.0, 0.05, 0.1, 10.0), rospy.Time.from_sec(stamp))


def _latching_of(path):
    """What rosbag play reads to decide whether to re-latch /tf_static."""
    with rosbag.Bag(path) as bag:
        return {connection.header.get('latching') for connection in bag._get_connections()
                if connection.topic == '/tf_static'}


def test_unlatched_tf_static_is_not_skipped_by_the_start_option(tmp_path):
    """rosbag play --start drops a /tf_static that is not latched (measured: every scan
    then fails with 'Tf exception: "laser" ... does not exist'): the sheet says so."""
    path = str(tmp_path / 'unlatched.bag')
    _still_then_moving_bag(path, latched=False)
    assert _latching_of(path) == {b'0'}
    text = _sheet(path)
    assert 'rosbag play --clock --start 3 unlatched.bag' in text
    note = next(line for line in text.splitlines() if 'not latched' in line)
    assert '`--start`' in note and '`base_link -> laser`' in note
    assert 'rosbag play --clock unlatched.bag' in text


def test_latched_tf_static_needs_no_note(tmp_path):
    path = str(tmp_path / 'latched.bag')
    _still_then_moving_bag(path, latched=True)
    assert _latching_of(path) == {b'1'}
    assert 'not latched' not in _sheet(path)


def test_a_robot_that_never_moves_is_played_from_the_start(tmp_path):
    """Skipping the 'still' time of a robot that never moves would skip the whole bag."""
    path = str(tmp_path / 'parked.bag')
    _tf_chain_bag(path, lambda tick: (1.0, 2.0, 0.0))
    text = _sheet(path)
    assert 'rosbag play --clock --start 0 parked.bag' in text
    assert 'The robot does not move in parked.bag (11 s long): play it from the start' in text
    assert 'stands still' not in text


def test_index_j_past_the_last_measurement_is_said(tmp_path):
    """30 beams, j = 101: the sheet must not let the angle pass for a measurement's."""
    path = str(tmp_path / 'short_scans.bag')
    _robot_bag(path)
    text = _sheet(path)
    assert 'Each scan has 30 measurements (indices 0 to 29).' in text
    assert 'Index j = 101 is past the last one: these scans have no measurement j' in text


def test_index_j_within_the_scan_needs_no_note(tmp_path):
    """1081 beams (the FER bag's count), j = 101: a measurement j exists."""
    path = str(tmp_path / 'long_scans.bag')
    _tf_chain_bag(path, lambda tick: (0.05 * tick, 0.0, 0.0), beams=1081)
    text = _sheet(path)
    assert 'Each scan has 1081 measurements (indices 0 to 1080).' in text
    assert 'past the last one' not in text
