"""answers and tools/make_answers.py: the answer sheet's values against the bags themselves."""
import math
import os
import re

import numpy as np
import pytest
import rosbag
import rospy
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io import bagio
from lab3_0036465831.ros_io.msgs import planar_transform
from lab3_testing.bags import drop_index
from lab3_testing.compiled_ros import module
from lab3_testing.paths import REPO as TOP

# tools/ is on the path (conftest.py): these tests drive the tool's main.

answers = module('lab3_0036465831.reporting.answers')
bag_facts = module('lab3_0036465831.reporting.bag_facts')
make_answers = module('make_answers')


def _transform(stamp, parent, child, x, y, z, yaw):
    return planar_transform(stamp, parent, child, x, y, z, yaw)


def _scan(stamp, frame, angle_min, increment, beams=50):
    scan = LaserScan()
    scan.header.stamp = stamp
    scan.header.frame_id = frame
    scan.angle_min = angle_min
    scan.angle_increment = increment
    scan.angle_max = angle_min + (beams - 1) * increment
    scan.range_max = 10.0
    scan.ranges = [1.0] * beams
    return scan


def _small_robot_bag(path, scans=200, scan_topic='/front_laser', extra_scan_topic=None):
    """A robot bag unlike the FER one: world -> robot -> lidar, still for 3.5 s."""
    start = 1000.0
    with rosbag.Bag(path, 'w') as bag:
        stamp = rospy.Time.from_sec(start)
        mount = _transform(stamp, 'robot', 'lidar', 0.1, -0.2, 0.3, math.pi / 2)
        bag.write('/tf_static', TFMessage([mount]), stamp)
        for index in range(scans):
            seconds = start + 0.05 * index
            stamp = rospy.Time.from_sec(seconds)
            x = max(0.0, seconds - start - 3.5)
            bag.write('/tf', TFMessage([_transform(stamp, 'world', 'robot', x, 0, 0, 0)]), stamp)
            bag.write(scan_topic, _scan(stamp, 'lidar', -1.0, 0.01), stamp)
            if extra_scan_topic:
                bag.write(extra_scan_topic, _scan(stamp, 'lidar', -1.0, 0.01), stamp)


def _stage_bag(path):
    """A recording like stageros's: /tf in three messages per step, base_scan."""
    with rosbag.Bag(path, 'w') as bag:
        for index in range(20):
            stamp = rospy.Time.from_sec(10.0 + 0.1 * index)
            for parent, child, x in (('odom', 'base_footprint', 0.01 * index),
                                     ('base_footprint', 'base_link', 0.0),
                                     ('base_link', 'base_laser_link', 0.05)):
                bag.write('/tf', TFMessage([_transform(stamp, parent, child, x, 0, 0, 0)]),
                          stamp)
            bag.write('/base_scan', _scan(stamp, 'base_laser_link', -2.35, 0.0043), stamp)


def test_j_and_jmbag():
    assert answers.jmbag_from_package('lab3_0036465831') == '0036465831'
    assert answers.j_of('0036465831') == 131
    assert answers.j_of('0012345600') == 100
    with pytest.raises(Lab3Error, match='not lab3_<JMBAG>'):
        answers.jmbag_from_package('lab2_0036465831x')
    with pytest.raises(Lab3Error, match='must be exactly 10 digits'):
        answers.j_of('abc')


def test_package_name_from_the_package_xml():
    assert answers.package_name(os.path.join(TOP, 'package.xml')).startswith('lab3_')


def test_sheet_of_a_different_robot_bag(tmp_path):
    bag_path = str(tmp_path / 'robot.bag')
    _small_robot_bag(bag_path)
    stage_path = str(tmp_path / 'stage_exploration_1.bag')
    _stage_bag(stage_path)
    out = str(tmp_path / 'answers.md')
    text = make_answers.make(bag_path, out, jmbag='0012345699', stage_bag=stage_path)
    with open(out) as stream:
        assert stream.read() == text
    increment = float(np.float32(0.01))  # LaserScan angles are float32
    assert 'j = last two digits + 100 = 99 + 100 = **199**' in text
    assert '- Root (world) frame: `world`' in text
    assert '- Its child frame: `robot`' in text
    assert '- Leaf frame (no children): `lidar`' in text
    assert '- Translation (x, y, z) [m]: (0.1, -0.2, 0.3)' in text
    rotation = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))
    assert '- Rotation quaternion (x, y, z, w): (%s) (yaw 90.0 degrees)' % ', '.join(
        repr(v) for v in rotation) in text
    assert 'rostopic echo -b robot.bag -n 199 /front_laser/angle_min\n' in text
    assert '- angle_min = -1.0 rad' in text
    assert '- angle_increment = %r rad' % increment in text
    assert '= %r rad' % (-1.0 + 199 * increment) in text
    assert 'rosbag play --clock --start 3 robot.bag' in text
    assert 'trajectory_visualization.py _fixed_frame_id:=world _robot_frame_id:=robot\n' in text
    assert 'laserscan_to_points.py scan:=/front_laser\n' in text
    assert 'rostopic echo -b robot.bag -n 1 /front_laser/header/frame_id' in text
    assert '`lidar`, examined with' in text
    # Stage, read from the recording: root odom, robot = the laser's parent, base_scan.
    assert 'trajectory_visualization.py _fixed_frame_id:=odom _robot_frame_id:=base_link\n' \
        in text
    assert 'laserscan_to_points.py scan:=base_scan\n' in text
    assert ('laserscan_to_points.py scan:=base_scan _fixed_frame_id:=odom '
            '_accumulate_points:=true _accumulate_every_n:=1') in text
    assert 'rosbag record -o stage_exploration /tf /base_scan' in text
    assert 'the Stage answers from `stage_exploration_1.bag`' in text
    # Task 2 a): the picture of the tree, the script that draws it, its edges.
    assert '\n![The tf tree of robot.bag](tf_tree_fer.png)\n' in text
    assert 'bag_tf_tree.py robot.bag -o tf_tree_fer.png\n' in text
    # 200 transforms 0.05 s apart, all within tf2's 10 s: 200 over 9.95 s.
    assert ('| `world -> robot` | `no recorded authority` | %.3f Hz | 9.950 s | 200 |'
            % (200 / 9.95)) in text
    assert ('| `robot -> lidar` | `no recorded authority` | static (`/tf_static`) | - | 1 |'
            in text)
    assert '![The tf tree of the Stage recording](tf_tree_stage.png)' in text


@pytest.fixture(scope='module')
def fer_bag(fer_bag_path, tmp_path_factory):
    """A freshly generated FER bag (named as the course's) and its sheet."""
    path = fer_bag_path
    out = str(tmp_path_factory.mktemp('answers') / 'answers.md')
    assert make_answers.main(['--bag', path, '--output', out]) == 0
    with open(out) as stream:
        return path, stream.read()


def test_sheet_values_match_the_fer_bag_read_independently(fer_bag):
    path, text = fer_bag
    package = answers.package_name(os.path.join(TOP, 'package.xml'))
    j = int(package[-2:]) + 100
    with rosbag.Bag(path) as bag:
        static = next(bag.read_messages(topics=['/tf_static']))[1].transforms[0]
        scans = [m for _, m, _ in bag.read_messages(topics=['/scan_front'])][:j]
        first_tf = next(bag.read_messages(topics=['/tf']))[1].transforms[0]
    assert (first_tf.header.frame_id, first_tf.child_frame_id) == ('map', 'base_link')
    assert (static.header.frame_id, static.child_frame_id) == ('base_link', 'laser')
    translation = static.transform.translation
    rotation = static.transform.rotation
    assert '- Translation (x, y, z) [m]: (%r, %r, %r)' % (
        translation.x, translation.y, translation.z) in text
    assert '- Rotation quaternion (x, y, z, w): (%r, %r, %r, %r)' % (
        rotation.x, rotation.y, rotation.z, rotation.w) in text
    assert '- Frames in the tree: `map`, `base_link`, `laser`' in text
    assert '- Root (world) frame: `map`' in text
    assert '- Leaf frame (no children): `laser`' in text
    assert ('rostopic echo -b fer-bc-ground-floor.bag -n %d /scan_front/angle_min\n' % j) in text
    assert '- angle_min = %r rad' % scans[0].angle_min in text
    assert '- angle_increment = %r rad' % scans[0].angle_increment in text
    assert all(s.angle_min == scans[0].angle_min for s in scans)
    angle_j = scans[0].angle_min + j * scans[0].angle_increment
    assert '= %r rad' % angle_j in text
    assert angle_j == pytest.approx(math.radians(-135 + 0.25 * j), abs=1e-5)
    assert '`%s`, examined with' % scans[0].header.frame_id in text
    assert 'rosbag play --clock --start 25 fer-bc-ground-floor.bag' in text
    run = 'rosrun %s ' % package
    for line in (
            'trajectory_visualization.py _fixed_frame_id:=map _robot_frame_id:=base_link',
            'trajectory_visualization.py _fixed_frame_id:=odom _robot_frame_id:=base_link',
            'laserscan_to_points.py scan:=/scan_front',
            'laserscan_to_points.py scan:=base_scan',
            'laserscan_to_points.py scan:=/scan_front _fixed_frame_id:=map',
            'laserscan_to_points.py scan:=/scan_front _fixed_frame_id:=map '
            '_accumulate_points:=true _accumulate_every_n:=50'):
        assert '\n' + run + line + '\n' in text, line


def test_committed_sheet_is_up_to_date(fer_bag):
    # media/answers.md is committed: it must be what the tool writes from the bag now.
    with open(os.path.join(TOP, 'media', 'answers.md')) as stream:
        assert stream.read() == fer_bag[1], 'media/answers.md is stale: run make answers'


@pytest.mark.parametrize('setup, match', [
    (lambda p: _small_robot_bag(p, scans=50), 'only 50 messages on /front_laser'),
    (lambda p: _small_robot_bag(p, extra_scan_topic='/rear_laser'), '2 LaserScan topics'),
    (None, 'no such file'),
])
def test_bad_bags_give_one_clear_line(tmp_path, capsys, setup, match):
    path = str(tmp_path / 'x.bag')
    if setup is not None:
        setup(path)
    out = tmp_path / 'answers.md'
    assert make_answers.main(['--bag', path, '--output', str(out),
                              '--jmbag', '0036465831']) == 1
    error = capsys.readouterr().err
    assert match in error and error.count('\n') == 1 and 'Traceback' not in error
    assert not out.exists()


def test_an_unindexed_bag_names_bag_recover(tmp_path, capsys):
    good, killed = str(tmp_path / 'good.bag'), str(tmp_path / 'killed.bag')
    _small_robot_bag(good)
    _small_robot_bag(killed)
    drop_index(killed)
    out = tmp_path / 'answers.md'
    for bags in (['--bag', killed], ['--bag', good, '--stage-bag', killed]):
        assert make_answers.main(bags + ['--output', str(out), '--jmbag', '0036465831']) == 1
        error = capsys.readouterr().err
        assert error == 'make_answers.py: %s\n' % (bagio.UNINDEXED % (killed, killed))
        assert 'bag_recover.py' in error
        assert not out.exists()


def test_bag_without_tf_is_refused(tmp_path):
    path = str(tmp_path / 'notf.bag')
    with rosbag.Bag(path, 'w') as bag:
        for index in range(3):
            stamp = rospy.Time.from_sec(1.0 + index)
            bag.write('/scan', _scan(stamp, 'laser', -1.0, 0.01), stamp)
    with pytest.raises(Lab3Error, match='no /tf'):
        bag_facts.read_bag_facts(path, 2)


def test_every_picture_the_sheet_and_readme_show_is_committed():
    for document, folder in (('media/answers.md', 'media'), ('README.md', '.')):
        with open(os.path.join(TOP, document)) as stream:
            links = re.findall(r'!\[[^\]]*\]\(([^)]+)\)', stream.read())
        assert links, document
        for link in links:
            path = os.path.join(TOP, folder, link)
            with open(path, 'rb') as picture:
                assert picture.read(8) == b'\x89PNG\r\n\x1a\n', (document, link)
