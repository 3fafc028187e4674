"""Planar (2D) rigid transforms of point arrays, from the translation and quaternion of a tf.

Task 4 d): the yaw of a yaw-only quaternion is ``2 * atan2(z, w)``; points are rotated by it
and translated. A rotation that is not about z alone (a laser mounted upside down, say)
is applied as the full 3D rotation of the planar points, whose z is then dropped, so the
map stays right on any robot.
"""
import math
from typing import Optional, Tuple

import numpy as np

# A pose as (tx, ty, tz, qx, qy, qz, qw), the fields of a geometry_msgs/Transform.
Pose = Tuple[float, float, float, float, float, float, float]

# |qx|, |qy| at or below this count as a rotation about z alone.
_YAW_ONLY_TOLERANCE = 1e-12


def yaw_from_quaternion(z: float, w: float) -> float:
    """Return the yaw of a rotation about z from its quaternion's z and w (Task 4 d) i)).

    Args:
        z: the quaternion's z (sin of half the angle).
        w: the quaternion's w (cos of half the angle).

    Returns:
        The angle in radians, ``2 * atan2(z, w)``, in (-2 pi, 2 pi].
    """
    return 2.0 * math.atan2(z, w)


def is_yaw_only(qx: float, qy: float) -> bool:
    """Return whether a quaternion with these x and y components rotates about z alone."""
    return abs(qx) <= _YAW_ONLY_TOLERANCE and abs(qy) <= _YAW_ONLY_TOLERANCE


def rotate_translate(x: np.ndarray, y: np.ndarray, yaw: float, tx: float,
                     ty: float) -> Tuple[np.ndarray, np.ndarray]:
    """Rotate planar points by ``yaw`` about the origin, then translate them by (tx, ty).

    Args:
        x, y: equal-length float arrays of point coordinates.
        yaw: rotation angle (rad, counter-clockwise).
        tx, ty: translation (m).

    Returns:
        (x', y') as new float64 arrays.
    """
    cos_yaw = math.cos(yaw)
    sin_yaw = math.sin(yaw)
    return tx + cos_yaw * x - sin_yaw * y, ty + sin_yaw * x + cos_yaw * y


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
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    qx, qy, qz, qw = qx / norm, qy / norm, qz / norm, qw / norm
    # First two rows (x and y outputs) and first two columns (z = 0 input) of R(q).
    r00 = 1.0 - 2.0 * (qy * qy + qz * qz)
    r01 = 2.0 * (qx * qy - qz * qw)
    r10 = 2.0 * (qx * qy + qz * qw)
    r11 = 1.0 - 2.0 * (qx * qx + qz * qz)
    return tx + r00 * x + r01 * y, ty + r10 * x + r11 * y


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
