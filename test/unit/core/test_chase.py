"""Unit tests of the chase statistics (lab3_0036465831.core.chase) against hand-computed cases."""
import io
import math

import genpy
import genpy.dynamic
import pytest
from geometry_msgs.msg import (Point, PointStamped, Pose, Pose2D, PoseStamped,
                               PoseWithCovariance, Twist)
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan
from std_msgs.msg import String

from lab3_0036465831.core import chase
from lab3_0036465831.standins import chase_recording
from lab3_0036465831.errors import Lab3Error


def serialize(message: genpy.Message) -> bytes:
    buffer = io.BytesIO()
    message.serialize(buffer)
    return buffer.getvalue()


def test_distance_sums_steps_from_the_first_pose_not_the_origin():
    tracker = chase.ChaseTracker()
    # 3-4-5 triangles: steps of 5, 0 and 5.
    assert tracker.add_chaser(3.0, 4.0, 0) == (0.0, -1.0)
    assert tracker.add_chaser(6.0, 8.0, 10)[0] == pytest.approx(5.0)
    assert tracker.add_chaser(6.0, 8.0, 20)[0] == pytest.approx(5.0)
    assert tracker.add_chaser(9.0, 4.0, 30)[0] == pytest.approx(10.0)
    assert tracker.distance_travelled == pytest.approx(10.0)
    assert tracker.pose_count == 4


def test_distance_to_target_is_minus_one_until_a_target_arrives():
    tracker = chase.ChaseTracker()
    assert tracker.add_chaser(1.0, 1.0, 0)[1] == -1.0
    tracker.add_target(4.0, 5.0)
    assert tracker.add_chaser(1.0, 1.0, 1)[1] == pytest.approx(5.0)
    tracker.add_target(1.0, 3.0)
    tracker.add_target(1.0, 2.0)  # only the last target counts
    assert tracker.add_chaser(1.0, 1.0, 2)[1] == pytest.approx(1.0)


def test_duration_and_velocity_use_the_first_and_last_record_times():
    tracker = chase.ChaseTracker()
    tracker.add_chaser(0.5, 0.5, 1_000_000_000)
    tracker.add_chaser(0.5, 2.5, 1_500_000_000)
    tracker.add_chaser(0.5, 4.5, 5_000_000_000)
    assert tracker.duration == pytest.approx(4.0)
    assert tracker.average_velocity == pytest.approx(4.0 / 4.0)


def test_duration_keeps_nanoseconds_of_large_epoch_times():
    tracker = chase.ChaseTracker()
    tracker.add_chaser(0.0, 0.0, 1699192800_000000001)
    tracker.add_chaser(0.0, 0.0, 1699192834_560000001)
    assert tracker.duration == pytest.approx(34.56, abs=1e-12)


@pytest.mark.parametrize('poses', [0, 1])
def test_no_velocity_without_a_duration(poses):
    tracker = chase.ChaseTracker()
    for _ in range(poses):
        tracker.add_chaser(2.0, 2.0, 7)
    assert tracker.duration == 0.0
    assert tracker.average_velocity is None


def test_two_poses_at_one_record_time_have_no_velocity():
    tracker = chase.ChaseTracker()
    tracker.add_chaser(0.0, 0.0, 7)
    tracker.add_chaser(3.0, 4.0, 7)
    assert tracker.distance_travelled == pytest.approx(5.0)
    assert tracker.average_velocity is None


@pytest.mark.parametrize('path, expected', [
    ('chase.bag', 'chase_processed.bag'),
    ('dir/chase_mouse_2023-11-05-14-24-49.bag',
     'dir/chase_mouse_2023-11-05-14-24-49_processed.bag'),
    ('/abs/x.bag.bag', '/abs/x.bag_processed.bag'),
    ('killed.bag.active', 'killed.bag.active_processed.bag'),
    ('recording', 'recording_processed.bag'),
    ('old.BAG', 'old.BAG_processed.bag'),
])
def test_processed_bag_path(path, expected):
    assert chase.processed_bag_path(path) == expected


def test_report_lines_are_exactly_the_assignment_format():
    lines = chase.report_lines('chase_second_turtle_2023-11-05-14-24-49.bag', '/turtle2/pose',
                               12.3449, 34.555, 56.781, 1234,
                               'chase_second_turtle_2023-11-05-14-24-49_processed.bag')
    assert list(lines) == [
        'Processing input bag: chase_second_turtle_2023-11-05-14-24-49.bag',
        'Target pose topic: /turtle2/pose',
        'Chaser turtle statistics:',
        'Covered distance: 12.34 TurtleSim units',
        'Average velocity: 56.78 TurtleSim units/s',
        'Chase session duration: 34.55 s',  # the double nearest 34.555 lies below it
        'Wrote 1234 messages to chase_second_turtle_2023-11-05-14-24-49_processed.bag',
    ]


def test_report_shows_an_undefined_velocity_as_zero():
    lines = chase.report_lines('a.bag', '/t', 0.0, 0.0, None, 2, 'a_processed.bag')
    assert lines[3:6] == ('Covered distance: 0.00 TurtleSim units',
                          'Average velocity: 0.00 TurtleSim units/s',
                          'Chase session duration: 0.00 s')


def _stamped(message):
    message.header.stamp = genpy.Time(12, 5)
    message.header.frame_id = 'a_long_frame_name_to_shift_the_fields'
    return message


POSITION_CASES = [
    (chase_recording.pose_class(),
     lambda: chase_recording.pose_class()(x=1.5, y=-2.25, theta=3.0)),
    (Point, lambda: Point(x=1.5, y=-2.25, z=9.0)),
    (Pose2D, lambda: Pose2D(x=1.5, y=-2.25, theta=1.0)),
    (Pose, lambda: Pose(position=Point(x=1.5, y=-2.25))),
    (PoseStamped, lambda: _stamped(PoseStamped(pose=Pose(position=Point(x=1.5, y=-2.25))))),
    (PointStamped, lambda: _stamped(PointStamped(point=Point(x=1.5, y=-2.25)))),
    (Odometry, lambda: _stamped(Odometry(child_frame_id='base', pose=PoseWithCovariance(
        pose=Pose(position=Point(x=1.5, y=-2.25)))))),
]


@pytest.mark.parametrize('msg_class, make', POSITION_CASES,
                         ids=[case[0]._type for case in POSITION_CASES])
def test_pose_reader_finds_x_and_y(msg_class, make):
    read = chase.PoseReader('a.bag', '/target')
    assert read(make()) == (1.5, -2.25)
    # A message read back from its bytes, as rosbag gives it.
    assert read(msg_class().deserialize(serialize(make()))) == (1.5, -2.25)


def test_pose_reader_keeps_float32_values_exactly():
    pose = chase_recording.pose_class()(x=5.544445, y=0.1)
    decoded = chase_recording.pose_class()().deserialize(serialize(pose))
    assert chase.PoseReader('a.bag', '/p')(decoded) == (decoded.x, decoded.y)
    assert decoded.x != 5.544445  # really a float32


@pytest.mark.parametrize('msg_class', [String, Twist, LaserScan])
def test_pose_reader_rejects_types_without_a_position(msg_class):
    with pytest.raises(Lab3Error, match='/cmd carries %s, which has no x and y'
                       % msg_class._type):
        chase.PoseReader('a.bag', '/cmd')(msg_class())


def test_a_topic_of_one_type_refuses_a_second_and_any_topic_takes_several():
    chaser = chase.PoseReader('a.bag', '/turtle1/pose', one_type=True)
    target = chase.PoseReader('a.bag', '/t')
    for read in (chaser, target):
        assert read(Point(x=1.0, y=2.0)) == (1.0, 2.0)
    assert target(Pose2D(x=3.0, y=4.0)) == (3.0, 4.0)
    assert chaser(Point(x=5.0, y=6.0)) == (5.0, 6.0)
    with pytest.raises(Lab3Error, match='^a.bag carries several message types on '
                       '/turtle1/pose: geometry_msgs/Point, geometry_msgs/Pose2D$'):
        chaser(Pose2D(x=3.0, y=4.0))


def _message_class(name, definition):
    return genpy.dynamic.generate_dynamic(name, definition)[name]


def test_one_type_is_one_definition_too():
    """Two definitions under one type name are two types (rosbag writes one of them)."""
    read = chase.PoseReader('a.bag', '/turtle1/pose', one_type=True)
    first = _message_class('turtlesim/Pose', 'float32 x\nfloat32 y\n')
    second = _message_class('turtlesim/Pose', 'float64 x\nfloat64 y\nfloat64 theta\n')
    assert first._md5sum != second._md5sum
    assert read(first(x=1.0, y=2.0)) == (1.0, 2.0)
    with pytest.raises(Lab3Error, match='several message types on /turtle1/pose'):
        read(second(x=1.0, y=2.0))


ODD_DEFINITIONS = {
    'strings': 'string x\nstring y\n',
    'vectors': 'geometry_msgs/Vector3 x\ngeometry_msgs/Vector3 y\n' + '=' * 80
               + '\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n',
    'arrays': 'float64[] x\nfloat64[] y\n',
    'a string pose': 'string pose\n',
    'an array position': 'float64[2] position\n',
}


@pytest.mark.parametrize('definition', list(ODD_DEFINITIONS.values()), ids=list(ODD_DEFINITIONS))
def test_fields_that_are_not_numbers_nor_messages_are_no_position(definition):
    message = _message_class('my_msgs/Odd', definition)()
    with pytest.raises(Lab3Error, match='/t carries my_msgs/Odd, which has no x and y'):
        chase.PoseReader('a.bag', '/t')(message)


def test_a_definition_rosbag_could_not_parse_is_named():
    """rosbag gives a class without fields for a definition it cannot parse."""
    empty = _message_class('turtlesim/Pose', '')
    with pytest.raises(Lab3Error, match='^a.bag: the definition of turtlesim/Pose on /t in '
                                        'the bag does not parse$'):
        chase.PoseReader('a.bag', '/t')(empty())


@pytest.mark.parametrize('bad', [(float('nan'), 1.0), (1.0, float('inf')), (-float('inf'), 0.0)])
def test_non_finite_positions_are_counted_not_summed(bad):
    tracker = chase.ChaseTracker()
    tracker.add_target(*bad)
    assert tracker.add_chaser(0.0, 0.0, 0) == (0.0, -1.0)
    assert tracker.add_chaser(*bad, 10) == (0.0, -1.0)
    assert tracker.add_chaser(3.0, 4.0, 20) == (5.0, -1.0)
    counts = (tracker.pose_count, tracker.unusable_chaser_poses, tracker.unusable_targets)
    assert counts == (3, 1, 1)
    assert tracker.duration == pytest.approx(20e-9)


def test_distance_matches_a_closed_form_circle():
    tracker = chase.ChaseTracker()
    steps = 1000
    for i in range(steps + 1):
        angle = 2 * math.pi * i / steps
        tracker.add_chaser(5 + 2 * math.cos(angle), 5 + 2 * math.sin(angle), i)
    chord = 2 * 2 * math.sin(math.pi / steps)
    assert tracker.distance_travelled == pytest.approx(steps * chord, rel=1e-12)
