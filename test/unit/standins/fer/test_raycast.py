"""raycast: beam ranges against hand-computed geometry and a brute-force reference."""
import math

import numpy as np
import pytest

from lab3_0036465831.standins.fer import raycast
from lab3_0036465831.core.scan_geometry import beam_angles

ANGLE_MIN = -3.0 * math.pi / 4.0
INCREMENT = math.radians(0.25)
BEAMS = 1081


def _cast(origin, heading, segments, angle_min=ANGLE_MIN, increment=INCREMENT, beams=BEAMS):
    ranges, hits = raycast.cast_scans(np.array([origin]), np.array([heading]), angle_min,
                                      increment, beams, np.array(segments, dtype=float))
    return ranges[0], hits[0]


def _brute_force(origins, headings, angle_min, increment, beams, segments):
    """Every beam against every segment: the parametric intersection of ray and segment."""
    angles = headings[:, None] + angle_min + np.arange(beams)[None, :] * increment
    ray = np.stack([np.cos(angles), np.sin(angles)], axis=-1)[:, :, None, :]
    start = segments[None, None, :, 0:2]
    direction = segments[None, None, :, 2:4] - start
    offset = start - origins[:, None, None, :]

    def cross(a, b):
        return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]

    denominator = cross(ray, direction)
    with np.errstate(divide='ignore', invalid='ignore'):
        distance = cross(offset, direction) / denominator
        along = cross(offset, ray) / denominator
    valid = (distance >= 0) & (along >= 0) & (along <= 1) & np.isfinite(distance)
    distance = np.where(valid, distance, np.inf)
    return distance.min(axis=2), np.where(np.isfinite(distance.min(axis=2)),
                                          distance.argmin(axis=2), -1)


def test_beam_angles_follow_angle_min_plus_index_times_increment():
    angles = beam_angles(ANGLE_MIN, INCREMENT, BEAMS)
    assert angles[0] == ANGLE_MIN
    assert angles[131] == pytest.approx(ANGLE_MIN + 131 * INCREMENT)
    assert angles[-1] == pytest.approx(3.0 * math.pi / 4.0)


def test_wall_in_front_gives_distance_over_cosine():
    # A wall x = 5 from y = -10 to 10; the laser at the origin looking along +x.
    ranges, hits = _cast((0.0, 0.0), 0.0, [(5.0, -10.0, 5.0, 10.0)])
    angles = beam_angles(ANGLE_MIN, INCREMENT, BEAMS)
    inside = np.abs(angles) < math.atan2(10.0, 5.0) - 1e-9
    np.testing.assert_allclose(ranges[inside], 5.0 / np.cos(angles[inside]), rtol=1e-12)
    assert ranges[540] == pytest.approx(5.0)
    assert np.all(np.isinf(ranges[np.abs(angles) > math.atan2(10.0, 5.0) + 1e-9]))
    assert set(hits[inside]) == {0}
    assert np.all(hits[~inside & np.isinf(ranges)] == -1)


def test_moved_and_turned_laser_sees_the_wall_in_its_own_frame():
    # Laser at (1, 2) looking along +y; a wall y = 7: straight ahead (beam 540) is 5 m,
    # 45 degrees to the left (beam 720) is 5 * sqrt(2).
    ranges, _ = _cast((1.0, 2.0), math.pi / 2.0, [(-20.0, 7.0, 20.0, 7.0)])
    assert ranges[540] == pytest.approx(5.0)
    assert ranges[720] == pytest.approx(5.0 * math.sqrt(2.0))
    assert ranges[360] == pytest.approx(5.0 * math.sqrt(2.0))
    assert np.isinf(ranges[0]) and np.isinf(ranges[-1])


def test_wall_behind_the_laser_across_the_seam():
    # A wall x = -5 behind the laser spans the +-pi seam; the first and last beams
    # (-135 and +135 degrees) both reach it at 5 / cos(45 degrees).
    ranges, _ = _cast((0.0, 0.0), 0.0, [(-5.0, -20.0, -5.0, 20.0)])
    assert ranges[0] == pytest.approx(5.0 * math.sqrt(2.0))
    assert ranges[-1] == pytest.approx(5.0 * math.sqrt(2.0))
    assert np.isinf(ranges[540])


def test_nearest_of_two_walls_wins_and_names_its_segment():
    segments = [(8.0, -1.0, 8.0, 1.0), (3.0, -1.0, 3.0, 1.0)]
    ranges, hits = _cast((0.0, 0.0), 0.0, segments)
    assert ranges[540] == pytest.approx(3.0)
    assert hits[540] == 1


def test_closed_room_every_beam_hits_at_the_closed_form_distance():
    # Square room 10 x 10 centred on the laser: range = 5 / max(|cos a|, |sin a|).
    room = [(-5, -5, 5, -5), (5, -5, 5, 5), (5, 5, -5, 5), (-5, 5, -5, -5)]
    ranges, hits = _cast((0.0, 0.0), 0.3, room)
    angles = beam_angles(ANGLE_MIN, INCREMENT, BEAMS) + 0.3
    expected = 5.0 / np.maximum(np.abs(np.cos(angles)), np.abs(np.sin(angles)))
    np.testing.assert_allclose(ranges, expected, rtol=1e-9)
    assert np.all(hits >= 0)


def test_batch_matches_brute_force_on_random_segments():
    rng = np.random.default_rng(11)
    segments = rng.uniform(-10.0, 10.0, (40, 4))
    origins = rng.uniform(-8.0, 8.0, (25, 2))
    headings = rng.uniform(-math.pi, math.pi, 25)
    beams = 361
    increment = math.radians(0.75)
    ranges, hits = raycast.cast_scans(origins, headings, ANGLE_MIN, increment, beams, segments)
    expected_ranges, expected_hits = _brute_force(origins, headings, ANGLE_MIN, increment,
                                                  beams, segments)
    finite = np.isfinite(expected_ranges)
    assert np.array_equal(np.isfinite(ranges), finite)
    np.testing.assert_allclose(ranges[finite], expected_ranges[finite], rtol=1e-9)
    assert np.mean(hits[finite] == expected_hits[finite]) > 0.999
    assert np.all(hits[~finite] == -1)


def test_each_scan_of_a_batch_equals_the_scan_cast_alone():
    segments = np.array([(2.0, -3.0, 2.0, 3.0), (-1.0, 4.0, 6.0, 4.0), (-4, -4, -4, 4)])
    origins = np.array([(0.0, 0.0), (0.5, 1.0), (-1.0, -2.0)])
    headings = np.array([0.0, 2.0, -2.5])
    together, _ = raycast.cast_scans(origins, headings, ANGLE_MIN, INCREMENT, BEAMS, segments)
    for index in range(3):
        alone, _ = _cast(origins[index], headings[index], segments)
        np.testing.assert_array_equal(together[index], alone)


def test_no_segments_means_no_hits():
    ranges, hits = _cast((0.0, 0.0), 0.0, np.zeros((0, 4)))
    assert np.all(np.isinf(ranges)) and np.all(hits == -1)


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match='differ in length'):
        raycast.cast_scans(np.zeros((2, 2)), np.zeros(3), ANGLE_MIN, INCREMENT, BEAMS,
                           np.zeros((1, 4)))
    with pytest.raises(ValueError, match='angle_increment must be positive'):
        raycast.cast_scans(np.zeros((1, 2)), np.zeros(1), ANGLE_MIN, 0.0, BEAMS,
                           np.zeros((1, 4)))
