"""Planar (2D) rigid transforms of point arrays, from the translation and quaternion of a tf.

Task 4 d): the yaw of a yaw-only quaternion is ``2 * atan2(z, w)``; points are rotated by it
and translated. A rotation that is not about z alone (a laser mounted upside down, say)
is applied as the full 3D rotation of the planar points, whose z is then dropped, so the
map stays right on any robot.
"""
import math
from typing import Optional, Tuple

import numpy as np

# Task 4 d) i): the yaw is 2 * atan2(z, w); points are rotated by it, then translated.
# Both live in the package's one geometry module; these names are the Task's.
from lab3_0036465831.geometry import rotate_translate, yaw_from_quaternion

__all__ = ['Pose', 'is_yaw_only', 'planar_rotation', 'pose_from_transform', 'poses_equal',
           'rotate_translate', 'transform_points', 'yaw_from_quaternion']

# A pose as (tx, ty, tz, qx, qy, qz, qw), the fields of a geometry_msgs/Transform.
Pose = Tuple[float, float, float, float, float, float, float]

# |qx|, |qy| at or below this count as a rotation about z alone.
_YAW_ONLY_TOLERANCE = 1e-12


def is_yaw_only(qx: float, qy: float) -> bool:
    """Return whether a quaternion with these x and y components rotates about z alone."""
    return abs(qx) <= _YAW_ONLY_TOLERANCE and abs(qy) <= _YAW_ONLY_TOLERANCE


def transform_points(x: np.ndarray, y: np.ndarray, pose: Pose) -> Tuple[np.ndarray, np.ndarray]:
    """Express planar points (z = 0) of a child frame in the parent frame of ``pose``.

    A yaw-only rotation goes through ``yaw_from_quaternion`` and ``rotate_translate``
    (the assignment's method). Any other rotation is applied in 3D from the normalised
    quaternion and the resulting z is dropped.

    Args:
        x, y: equal-length float arrays (child frame, m).
        pose: (tx, ty, tz, qx, qy, qz, qw) of the child frame in the parent frame.

    Returns:
        (x', y') in the parent frame.
    """
    tx, ty, _, qx, qy, qz, qw = pose
    if is_yaw_only(qx, qy):
        return rotate_translate(x, y, yaw_from_quaternion(qz, qw), tx, ty)
    r00, r01, r10, r11 = planar_rotation(pose)
    return tx + r00 * x + r01 * y, ty + r10 * x + r11 * y


def planar_rotation(pose: Pose) -> Tuple[float, float, float, float]:
    """Return how ``pose`` maps the x-y plane: the 2x2 top-left block of its rotation.

    For a yaw-only rotation this is ``[[cos, -sin], [sin, cos]]`` of the yaw
    ``2 * atan2(z, w)``; otherwise the first two rows and columns of the rotation matrix of
    the normalised quaternion (points with z = 0 in, z of the result dropped).

    Args:
        pose: (tx, ty, tz, qx, qy, qz, qw).

    Returns:
        (r00, r01, r10, r11).
    """
    _, _, _, qx, qy, qz, qw = pose
    if is_yaw_only(qx, qy):
        yaw = yaw_from_quaternion(qz, qw)
        cos_yaw, sin_yaw = math.cos(yaw), math.sin(yaw)
        return cos_yaw, -sin_yaw, sin_yaw, cos_yaw
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    qx, qy, qz, qw = qx / norm, qy / norm, qz / norm, qw / norm
    return (1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy - qz * qw),
            2.0 * (qx * qy + qz * qw), 1.0 - 2.0 * (qx * qx + qz * qz))


def pose_from_transform(transform) -> Pose:
    """Return the pose tuple of a geometry_msgs/Transform (or anything with its fields).

    Args:
        transform: an object with ``translation.{x,y,z}`` and ``rotation.{x,y,z,w}``.

    Returns:
        (tx, ty, tz, qx, qy, qz, qw) as floats.
    """
    translation = transform.translation
    rotation = transform.rotation
    return (float(translation.x), float(translation.y), float(translation.z),
            float(rotation.x), float(rotation.y), float(rotation.z), float(rotation.w))


def poses_equal(first: Optional[Pose], second: Optional[Pose], tolerance: float = 0.0) -> bool:
    """Return whether two poses are identical (Task 4 g)), or within ``tolerance`` per field.

    ``None`` (no pose yet) equals nothing, not even another ``None``.

    Args:
        first, second: pose tuples or None.
        tolerance: largest allowed absolute difference per field; 0 means bit-identical.

    Returns:
        True when every translation and rotation field matches.
    """
    if first is None or second is None:
        return False
    return all(abs(a - b) <= tolerance for a, b in zip(first, second))
