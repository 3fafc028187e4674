"""The submission archive: built as the assignment lists it, and checked item by item."""
import os
import shutil
import stat
import zipfile

import pytest

from lab3_testing.bags import drop_index
from lab3_testing.paths import REPO as TOP

from lab3_0036465831.reporting import submission
from lab3_0036465831.ros_io import bagio

# tools/ is on the path (conftest.py): the check's command line is tested here.
import check_submission

PKG = 'lab3_0012345678'
SCRIPTS = ['process_turtle_chase.py', 'trajectory_visualization.py', 'laserscan_to_points.py',
           'laserscan_to_points_task3.py', 'stage_sim.py']
PROCESSED = ['chase_second_turtle_2023-11-05-16-11-59_processed.bag',
             'chase_mouse_2023-11-05-16-41-59_processed.bag']
EXPLORATION = 'stage_exploration_2023-11-06-10-00-00.bag'
CMAKE = """cmake_minimum_required(VERSION 3.0.2)
project(%s)
add_message_files(FILES ChaserStatus.msg)
catkin_install_python(PROGRAMS
%s
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION}
)
install(DIRECTORY bags launch media rviz
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}
)
""" % (PKG, '\n'.join('  scripts/' + s for s in SCRIPTS))
LAUNCH = """<launch>
  <arg name="rviz_config" default="$(find %s)/rviz/lab3.rviz"/>
  <node pkg="%s" type="stage_sim.py" name="stage">
    <param name="world" value="$(find %s)/worlds/simple_rps.world"/>
  </node>
</launch>
""" % (PKG, PKG, PKG)


def write_bag(path, topics):
    """Write a small real bag with one message on each topic."""
    import rosbag
    import rospy
    from std_msgs.msg import Float64
    with rosbag.Bag(path, 'w') as bag:
        for i, topic in enumerate(topics):
            bag.write(topic, Float64(data=i + len(path)), rospy.Time(1, i))


def write(root, rel, text='', mode=0o644):
    path = os.path.join(root, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, 'w') as f:
        f.write(text)
    os.chmod(path, mode)
    return path


def make_package(root):
    """Lay a package with every checklist item (and things that must stay out)."""
    write(root, 'package.xml', '<package format="3"><name>%s</name></package>\n' % PKG)
    write(root, 'CMakeLists.txt', CMAKE)
    write(root, 'setup.py', 'from setuptools import setup\n')
    write(root, 'msg/ChaserStatus.msg', 'float64 distance_travelled\nfloat64 distance_to_target\n')
    for script in SCRIPTS:
        write(root, 'scripts/' + script, '#!/usr/bin/env python3\n"""%s"""\n' % script, 0o755)
    write(root, 'src/%s/__init__.py' % PKG, '"""The library."""\n')
    write(root, 'src/%s/geometry.py' % PKG, 'X = 1\n')
    write(root, 'launch/stage.launch', LAUNCH)
    write(root, 'rviz/lab3.rviz', 'Panels: [fer]\n')
    write(root, 'rviz/lab3_stage.rviz', 'Panels: [stage]\n')
    write(root, 'worlds/simple_rps.world', 'floorplan()\n')
    write(root, 'media/answers.md', '# Answers\n')
    for name, fill in (('map_fer.png', b'fer'), ('map_stage.png', b'stage')):
        with open(os.path.join(root, 'media', name), 'wb') as f:
            f.write(submission.PNG_MAGIC + fill)
    os.makedirs(os.path.join(root, 'bags'))
    for name in PROCESSED:  # names of different lengths: the bags differ
        write_bag(os.path.join(root, 'bags', name), ['/chaser/pose', '/chaser/status'])
    write_bag(os.path.join(root, 'bags', EXPLORATION), ['/tf', '/base_scan'])
    # What must never go in.
    write(root, 'test/unit/test_x.py', 'pass\n')
    write(root, 'tools/make_x.py', 'pass\n')
    write(root, 'data/fer-bc-ground-floor.bag', 'generated\n')
    write(root, '.ws/devel/setup.bash', 'x\n')
    write(root, 'build/CMakeCache.txt', 'x\n')
    write(root, 'scripts/__pycache__/x.cpython-311.pyc', 'x\n')
    write(root, 'bags/chase_mouse_2023-11-05-16-41-59.bag', 'raw recording\n')
    write(root, 'bags/old.bag.active', 'x\n')
    write(root, 'rviz/experiment.rviz', 'x\n')
    write(root, 'media/notes.txt', 'x\n')
    write(root, '%s.zip' % PKG, 'an old archive\n')
    write(root, 'Makefile', 'all:\n')
    return root


@pytest.fixture
def package(tmp_path):
    return make_package(str(tmp_path / 'pkg'))


def build_and_check(root, out):
    target, count = submission.build(root, out)
    problems, checked, top = submission.check_archive(target)
    return target, count, problems, checked, top


def test_built_archive_holds_exactly_the_checklist(package, tmp_path):
    target, count, problems, checked, top = build_and_check(package, str(tmp_path / 'out'))
    assert problems == []
    assert os.path.basename(target) == PKG + '.zip' and top == PKG
    with zipfile.ZipFile(target) as archive:
        names = sorted(n[len(PKG) + 1:] for n in archive.namelist())
        modes = {i.filename[len(PKG) + 1:]: i.external_attr >> 16 for i in archive.infolist()}
    assert names == sorted(
        ['package.xml', 'CMakeLists.txt', 'setup.py', 'msg/ChaserStatus.msg',
         'src/%s/__init__.py' % PKG, 'src/%s/geometry.py' % PKG, 'launch/stage.launch',
         'rviz/lab3.rviz', 'rviz/lab3_stage.rviz', 'worlds/simple_rps.world',
         'media/answers.md', 'media/map_fer.png', 'media/map_stage.png',
         'bags/' + EXPLORATION] + ['bags/' + n for n in PROCESSED]
        + ['scripts/' + s for s in SCRIPTS])
    assert count == checked == len(names)
    assert all(modes['scripts/' + s] & stat.S_IXUSR for s in SCRIPTS)
    assert not modes['package.xml'] & stat.S_IXUSR


def test_the_pictures_in_media_go_in(package, tmp_path):
    """The tf trees and chase plots beside the answer sheet, which links them."""
    pictures = ['media/tf_tree_fer.png', 'media/tf_tree_stage.png', 'media/chase_mouse.png']
    for index, name in enumerate(pictures):
        with open(os.path.join(package, name), 'wb') as f:
            f.write(submission.PNG_MAGIC + b'picture %d' % index)
    target, _, problems, _, _ = build_and_check(package, str(tmp_path / 'out'))
    assert problems == []
    with zipfile.ZipFile(target) as archive:
        assert set(PKG + '/' + name for name in pictures) <= set(archive.namelist())


@pytest.mark.parametrize('rel, named', [
    ('scripts/process_turtle_chase.py', 'scripts/process_turtle_chase.py'),
    ('scripts/trajectory_visualization.py', 'scripts/trajectory_visualization.py'),
    ('scripts/laserscan_to_points.py', 'scripts/laserscan_to_points.py'),
    ('scripts/laserscan_to_points_task3.py', 'scripts/laserscan_to_points_task3.py'),
    ('bags/' + PROCESSED[0], 'bags/chase_second_turtle*_processed.bag'),
    ('bags/' + PROCESSED[1], 'bags/chase_mouse*_processed.bag'),
    ('bags/' + EXPLORATION, 'bags/stage_exploration_*.bag'),
    ('media/map_fer.png', 'media/map_fer.png'),
    ('media/map_stage.png', 'media/map_stage.png'),
    ('media/answers.md', 'media/answers.md'),
    ('rviz/lab3.rviz', 'rviz/lab3.rviz'),
    ('rviz/lab3_stage.rviz', 'rviz/lab3_stage.rviz'),
    ('msg/ChaserStatus.msg', 'msg/ChaserStatus.msg'),
    ('worlds/simple_rps.world', 'worlds/simple_rps.world'),
    ('scripts/stage_sim.py', 'scripts/stage_sim.py'),
])
def test_a_missing_item_is_named(package, tmp_path, rel, named):
    os.unlink(os.path.join(package, rel))
    _, _, problems, _, _ = build_and_check(package, str(tmp_path / 'out'))
    assert any(p.startswith('missing: ' + named) for p in problems), problems


def rezip(source, target, add=(), drop=(), rename=None):
    """Copy an archive, adding (name, bytes, mode) entries and dropping names."""
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(target, 'w') as new:
        for info in old.infolist():
            if info.filename in drop:
                continue
            data = old.read(info)
            if rename:
                info.filename = rename(info.filename)
            new.writestr(info, data)
        for name, data, mode in add:
            info = zipfile.ZipInfo(name)
            info.external_attr = (stat.S_IFREG | mode) << 16
            new.writestr(info, data)
    return target


@pytest.mark.filterwarnings('ignore:Duplicate name')
@pytest.mark.parametrize('add, expected', [
    (('tools/make_x.py', b'pass\n', 0o644), 'extra: tools/make_x.py'),
    (('bags/chase_mouse_2023-11-05-16-41-59.bag', b'#ROSBAG V2.0', 0o644),
     'extra: bags/chase_mouse_2023-11-05-16-41-59.bag'),
    (('rviz/experiment.rviz', b'x', 0o644), 'extra: rviz/experiment.rviz'),
    (('media/inner.zip', b'PK', 0o644), 'forbidden: media/inner.zip'),
    (('build/CMakeCache.txt', b'x', 0o644), 'forbidden: build/CMakeCache.txt'),
    (('devel/setup.bash', b'x', 0o644), 'forbidden: devel/setup.bash'),
    (('data/fer-bc-ground-floor.bag', b'#ROSBAG V2.0', 0o644), 'forbidden: data/'),
    (('scripts/x_copy.py', b'#!/usr/bin/env python3\n"""stage_sim.py"""\n', 0o755),
     'duplicate: scripts/stage_sim.py and scripts/x_copy.py'),
    (('scripts/helper.py', b'#!/usr/bin/env python3\n', 0o644),
     'mode: scripts/helper.py is not executable'),
    (('scripts/helper.py', b'import os\n', 0o755), 'shebang: scripts/helper.py'),
    (('media/map_fer.png', b'GIF89a', 0o644), 'duplicate: media/map_fer.png'),
])
def test_each_wrong_item_is_named(package, tmp_path, add, expected):
    target, _ = submission.build(package, str(tmp_path / 'out'))
    name, data, mode = add
    bad = rezip(target, str(tmp_path / (PKG + '.zip')), add=[(PKG + '/' + name, data, mode)])
    problems, _, _ = submission.check_archive(bad)
    assert any(p.startswith(expected) for p in problems), problems


def test_a_bag_with_the_wrong_topics_is_named(package, tmp_path):
    write_bag(os.path.join(package, 'bags', EXPLORATION), ['/tf', '/base_scan', '/points'])
    write_bag(os.path.join(package, 'bags', PROCESSED[0]), ['/chaser/pose'])
    _, _, problems, _, _ = build_and_check(package, str(tmp_path / 'out'))
    assert any(p.startswith('content: bags/' + EXPLORATION) for p in problems), problems
    assert any(p.startswith('content: bags/' + PROCESSED[0]) for p in problems), problems


def test_a_broken_png_or_bag_is_named(package, tmp_path):
    write(package, 'media/map_stage.png', 'not an image')
    write(package, 'bags/' + PROCESSED[1], 'not a bag')
    _, _, problems, _, _ = build_and_check(package, str(tmp_path / 'out'))
    assert 'broken: media/map_stage.png is not a PNG image' in problems
    assert 'broken: bags/%s is not a ROS bag' % PROCESSED[1] in problems


def test_a_bag_without_an_index_is_named_with_its_cure(package, tmp_path):
    """A recording whose recorder was stopped: rosbag (the grader's) refuses it."""
    drop_index(os.path.join(package, 'bags', EXPLORATION))
    _, _, problems, _, _ = build_and_check(package, str(tmp_path / 'out'))
    inner = 'bags/' + EXPLORATION
    assert ['broken: ' + bagio.UNINDEXED % (inner, inner)] == [
        p for p in problems if p.startswith('broken:')], problems


def test_layout_and_name_problems(package, tmp_path):
    target, _ = submission.build(package, str(tmp_path / 'out'))
    loose = rezip(target, str(tmp_path / 'loose.zip'), rename=lambda n: n[len(PKG) + 1:])
    problems, _, _ = submission.check_archive(loose)
    assert problems and problems[0].startswith('layout:')
    renamed = str(tmp_path / 'lab3_0000000000.zip')
    shutil.copy(target, renamed)
    problems, _, _ = submission.check_archive(renamed)
    assert any(p.startswith('name:') for p in problems)


def test_the_command_line_fails_on_a_bad_archive(package, tmp_path, capsys):
    os.unlink(os.path.join(package, 'media', 'map_stage.png'))
    target, _ = submission.build(package, str(tmp_path / 'out'))
    assert check_submission.main([target]) == 1
    assert 'missing: media/map_stage.png' in capsys.readouterr().out
    assert check_submission.main([str(tmp_path / 'nothing.zip')]) == 1
    assert 'cannot read' in capsys.readouterr().err


def test_this_package_builds_a_complete_submission(tmp_path):
    target, count = submission.build(TOP, str(tmp_path))
    problems, checked, top = submission.check_archive(target)
    assert problems == [], '\n'.join(problems)
    assert count == checked
