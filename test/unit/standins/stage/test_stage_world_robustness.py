"""The Stage world reader on worlds written like Stage's own examples (pioneer.inc, sick.inc)."""
import math
import os

import pytest

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.standins.stage.command_line import parse_stageros_args
from lab3_0036465831.standins.stage.world import load_world

# As in Stage's worlds/pioneer.inc and worlds/sick.inc: bodies drawn with block( ... ),
# the ranger's sensor with its own pose.
SICK_INC = '''
define sicksensor sensor
(
  range [ 0.0 8.0 ]
  pose [ 0.05 0.1 0.1 90 ]  # relative to the ranger
  fov 180
  samples 180
)
define sickcommon ranger ( color "blue" size [ 0.156 0.155 0.19 ] )
define sickbase sickcommon
(
  block( points 4 point[0] [0 1] point[1] [1 1] point[2] [1 0] point[3] [0 0] z [0 0.21] )
)
define sicklaser sickbase ( sicksensor() )
'''
PIONEER_INC = '''
define pioneer_base position ( drive "diff" localization "gps" )
define pioneer2dx pioneer_base
(
  size [0.44 0.38 0.22]
  block( points 3 point[0] [0.5 0] point[1] [-0.5 0.5] point[2] [-0.5 -0.5] z [0 0.22] )
)
'''
WORLD = '''
include "pioneer.inc"
include "sick.inc"
define box model ( size [0.5 0.5 0.5] block( points 4 point[0] [0 0] point[1] [0 1]
                                               point[2] [1 1] point[3] [1 0] z [0 1] ) )
box( pose [ -5 -6 0 0 ] )
pioneer2dx
(
  pose [ -7 -7 0 45 ]
  sicklaser( pose [ 0.2 0 0 90 ] )
)
'''


def _write(folder, name, text):
    path = os.path.join(str(folder), name)
    with open(path, 'w') as stream:
        stream.write(text)
    return path


def test_blocks_and_a_sensor_pose_like_stage_examples(tmp_path):
    _write(tmp_path, 'sick.inc', SICK_INC)
    _write(tmp_path, 'pioneer.inc', PIONEER_INC)
    world = load_world(_write(tmp_path, 'simple.world', WORLD))
    laser = world.robot.laser
    assert (laser.range_min, laser.range_max, laser.samples) == (0.0, 8.0, 180)
    assert laser.fov == pytest.approx(math.pi)
    # The ranger at (0.2, 0) facing +90 degrees is what stageros publishes as the mount;
    # its sensor, 0.05 ahead and 0.1 left of it at +90, is where the beams start.
    assert tuple(laser.pose) == pytest.approx((0.2, 0.0, math.pi / 2))
    assert laser.z == pytest.approx(0.22)
    assert tuple(laser.sensor) == pytest.approx((0.05, 0.1, math.pi / 2))
    assert laser.ray_z == pytest.approx(0.22 + 0.1 + 0.02 / 2)
    (box,) = world.obstacles
    assert box.size == (0.5, 0.5)
    # Bodies drawn with block( ... ) are their polygons, not boxes.
    assert box.blocks[0].tolist() == [[0, 0], [0, 1], [1, 1], [1, 0]]
    assert world.robot.blocks[0].tolist() == [[0.5, 0], [-0.5, 0.5], [-0.5, -0.5]]
    assert world.warnings == []


def test_a_world_defining_its_own_block_keeps_it(tmp_path):
    # stage_ros's willow-erratic.world: 'define block model ( ... )', then block( ... ).
    _write(tmp_path, 'sick.inc', SICK_INC)
    text = ('include "sick.inc"\ndefine block model ( size [0.5 0.5 0.5] )\n'
            'block( pose [ 3 4 0 0 ] )\n'
            'position( size [0.4 0.4 0.2] block( points 3 point[0] [0 0] point[1] [1 0] '
            'point[2] [0 1] z [0 1] ) sicklaser() )\n')
    world = load_world(_write(tmp_path, 'own_block.world', text))
    assert [(o.pose.x, o.pose.y, o.size) for o in world.obstacles] == [(3.0, 4.0, (0.5, 0.5))]
    assert world.robot.laser.samples == 180


@pytest.mark.parametrize('argv, world, gui', [
    ([], None, True), (['my.world'], 'my.world', True), (['-g', 'my.world'], 'my.world', False),
    (['my.world', '-g'], 'my.world', False), (['-g', '-u', '-c'], None, False),
    (['-u', 'my.world'], 'my.world', True),
])
def test_command_line_like_stageros(argv, world, gui):
    assert parse_stageros_args(argv) == (world, gui)


@pytest.mark.parametrize('argv, match', [
    (['--gui', 'a.world'], 'unknown option --gui'), (['a.world', 'b.world'], 'one world file'),
])
def test_command_line_errors(argv, match):
    with pytest.raises(Lab3Error, match=match):
        parse_stageros_args(argv)
