"""Unit tests of lab3_0036465831.core.planar, checked against tf2_geometry_msgs."""
import math

import numpy as np
import pytest
import rospy
from geometry_msgs.msg import PointStamped, TransformStamped

from lab3_0036465831.core.planar import (pose_from_transform, poses_equal, rotate_translate,
                                         transform_points, yaw_from_quaternion)

from lab3_testing.compiled_ros import module


def _transform(tx, ty, tz, qx, qy, qz, qw):
    stamped = TransformStamped()
    stamped.header.frame_id = 'map'
    stamped.child_frame_id = 'laser'
    t = stamped.transform
    t.translation.x, t.translation.y, t.translation.z = tx, ty, tz
    t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w = qx, qy, qz, qw
    return stamped


def _tf2_xy(stamped, x, y):
    tf2_geometry_msgs = module('tf2_geometry_msgs')
    out = []
    for px, py in zip(x, y):
        point = PointStamped()
        point.header.frame_id = 'laser'
        point.header.stamp = rospy.Time(0)
        point.point.x, point.point.y = px, py
        result = tf2_geometry_msgs.do_transform_point(point, stamped).point
        out.append((result.x, result.y))
    return np.array(out)


@pytest.mark.parametrize('yaw', [0.0, 0.3, -1.2, math.pi / 2, math.pi, -math.pi, 3.0, 5.5])
def test_yaw_from_quaternion_recovers_the_angle(yaw):
    recovered = yaw_from_quaternion(math.sin(yaw / 2), math.cos(yaw / 2))
    assert math.cos(recovered) == pytest.approx(math.cos(yaw), abs=1e-12)
    assert math.sin(recovered) == pytest.approx(math.sin(yaw), abs=1e-12)


def test_rotate_translate_closed_form():
    x, y = rotate_translate(np.array([1.0, 0.0]), np.array([0.0, 2.0]), math.pi / 2, 3.0, -1.0)
    assert x == pytest.approx([3.0, 1.0]) and y == pytest.approx([0.0, -1.0])


POSES = [
    (1.0, -2.0, 0.3, 0.0, 0.0, math.sin(0.35), math.cos(0.35)),
    (-5.0, 7.5, 0.0, 0.0, 0.0, math.sin(-1.4), math.cos(-1.4)),
    (0.2, 0.0, 0.25, 1.0, 0.0, 0.0, 0.0),  # laser mounted upside down
    (0.3, -0.1, 0.0, 0.0, math.sin(0.1), 0.0, math.cos(0.1)),  # pitched
    (2.0, 1.0, 0.5, 0.1, -0.2, 0.3, 0.9),  # not normalised
]


@pytest.mark.parametrize('pose', POSES)
def test_transform_points_equals_tf2(pose):
    rng = np.random.default_rng(3)
    x, y = rng.uniform(-10, 10, 50), rng.uniform(-10, 10, 50)
    stamped = _transform(*pose)
    norm = math.sqrt(sum(q * q for q in pose[3:]))
    normalised = _transform(*(pose[:3] + tuple(q / norm for q in pose[3:])))
    got = np.column_stack(transform_points(x, y, pose_from_transform(stamped.transform)))
    assert got == pytest.approx(_tf2_xy(normalised, x, y), abs=1e-9)


def test_poses_equal():
    pose = POSES[0]
    assert poses_equal(pose, tuple(pose))
    assert not poses_equal(pose, pose[:6] + (pose[6] + 1e-15,))
    assert poses_equal(pose, pose[:6] + (pose[6] + 1e-15,), tolerance=1e-12)
    assert not poses_equal(None, pose) and not poses_equal(None, None)
