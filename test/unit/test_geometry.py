"""The shared planar geometry: closed-form cases and tf.transformations as the reference."""
import math

import numpy as np
import pytest

from lab3_0036465831 import geometry
from lab3_0036465831.geometry import Pose2D

from lab3_testing.compiled_ros import module


@pytest.fixture
def transformations():
    return module('tf.transformations')


@pytest.mark.parametrize('angle, wrapped', [
    (0.0, 0.0), (math.pi, -math.pi), (-math.pi, -math.pi), (3 * math.pi, -math.pi),
    (2 * math.pi + 0.5, 0.5), (-2 * math.pi - 0.5, -0.5), (7.0, 7.0 - 2 * math.pi),
])
def test_wrap_angle_scalar(angle, wrapped):
    assert geometry.wrap_angle(angle) == pytest.approx(wrapped, abs=1e-12)


def test_wrap_angle_array_stays_in_range_and_keeps_the_direction():
    angles = np.linspace(-50.0, 50.0, 10001)
    wrapped = geometry.wrap_angle(angles)
    assert wrapped.min() >= -math.pi and wrapped.max() < math.pi
    np.testing.assert_allclose(np.cos(wrapped), np.cos(angles), atol=1e-9)
    np.testing.assert_allclose(np.sin(wrapped), np.sin(angles), atol=1e-9)


def _matrix(pose):
    return np.array([[math.cos(pose.yaw), -math.sin(pose.yaw), pose.x],
                     [math.sin(pose.yaw), math.cos(pose.yaw), pose.y],
                     [0.0, 0.0, 1.0]])


def _pose(matrix):
    return Pose2D(matrix[0, 2], matrix[1, 2], math.atan2(matrix[1, 0], matrix[0, 0]))


@pytest.mark.parametrize('a, b', [
    (Pose2D(1.0, 2.0, 0.3), Pose2D(-0.5, 4.0, 2.9)),
    (Pose2D(-3.0, 0.0, -3.1), Pose2D(0.0, 0.0, -0.2)),
    (Pose2D(0.0, 0.0, 0.0), Pose2D(5.0, -1.0, 1.0)),
])
def test_compose_and_relative_agree_with_homogeneous_matrices(a, b):
    composed = geometry.compose(a, b)
    expected = _pose(_matrix(a) @ _matrix(b))
    assert composed.x == pytest.approx(expected.x)
    assert composed.y == pytest.approx(expected.y)
    assert geometry.wrap_angle(composed.yaw - expected.yaw) == pytest.approx(0.0, abs=1e-12)
    back = geometry.relative(a, composed)
    assert back.x == pytest.approx(b.x) and back.y == pytest.approx(b.y)
    assert geometry.wrap_angle(back.yaw - b.yaw) == pytest.approx(0.0, abs=1e-12)


def test_transform_xy_matches_compose_point_by_point():
    pose = Pose2D(2.0, -1.0, 0.7)
    points = np.array([[1.0, 0.0], [0.0, 2.0], [-3.0, 0.5]])
    out = geometry.transform_xy(pose, points)
    for (x, y), (ox, oy) in zip(points, out):
        expected = geometry.compose(pose, Pose2D(x, y, 0.0))
        assert (ox, oy) == pytest.approx((expected.x, expected.y))


@pytest.mark.parametrize('yaw', [0.0, 0.4, -1.2, math.pi - 1e-9, -math.pi + 1e-9, 2.5])
def test_quaternion_from_yaw_matches_tf_and_round_trips(yaw, transformations):
    q = geometry.quaternion_from_yaw(yaw)
    np.testing.assert_allclose(q, transformations.quaternion_from_euler(0.0, 0.0, yaw),
                               atol=1e-12)
    assert geometry.yaw_from_quaternion(q[2], q[3]) == pytest.approx(yaw, abs=1e-9)


def test_quaternion_multiply_matches_tf(transformations):
    rng = np.random.default_rng(4)
    for _ in range(20):
        a = rng.normal(size=4)
        b = rng.normal(size=4)
        a /= np.linalg.norm(a)
        b /= np.linalg.norm(b)
        np.testing.assert_allclose(geometry.quaternion_multiply(tuple(a), tuple(b)),
                                   transformations.quaternion_multiply(a, b), atol=1e-12)


def test_pool_any_sets_a_block_when_any_cell_is_set_including_partial_blocks():
    grid = np.zeros((5, 7), dtype=bool)
    grid[0, 0] = True
    grid[4, 6] = True
    pooled = geometry.pool_any(grid, 2)
    assert pooled.shape == (3, 4)
    assert pooled[0, 0] and pooled[2, 3]
    assert pooled.sum() == 2
    with pytest.raises(ValueError, match='block'):
        geometry.pool_any(grid, 0)


@pytest.mark.parametrize('disc', [True, False])
def test_dilate_grows_by_the_disc_or_square_of_the_radius(disc):
    grid = np.zeros((11, 11), dtype=bool)
    grid[5, 5] = True
    grown = geometry.dilate(grid, 3, disc=disc)
    rows, cols = np.nonzero(grown)
    if disc:
        expected = {(r, c) for r in range(11) for c in range(11)
                    if (r - 5) ** 2 + (c - 5) ** 2 <= 9}
    else:
        expected = {(r, c) for r in range(2, 9) for c in range(2, 9)}
    assert set(zip(rows.tolist(), cols.tolist())) == expected
    assert not geometry.dilate(np.zeros((3, 3), dtype=bool), 2).any()
    np.testing.assert_array_equal(geometry.dilate(grid, 0), grid)


def test_dilate_clips_at_the_grid_edges():
    grid = np.zeros((4, 4), dtype=bool)
    grid[0, 0] = True
    grown = geometry.dilate(grid, 1, disc=False)
    assert grown.sum() == 4


def test_compose_of_array_poses_equals_compose_pose_by_pose():
    rng = np.random.default_rng(5)
    x, y, yaw = rng.uniform(-5, 5, 20), rng.uniform(-5, 5, 20), rng.uniform(-9, 9, 20)
    local = Pose2D(0.3, -0.1, 0.2)
    many = geometry.compose(Pose2D(x, y, yaw), local)
    for index in range(20):
        one = geometry.compose(Pose2D(x[index], y[index], float(yaw[index])), local)
        assert (many.x[index], many.y[index]) == pytest.approx((one.x, one.y), abs=1e-12)
        assert many.yaw[index] == pytest.approx(one.yaw, abs=1e-12)
    assert many.yaw.min() >= -math.pi and many.yaw.max() < math.pi


def test_rotate_translate_closed_form_for_arrays_of_angles():
    x, y = geometry.rotate_translate(1.0, 0.0, np.array([0.0, math.pi / 2, math.pi]),
                                     np.array([1.0, 2.0, 3.0]), 0.5)
    np.testing.assert_allclose(x, [2.0, 2.0, 2.0], atol=1e-12)
    np.testing.assert_allclose(y, [0.5, 1.5, 0.5], atol=1e-12)


def test_compose_transforms_matches_tf_matrices(transformations):
    rng = np.random.default_rng(6)
    for _ in range(20):
        qa, qb = rng.normal(size=4), rng.normal(size=4)
        qa /= np.linalg.norm(qa)
        qb /= np.linalg.norm(qb)
        ta, tb = rng.uniform(-3, 3, 3), rng.uniform(-3, 3, 3)
        expected = (transformations.concatenate_matrices(
            transformations.translation_matrix(ta), transformations.quaternion_matrix(qa))
            @ transformations.concatenate_matrices(
                transformations.translation_matrix(tb), transformations.quaternion_matrix(qb)))
        translation, rotation = geometry.compose_transforms((tuple(ta), tuple(qa)),
                                                            (tuple(tb), tuple(qb)))
        np.testing.assert_allclose(translation, expected[:3, 3], atol=1e-12)
        np.testing.assert_allclose(transformations.quaternion_matrix(rotation)[:3, :3],
                                   expected[:3, :3], atol=1e-12)
    assert geometry.rotate_vector((0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4)),
                                  (1.0, 0.0, 2.0)) == pytest.approx((0.0, 1.0, 2.0))
