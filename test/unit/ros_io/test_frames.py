"""Tests of lab3_0036465831.ros_io.frames."""
import pytest
import rospy
from geometry_msgs.msg import TransformStamped

from lab3_0036465831.ros_io.frames import normalize_frame_id
from lab3_testing.compiled_ros import module


@pytest.mark.parametrize('frame_id, expected', [
    ('map', 'map'),
    ('/map', 'map'),
    ('//map', 'map'),
    ('/robot/base_link', 'robot/base_link'),
    ('robot/base_link', 'robot/base_link'),
    ('', ''),
    (2, '2'),  # rosparam reads _robot_frame_id:=2 as a number
])
def test_normalize_frame_id(frame_id, expected):
    assert normalize_frame_id(frame_id) == expected


def _buffer_with(tf2_ros, parent, child):
    buffer = tf2_ros.Buffer(debug=False)
    transform = TransformStamped()
    transform.header.stamp = rospy.Time(10)
    transform.header.frame_id = parent
    transform.child_frame_id = child
    transform.transform.translation.x = 1.25
    transform.transform.rotation.w = 1.0
    buffer.set_transform(transform, 'test')
    return buffer


@pytest.mark.parametrize('parent, child', [('/map', '/base_link'), ('map', 'base_link')])
def test_normalized_ids_are_what_tf2_looks_up(parent, child):
    # tf2 stores '/map' as 'map' but refuses '/map' in a lookup; normalised ids work.
    tf2_ros = module('tf2_ros')
    buffer = _buffer_with(tf2_ros, parent, child)
    with pytest.raises(tf2_ros.InvalidArgumentException, match='cannot start with'):
        buffer.lookup_transform('/map', 'base_link', rospy.Time())
    found = buffer.lookup_transform(normalize_frame_id('/map'), normalize_frame_id('/base_link'),
                                    rospy.Time())
    assert found.transform.translation.x == 1.25
    assert found.header.frame_id == 'map'
