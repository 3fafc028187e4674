"""Planar geometry used throughout the package: angles, SE(2) poses, quaternions, grids.

Every module that wraps an angle, composes planar poses, turns a yaw into a quaternion or
back, composes rotations, or pools and grows a boolean grid calls these functions; nothing
else in the package spells them out again. Scalars in, scalars out, or numpy arrays in,
numpy arrays out: a pose whose fields are arrays is many poses at once.

A scalar angle goes through ``math.cos``/``math.sin`` and an array through numpy's: the two
differ in the last bit on many machines, and each caller keeps the kind it always had, so
generated data does not change with the machine's numpy build.
"""
from __future__ import annotations

import math
from typing import NamedTuple, Tuple, Union

import numpy as np

ArrayOrFloat = Union[float, np.ndarray]
# A quaternion as (x, y, z, w), the field order of geometry_msgs/Quaternion.
Quaternion = Tuple[float, float, float, float]
Vector3 = Tuple[float, float, float]

TWO_PI = 2.0 * math.pi


class Pose2D(NamedTuple):
    """A planar pose: metres and radians."""

    x: float
    y: float
    yaw: float


def wrap_angle(angle: ArrayOrFloat) -> ArrayOrFloat:
    """Wrap an angle (or an array of angles) to [-pi, pi).

    Args:
        angle: radians, a float or a numpy array.

    Returns:
        The same angle in [-pi, pi), of the same kind as the input.
    """
    return (angle + math.pi) % TWO_PI - math.pi


def _cos_sin(angle: ArrayOrFloat) -> Tuple[ArrayOrFloat, ArrayOrFloat]:
    """Return (cos, sin) of an angle: math's for a scalar, numpy's for an array."""
    if isinstance(angle, np.ndarray):
        return np.cos(angle), np.sin(angle)
    return math.cos(angle), math.sin(angle)


def rotate_translate(x: ArrayOrFloat, y: ArrayOrFloat, yaw: ArrayOrFloat, tx: ArrayOrFloat,
                     ty: ArrayOrFloat) -> Tuple[ArrayOrFloat, ArrayOrFloat]:
    """Rotate planar points by ``yaw`` about the origin, then translate them by (tx, ty).

    Args:
        x, y: point coordinates (floats or equal-length arrays).
        yaw: rotation angle (rad, counter-clockwise), one or one per point.
        tx, ty: translation (m), one or one per point.

    Returns:
        (x', y'), ``tx + cos(yaw) x - sin(yaw) y`` and ``ty + sin(yaw) x + cos(yaw) y``.
    """
    cos_yaw, sin_yaw = _cos_sin(yaw)
    return tx + cos_yaw * x - sin_yaw * y, ty + sin_yaw * x + cos_yaw * y


def compose(pose: Pose2D, local: Pose2D) -> Pose2D:
    """Return ``pose (+) local``: a pose given in ``pose``'s frame, expressed in the world.

    Args:
        pose: the frame's pose in the world.
        local: a pose in that frame.

    Returns:
        ``local`` in world coordinates, its yaw wrapped to [-pi, pi).
    """
    x, y = rotate_translate(local.x, local.y, pose.yaw, pose.x, pose.y)
    return Pose2D(x, y, wrap_angle(pose.yaw + local.yaw))


def relative(origin: Pose2D, pose: Pose2D) -> Pose2D:
    """Return ``pose`` expressed in the frame ``origin``: the inverse of :func:`compose`.

    Args:
        origin: the frame's pose in the world.
        pose: a pose in the world.

    Returns:
        ``pose`` in the frame ``origin``, its yaw wrapped to [-pi, pi).
    """
    cos_yaw, sin_yaw = _cos_sin(origin.yaw)
    dx, dy = pose.x - origin.x, pose.y - origin.y
    return Pose2D(dx * cos_yaw + dy * sin_yaw, dy * cos_yaw - dx * sin_yaw,
                  wrap_angle(pose.yaw - origin.yaw))


def transform_xy(pose: Pose2D, points: np.ndarray) -> np.ndarray:
    """Express an (N, 2) array of points given in ``pose``'s frame in the world (N, 2)."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return np.column_stack(rotate_translate(points[:, 0], points[:, 1], pose.yaw, pose.x,
                                            pose.y))


def yaw_from_quaternion(z: float, w: float) -> float:
    """Return the yaw of a rotation about z from its quaternion's z and w.

    Args:
        z: the quaternion's z (sin of half the angle).
        w: the quaternion's w (cos of half the angle).

    Returns:
        The angle in radians, ``2 * atan2(z, w)``, in (-2 pi, 2 pi].
    """
    return 2.0 * math.atan2(z, w)


def rpy_from_quaternion(rotation: Quaternion) -> Vector3:
    """Return (roll, pitch, yaw) in radians of a unit (x, y, z, w) quaternion.

    The fixed-axis x, y, z angles (``R = Rz(yaw) Ry(pitch) Rx(roll)``) that tf_echo prints
    as "RPY". For a rotation about z alone, yaw is :func:`yaw_from_quaternion` wrapped to
    (-pi, pi]; for any other (a laser mounted upside down) only this yaw is right.
    """
    x, y, z, w = rotation
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def quaternion_from_yaw(yaw: float) -> Quaternion:
    """Return the quaternion (x, y, z, w) of a rotation by ``yaw`` about z.

    The yaw is used as given (not wrapped), so the sign of w follows it: wrap it first
    with :func:`wrap_angle` for a quaternion whose w is never negative.
    """
    half = 0.5 * yaw
    return (0.0, 0.0, math.sin(half), math.cos(half))


def quaternion_multiply(a: Quaternion, b: Quaternion) -> Quaternion:
    """Return the Hamilton product ``a * b`` of two (x, y, z, w) quaternions.

    The rotation ``a * b`` applies ``b`` first, then ``a`` (the composition of a parent's
    rotation ``a`` with a child's ``b`` along a tf chain).
    """
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def rotate_vector(rotation: Quaternion, vector: Vector3) -> Vector3:
    """Rotate a 3D vector by a unit (x, y, z, w) quaternion: ``v + 2 w (q x v) + 2 q x (q x v)``.
    """
    qx, qy, qz, qw = rotation
    vx, vy, vz = vector
    cx, cy, cz = qy * vz - qz * vy, qz * vx - qx * vz, qx * vy - qy * vx
    ddx, ddy, ddz = qy * cz - qz * cy, qz * cx - qx * cz, qx * cy - qy * cx
    return (vx + 2 * (qw * cx + ddx), vy + 2 * (qw * cy + ddy), vz + 2 * (qw * cz + ddz))


def compose_transforms(first: Tuple[Vector3, Quaternion],
                       second: Tuple[Vector3, Quaternion]) -> Tuple[Vector3, Quaternion]:
    """Return ``first * second`` of two 3D rigid transforms given as (translation, rotation).

    ``second`` is a child frame's transform in ``first``'s child frame; the result is that
    child in ``first``'s parent (the composition of two edges along a tf chain).
    """
    (tx, ty, tz), rotation = first
    vx, vy, vz = rotate_vector(rotation, second[0])
    return (tx + vx, ty + vy, tz + vz), quaternion_multiply(rotation, second[1])


def pool_any(grid: np.ndarray, block: int) -> np.ndarray:
    """Pool a boolean grid into ``block`` x ``block`` blocks: a block is set if any cell is.

    A partial block at the far edges counts the cells it has.

    Args:
        grid: (rows, cols) boolean array.
        block: block size in cells, at least 1.

    Returns:
        (ceil(rows / block), ceil(cols / block)) boolean array.
    """
    if block < 1:
        raise ValueError('block must be at least 1, got %r' % (block,))
    rows, cols = grid.shape
    coarse_rows, coarse_cols = -(-rows // block), -(-cols // block)
    padded = np.zeros((coarse_rows * block, coarse_cols * block), dtype=bool)
    padded[:rows, :cols] = grid
    return padded.reshape(coarse_rows, block, coarse_cols, block).any(axis=(1, 3))


def dilate(grid: np.ndarray, radius: int, disc: bool = True) -> np.ndarray:
    """Grow the set cells of a boolean grid by ``radius`` cells.

    Args:
        grid: (rows, cols) boolean array.
        radius: how far to grow, in cells (0 returns a copy).
        disc: grow by a disc of that radius (cells with ``dr**2 + dc**2 <= radius**2``);
            otherwise by a square (Chebyshev distance).

    Returns:
        A new boolean array of the same shape; cells outside the grid count as unset.
    """
    grid = np.asarray(grid, dtype=bool)
    rows, cols = grid.shape
    grown = grid.copy()
    for d_row in range(-radius, radius + 1):
        for d_col in range(-radius, radius + 1):
            outside_disc = d_row * d_row + d_col * d_col > radius * radius
            if (d_row == 0 and d_col == 0) or (disc and outside_disc):
                continue
            grown[max(0, d_row):rows + min(0, d_row), max(0, d_col):cols + min(0, d_col)] |= \
                grid[max(0, -d_row):rows + min(0, -d_row), max(0, -d_col):cols + min(0, -d_col)]
    return grown
