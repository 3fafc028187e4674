"""launch/stage.launch as roslaunch reads it, and the Stage tools package.xml asks for."""
import os

import pytest
import roslaunch.config
from catkin_pkg.package import parse_package

from lab3_testing.paths import REPO

TOP = REPO
STANDINS = ['stage_ros', 'teleop_twist_keyboard', 'turtlesim', 'rqt_tf_tree']


def _simulator(args):
    config = roslaunch.config.load_config_default(
        [(os.path.join(TOP, 'launch', 'stage.launch'), args)], None, verbose=False)
    (node,) = [node for node in config.nodes if node.name == 'stageros']
    return node, config.params


@pytest.mark.parametrize('args, package, command_line', [
    ([], 'lab3_0036465831', ''),
    (['gui:=false'], 'lab3_0036465831', '-g'),
    (['sim:=stage', 'world:=/tmp/w.world'], 'stage_ros', '/tmp/w.world'),
    (['sim:=stage', 'gui:=false', 'world:=/tmp/w.world'], 'stage_ros', '-g /tmp/w.world'),
])
def test_gui_false_passes_dash_g_to_either_simulator(args, package, command_line):
    node, params = _simulator(args)
    assert (node.package, node.args) == (package, command_line)
    assert params['/use_sim_time'].value is True


def test_the_stand_in_gets_the_world_and_speedup():
    node, params = _simulator(['world:=/tmp/w.world', 'speedup:=3'])
    assert params['/stageros/world'].value == '/tmp/w.world'
    assert params['/stageros/speedup'].value == 3


@pytest.mark.parametrize('distro, present', [('Debian', False), ('noetic', True)])
def test_the_real_tools_are_exec_depends_outside_debian(distro, present):
    package = parse_package(TOP)
    package.evaluate_conditions({'ROS_DISTRO': distro, 'ROS_VERSION': '1',
                                 'ROS_PYTHON_VERSION': '3'})
    names = {dep.name for dep in package.exec_depends if dep.evaluated_condition}
    assert all((name in names) == present for name in STANDINS)
    assert 'rospy' in names
