"""Tests of the committed bags/stage_exploration_*.bag (Task 4 h): what it holds, and that
its scans, placed with its own tf, draw the walls of worlds/simple_rps.world."""
import glob
import math
import os

import numpy as np
import pytest

from lab3_0036465831.geometry import Pose2D, compose, dilate
from lab3_0036465831.ros_io.bagio import open_bag
from lab3_0036465831.standins.stage.grid import OccupancyGrid
from lab3_0036465831.standins.stage.world import load_world
from lab3_testing.paths import REPO

BAGS = sorted(glob.glob(os.path.join(REPO, 'bags', 'stage_exploration_*.bag')))
CHAIN = {('odom', 'base_footprint'), ('base_footprint', 'base_link'),
         ('base_link', 'base_laser_link')}


def test_exactly_one_bag_is_committed():
    assert len(BAGS) == 1, BAGS
    assert os.path.getsize(BAGS[0]) < 4 * 1024 * 1024


@pytest.fixture(scope='module')
def bag_messages():
    with open_bag(BAGS[0]) as bag:
        info = bag.get_type_and_topic_info()
        messages = list(bag.read_messages())
    return info, messages


def test_holds_exactly_tf_and_the_laser_scan(bag_messages):
    info, messages = bag_messages
    assert {topic: value.msg_type for topic, value in info.topics.items()} == {
        '/tf': 'tf2_msgs/TFMessage', '/base_scan': 'sensor_msgs/LaserScan'}
    scans = [msg for topic, msg, _ in messages if topic == '/base_scan']
    stamps = np.array([scan.header.stamp.to_sec() for scan in scans])
    assert 50.0 <= stamps[-1] - stamps[0] <= 130.0
    assert np.allclose(np.diff(stamps), 0.1, atol=1e-6)  # 10 Hz, nothing dropped
    assert {scan.header.frame_id for scan in scans} == {'base_laser_link'}
    frames = set()
    for topic, msg, _ in messages:
        if topic == '/tf':
            assert len(msg.transforms) == 1
            frames.add((msg.transforms[0].header.frame_id, msg.transforms[0].child_frame_id))
    assert frames == CHAIN


def test_scans_placed_with_the_bag_tf_lie_on_the_world_walls(bag_messages):
    _, messages = bag_messages
    world = load_world(os.path.join(REPO, 'worlds', 'simple_rps.world'))
    odom_pose = {}
    mount = None
    for topic, msg, _ in messages:
        if topic != '/tf':
            continue
        transform = msg.transforms[0]
        pose = Pose2D(transform.transform.translation.x, transform.transform.translation.y,
                      2.0 * math.atan2(transform.transform.rotation.z,
                                       transform.transform.rotation.w))
        if transform.child_frame_id == 'base_footprint':
            odom_pose[transform.header.stamp] = pose
        elif transform.child_frame_id == 'base_laser_link':
            mount = pose
    grid = OccupancyGrid(world)
    near = dilate(grid.laser, int(math.ceil(0.05 / grid.resolution)), disc=False)
    on_wall = []
    for topic, scan, _ in messages:
        if topic != '/base_scan' or scan.header.stamp not in odom_pose:
            continue
        # odom is Stage's world frame: the transforms place the scans in the world file.
        laser = compose(odom_pose[scan.header.stamp], mount)
        ranges = np.array(scan.ranges)
        angles = laser.yaw + scan.angle_min + np.arange(ranges.size) * scan.angle_increment
        keep = ranges < scan.range_max
        x = laser.x + ranges[keep] * np.cos(angles[keep])
        y = laser.y + ranges[keep] * np.sin(angles[keep])
        row, col = grid.cell_of(x - 1e-6 * np.cos(angles[keep]), y - 1e-6 * np.sin(angles[keep]))
        on_wall.append(near[row, col])
    on_wall = np.concatenate(on_wall)
    assert on_wall.size > 100000
    assert on_wall.mean() >= 0.999
