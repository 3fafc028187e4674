"""Tests of the Stage world-file reader: the subset it simulates, macros, errors."""
import math
import os

import numpy as np
import pytest

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.standins.stage.world import load_bitmap, load_world

from lab3_testing import stage_world as stage_testworld
from lab3_testing.paths import REPO

REAL_WORLD = os.path.join(REPO, '..', 'shared', 'data', 'real', 'stage_world',
                          'willow-erratic.world')


def write(directory, text, name='w.world'):
    path = os.path.join(str(directory), name)
    with open(path, 'w') as handle:
        handle.write(text)
    return path


def write_pgm(path, image):
    with open(path, 'wb') as handle:
        handle.write(b'P5\n%d %d\n255\n' % (image.shape[1], image.shape[0]))
        handle.write(np.asarray(image, dtype=np.uint8).tobytes())


ROBOT = ('define l ranger ( sensor( range [ 0.1 5 ] fov 180 samples 181 ) )\n'
         'position( pose [ 1 2 0 90 ] size [ 0.4 0.3 0.2 ] l( pose [ 0.1 0 0.05 0 ] ) )\n')


def test_package_world():
    world = load_world(os.path.join(REPO, 'worlds', 'simple_rps.world'))
    assert world.warnings == []
    assert world.resolution == pytest.approx(0.02)
    assert world.interval_sim == pytest.approx(0.1)
    robot = world.robot
    assert robot.pose == pytest.approx((-3.5, -1.0, 0.0))
    assert robot.odom_origin == (0.0, 0.0, 0.0)  # Stage's odometry is in the world frame
    laser = robot.laser
    assert (laser.pose.x, laser.pose.y, laser.z) == pytest.approx((0.05, 0.0, 0.25))
    assert (laser.range_min, laser.range_max, laser.samples) == (0.0, 30.0, 541)
    assert laser.fov == pytest.approx(math.radians(270.0))
    (floorplan,) = world.obstacles
    assert floorplan.size == (10.0, 8.0)
    assert floorplan.solid.shape == (160, 200)


@pytest.mark.skipif(not os.path.isfile(REAL_WORLD), reason='real data folder absent')
def test_real_stage_ros_world():
    world = load_world(REAL_WORLD)
    assert world.warnings == []
    robot = world.robot
    assert robot.pose == pytest.approx((-11.277, 23.266, math.pi))
    assert robot.pose.yaw == math.pi  # Stage keeps +pi (its quaternions follow)
    assert robot.origin == pytest.approx((-0.05, 0.0, 0.0))
    assert (robot.laser.pose.x, robot.laser.z) == pytest.approx((0.05, 0.25))
    assert robot.laser.samples == 1081
    assert robot.laser.fov == pytest.approx(math.radians(270.25))
    names = [obstacle.name for obstacle in world.obstacles]
    assert names == ['floorplan', 'block']
    floorplan = world.obstacles[0]
    assert floorplan.pose == pytest.approx((-29.35, 27.0, math.pi / 2))
    assert floorplan.boundary and floorplan.ranger_return == 1.0
    assert floorplan.size == (54.0, 58.7)
    assert world.obstacles[1].solid is None and world.obstacles[1].size == (0.5, 0.5)


def test_macros_chain_and_instance_overrides(tmp_path):
    path = write(tmp_path, '# comment\n'
                 'define base ranger ( sensor( range [ 0 4 ] fov 90 samples 10 ) )\n'
                 'define derived base ( sensor( samples 20 ) )\n'
                 'define bot position ( size [ 0.5 0.5 0.3 ] derived( pose [ 0 0 0.1 0 ] ) )\n'
                 'bot( pose [ 0 0 0 0 ] size [ 0.5 0.5 0.4 ] )\n')
    robot = load_world(path).robot
    assert robot.laser.z == pytest.approx(0.5)  # instance's size z + the ranger's pose z
    # The first sensor block (the base macro's) is the one read.
    assert (robot.laser.range_max, robot.laser.samples) == (4.0, 10)


def test_include_and_stage3_laser_and_pose3(tmp_path):
    write(tmp_path, 'define sick laser ( range_max 8 fov 180 samples 361 )\n', 'sick.inc')
    path = write(tmp_path, 'include "sick.inc"\nposition( pose [ 1 2 45 ] sick() )\n')
    robot = load_world(path).robot
    assert robot.pose == pytest.approx((1.0, 2.0, math.pi / 4))
    assert (robot.laser.range_max, robot.laser.samples) == (8.0, 361)


def test_unsupported_keywords_warn_once_each(tmp_path):
    path = write(tmp_path, 'define l ranger ( sensor( noise 0.2 ) )\nspeedup 3\n'
                 'position( odom_error [ 1 2 ] l( ) color "red" )\n'
                 'model( pose [ 0 5 0 0 ] velocity_bounds [ 1 ] )\nspeedup 4\n')
    warnings = load_world(path).warnings
    assert len(warnings) == 4
    assert sum("'odom_error'" in w for w in warnings) == 1
    assert sum("'speedup'" in w for w in warnings) == 1
    assert sum("'velocity_bounds'" in w for w in warnings) == 1
    assert sum("'noise'" in w for w in warnings) == 1


@pytest.mark.parametrize('text, message', [
    ('position( pose [ 0 0 0 0 ]', r'w\.world:1: unclosed \('),
    ('position( name "abc )', r'w\.world:1: unterminated string'),
    ('window ( )\nrobot( )', r'w\.world:2: unknown model type .robot.'),
    ('position( pose [ 0 zero 0 0 ] )', r'w\.world:1: pose .* must be numbers'),
    ('position( pose [ 0 0 ] )', r'needs 3 finite numbers'),
    ('model( pose [ 0 0 0 0 ] )', r'no robot'),
    ('position( pose [ 0 0 0 0 ] )', r'has no ranger'),
    ('position( pose [ 0 0 0 0 ] ranger( ) )', r'has no sensor'),
    ('position( ranger( sensor( range [ 5 1 ] ) ) )', r'laser range must satisfy'),
    ('position( ranger( sensor( samples 1.5 ) ) )', r'samples must be a whole number'),
    ('define a b ( )\ndefine b a ( )\na( )', r'derives from itself'),
    ('resolution 0\n' + ROBOT, r'resolution must be positive'),
    ('model( bitmap "missing.png" )\n' + ROBOT, r'no such bitmap'),
    ('position( ] )', r"unexpected '\]'"),
    ('define x ( )', r'define needs'),
])
def test_broken_files_are_one_clear_error(tmp_path, text, message):
    with pytest.raises(Lab3Error, match=message):
        load_world(write(tmp_path, text))


def test_missing_file_and_non_image_bitmap(tmp_path):
    with pytest.raises(Lab3Error, match='no such world file'):
        load_world(str(tmp_path / 'none.world'))
    (tmp_path / 'bad.png').write_text('not an image')
    with pytest.raises(Lab3Error, match='cannot read bitmap'):
        load_world(write(tmp_path, 'model( bitmap "bad.png" )\n' + ROBOT))
    write_pgm(str(tmp_path / 'white.pgm'), np.full((4, 4), 255))
    with pytest.raises(Lab3Error, match='no dark'):
        load_world(write(tmp_path, 'model( bitmap "white.pgm" )\n' + ROBOT))


def test_bitmap_is_cropped_to_its_solid_pixels_like_stage(tmp_path):
    image = np.full((10, 12), 255)
    image[2:5, 3:9] = 0
    image[4, 3] = 127   # the threshold: 127 is solid, 128 is free
    image[6, 3] = 128
    write_pgm(str(tmp_path / 'b.pgm'), image)
    solid = load_bitmap(str(tmp_path / 'b.pgm'))
    assert solid.shape == (3, 6) and solid.all()


def test_boundary_and_test_world(tmp_path):
    world = load_world(stage_testworld.write_test_world(str(tmp_path)))
    assert world.warnings == []
    (room,) = world.obstacles
    assert room.solid.shape == (80, 120)
    assert world.robot.pose == pytest.approx((-1.0, 0.3, math.radians(20.0)))
