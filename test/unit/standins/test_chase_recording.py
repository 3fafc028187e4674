"""The turtlesim and Lab 2 chaser simulation behind the chase recordings."""
import math
import os
import re
import struct

import pytest
import rosbag
from rosgraph_msgs.msg import Log

from lab3_0036465831.core import chase
from lab3_0036465831.standins import chase_recording
from lab3_testing.paths import REAL_DATA, REPO

REAL_BAG = os.path.join(REAL_DATA, 'turtle_tf_chase_2014-03-31.bag')
DT = chase_recording.UPDATE_PERIOD


def test_pose_type_is_the_real_turtlesim_pose():
    pose = chase_recording.pose_class()
    assert pose._type == 'turtlesim/Pose'
    assert pose._md5sum == '863b248d5016ca62ea2e895ae5265cf9'
    assert list(pose.__slots__) == ['x', 'y', 'theta', 'linear_velocity', 'angular_velocity']
    assert list(pose._slot_types) == ['float32'] * 5


@pytest.mark.skipif(not os.path.exists(REAL_BAG), reason='the real recording %s is absent '
                    '(only in the development tree)' % REAL_BAG)
def test_pose_definition_and_rate_match_a_real_turtlesim_recording():
    with rosbag.Bag(REAL_BAG) as bag:
        (connection,) = [c for c in bag._connections.values() if c.topic == '/turtle1/pose']
        times = [t.to_nsec() for _, _, t in bag.read_messages(topics=['/turtle1/pose'])]
    assert connection.msg_def == chase_recording.POSE_DEFINITION
    assert connection.md5sum == chase_recording.pose_class()._md5sum
    assert (times[-1] - times[0]) / (len(times) - 1) * 1e-9 == pytest.approx(DT, rel=1e-3)


def test_world_and_spawn_point_are_turtlesims():
    assert chase_recording.WORLD_SIZE == pytest.approx(11.088889, abs=1e-6)
    assert chase_recording.SPAWN_POSITION == pytest.approx((5.544445, 5.544445), abs=1e-6)
    assert 1.0 / DT == pytest.approx(62.5)


def test_turtle_moves_straight_at_its_speed():
    turtle = chase_recording.Turtle(1.0, 2.0, 0.0)
    turtle.command(1.0, 0.0, 0.0)
    for step in range(10):
        turtle.update(step * DT, DT)
    assert (turtle.x, turtle.y, turtle.theta) == pytest.approx((1.0 + 10 * DT, 2.0, 0.0))


def test_turtle_turns_before_it_moves():
    # turtlesim's update: theta += w dt first, then x += cos(theta) v dt.
    turtle = chase_recording.Turtle(5.0, 5.0, 0.0)
    turtle.command(2.0, 1.5, 0.0)
    turtle.update(0.0, DT)
    theta = 1.5 * DT
    assert turtle.theta == pytest.approx(theta)
    assert turtle.x == pytest.approx(5.0 + math.cos(theta) * 2.0 * DT)
    assert turtle.y == pytest.approx(5.0 + math.sin(theta) * 2.0 * DT)


def test_turtle_keeps_theta_in_minus_pi_to_pi():
    turtle = chase_recording.Turtle(5.0, 5.0, 3.1)
    turtle.command(0.0, 10.0, 0.0)
    turtle.update(0.0, DT)
    assert turtle.theta == pytest.approx(3.1 + 0.16 - 2 * math.pi)


def test_turtle_clamps_at_the_wall_and_says_so():
    turtle = chase_recording.Turtle(11.0, 0.01, -math.pi / 4)
    turtle.command(10.0, 0.0, 0.0)
    assert turtle.update(0.0, DT) is True
    assert turtle.x == pytest.approx(min(11.0 + 0.16 / math.sqrt(2), chase_recording.WORLD_SIZE))
    assert turtle.y == 0.0
    inside = chase_recording.Turtle(5.0, 5.0, 0.0)
    assert inside.update(0.0, DT) is False


def test_turtle_stops_one_second_after_the_last_command():
    turtle = chase_recording.Turtle(1.0, 1.0, 0.0)
    turtle.command(1.0, 0.0, 0.0)
    turtle.update(0.99, DT)
    assert turtle.linear == 1.0
    turtle.update(1.01, DT)
    assert turtle.linear == 0.0
    x = turtle.x
    turtle.update(1.03, DT)
    assert turtle.x == x


def test_pose_bytes_are_a_turtlesim_pose():
    turtle = chase_recording.Turtle(1.25, 2.5, 0.5)
    turtle.command(-0.75, 0.25, 0.0)
    pose = chase_recording.pose_class()().deserialize(turtle.pose_bytes())
    assert (pose.x, pose.y, pose.theta, pose.linear_velocity, pose.angular_velocity) == \
        pytest.approx((1.25, 2.5, 0.5, 0.75, 0.25))


def test_chaser_drives_straight_at_a_target_ahead():
    linear, angular = chase_recording.chaser_command((1.0, 1.0, 0.0), (2.5, 1.0))
    assert linear == pytest.approx(chase_recording.CHASER_LINEAR_GAIN * 1.5)
    assert angular == pytest.approx(0.0)


def test_chaser_turns_towards_a_target_to_its_left_with_limits():
    linear, angular = chase_recording.chaser_command((1.0, 1.0, 0.0), (1.0, 9.0))
    assert linear == chase_recording.CHASER_MAX_LINEAR
    assert angular == chase_recording.CHASER_MAX_ANGULAR
    _, small = chase_recording.chaser_command((0.0, 0.0, 0.0), (1.0, 0.1))
    assert small == pytest.approx(chase_recording.CHASER_ANGULAR_GAIN * math.atan2(0.1, 1.0))


def test_chaser_stops_on_the_target():
    assert chase_recording.chaser_command((3.0, 3.0, 1.0), (3.05, 3.0)) == (0.0, 0.0)


@pytest.mark.parametrize('heading, key', [(0.0, 'i'), (0.5, 'o'), (-0.5, 'u'), (2.0, 'l'),
                                          (-2.0, 'j')])
def test_teleop_picks_the_key_a_person_would(heading, key):
    turtle = chase_recording.Turtle(5.0, 5.0, heading)
    assert chase_recording.teleop_key(turtle, (8.0, 5.0)) == key


def test_bag_names_are_rosbag_record_names_from_the_seed():
    name = chase_recording.bag_name('mouse', 4)
    assert re.fullmatch(r'chase_mouse_\d{4}-\d\d-\d\d-\d\d-\d\d-\d\d\.bag', name)
    assert chase_recording.bag_name('mouse', 4) == name
    assert chase_recording.bag_name('mouse', 5) != name
    assert chase_recording.bag_name('second_turtle', 4).startswith('chase_second_turtle_')


def test_makefile_names_agree_with_the_generator():
    with open(os.path.join(REPO, 'mk', 'chase.mk')) as mk:
        text = mk.read()
    seed = int(re.search(r'^CHASE_SEED := (\d+)$', text, re.M).group(1))
    for kind, variable in (('second_turtle', 'CHASE_SECOND_TURTLE'), ('mouse', 'CHASE_MOUSE')):
        name = re.search(r'^%s := (\S+)$' % variable, text, re.M).group(1)
        assert name + '.bag' == chase_recording.bag_name(kind, seed)


def records(kind, seed=7, duration=12.0, target_type=None):
    return list(chase_recording.simulate_chase(kind, seed, duration, target_type))


def decoded_poses(recorded, topic):
    return [(r.time_ns, struct.unpack('<5f', r.data)) for r in recorded if r.topic == topic]


@pytest.mark.parametrize('kind', chase_recording.SESSION_KINDS)
def test_session_is_in_record_order_with_the_recorded_topics(kind):
    recorded = records(kind)
    times = [r.time_ns for r in recorded]
    assert times == sorted(times)
    topics = {r.topic for r in recorded}
    assert {'/turtle1/pose', '/turtle1/cmd_vel', '/rosout',
            chase_recording.TARGET_TOPICS[kind]} <= topics
    start = chase_recording.session_start(kind, 7) * 10**9
    assert start <= times[0] and times[-1] < start + 12 * 10**9


@pytest.mark.parametrize('kind', chase_recording.SESSION_KINDS)
def test_chaser_pose_is_published_at_62_5_hz_and_stays_in_the_world(kind):
    poses = decoded_poses(records(kind), '/turtle1/pose')
    periods = [(b[0] - a[0]) * 1e-9 for a, b in zip(poses, poses[1:])]
    assert sum(periods) / len(periods) == pytest.approx(DT, rel=1e-3)
    assert max(abs(p - DT) for p in periods) < 0.001
    size = chase_recording.WORLD_SIZE
    assert all(0.0 <= p[1][0] <= size and 0.0 <= p[1][1] <= size for p in poses)


@pytest.mark.parametrize('kind', chase_recording.SESSION_KINDS)
def test_chaser_is_still_at_its_spawn_point_until_the_target_appears(kind):
    recorded = records(kind)
    target_topic = chase_recording.TARGET_TOPICS[kind]
    target_start = next(r.time_ns for r in recorded if r.topic == target_topic)
    poses = decoded_poses(recorded, '/turtle1/pose')
    still = [pose for time_ns, pose in poses if time_ns <= target_start]
    assert len(still) > 62  # more than a second of a still chaser
    assert poses[0][0] < target_start
    spawn = struct.unpack('<2f', struct.pack('<2f', *chase_recording.SPAWN_POSITION))
    assert all(pose[:2] == spawn and pose[3] == 0.0 for pose in still)
    assert poses[-1][1][:2] != spawn  # and then it chases


@pytest.mark.parametrize('kind', chase_recording.SESSION_KINDS)
def test_chaser_closes_in_on_the_target(kind):
    recorded = records(kind, duration=30.0)
    tracker = chase.ChaseTracker()
    read = chase.PoseReader('recorded', 'target')
    pose_class = chase_recording.pose_class()
    distances = []
    for r in recorded:
        if r.topic == chase_recording.TARGET_TOPICS[kind]:
            tracker.add_target(*read(pose_class().deserialize(r.data)))
        elif r.topic == '/turtle1/pose':
            distances.append(tracker.add_chaser(*read(pose_class().deserialize(r.data)),
                                                r.time_ns)[1])
    following = distances[len(distances) // 2:]
    assert min(following) >= 0.0
    assert sum(following) / len(following) < 3.0


@pytest.mark.parametrize('kind', chase_recording.SESSION_KINDS)
def test_sessions_are_deterministic_in_the_seed(kind):
    assert records(kind, seed=3, duration=4.0) == records(kind, seed=3, duration=4.0)
    assert records(kind, seed=3, duration=4.0) != records(kind, seed=4, duration=4.0)


@pytest.mark.parametrize('target_type', chase_recording.TARGET_TYPES)
def test_mouse_target_may_be_any_position_type(target_type):
    recorded = records('mouse', duration=5.0, target_type=target_type)
    reference = records('mouse', duration=5.0)
    targets = [r for r in recorded if r.topic == '/mouse/pose']
    assert targets and all(r.datatype == target_type for r in targets)
    read = chase.PoseReader('recorded', '/mouse/pose')
    pose_class = chase_recording.pose_class()
    positions = [value for r in targets for value in read(r.pytype().deserialize(r.data))]
    float32_positions = [value for r in reference if r.topic == '/mouse/pose'
                         for value in read(pose_class().deserialize(r.data))]
    assert positions == pytest.approx(float32_positions, abs=2e-6)


def test_second_turtle_target_must_be_a_turtlesim_pose():
    with pytest.raises(ValueError):
        records('second_turtle', target_type='geometry_msgs/Point')
    with pytest.raises(ValueError):
        records('cat')


@pytest.mark.parametrize('kind', chase_recording.SESSION_KINDS)
def test_recorder_logs_its_subscriptions_first_and_records_just_those(kind):
    recorded = records(kind)
    logs = [Log().deserialize(r.data) for r in recorded if r.topic == '/rosout']
    subscribed = [log.msg[len('Subscribing to '):] for log in logs
                  if log.msg.startswith('Subscribing to ')]
    assert recorded[0].topic == '/rosout' and logs[0].msg.startswith('Subscribing to ')
    assert all(log.name.startswith('/record_') for log in logs[:len(subscribed)])
    assert sorted(subscribed) == sorted({r.topic for r in recorded})
