"""The launch files read by roslaunch itself: their args reach the nodes' remaps and params."""
import os

import pytest
import roslaunch.config

from lab3_testing.paths import LAUNCH


def _nodes(name, args):
    config = roslaunch.config.load_config_default(
        [(os.path.join(LAUNCH, name), args)], None, verbose=False)
    return {node.name: node for node in config.nodes}, config.params


@pytest.mark.parametrize('task3', ['false', 'true'])
def test_fer_launch_scan_topic_of_another_bag(task3):
    nodes, _ = _nodes('fer.launch', ['bag:=/tmp/other.bag', 'scan_topic:=/base_scan',
                                     'task3:=%s' % task3])
    assert ['scan', '/base_scan'] in nodes['laserscan_to_points'].remap_args


def test_fer_launch_default_scan_topic_is_the_fer_bags():
    nodes, params = _nodes('fer.launch', [])
    assert ['scan', '/scan_front'] in nodes['laserscan_to_points'].remap_args
    assert params['/laserscan_to_points/fixed_frame_id'].value == 'map'


@pytest.mark.parametrize('launch', ['fer.launch', 'stage.launch'])
def test_publish_cloud_is_off_unless_asked(launch):
    _, params = _nodes(launch, [])
    assert params['/laserscan_to_points/publish_cloud'].value is False
    _, params = _nodes(launch, ['publish_cloud:=true'])
    assert params['/laserscan_to_points/publish_cloud'].value is True
