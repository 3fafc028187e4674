"""Unit tests of lab3_0036465831.core.scan_geometry: angles, the beam rule, the projection."""
import math

import numpy as np
import pytest
from laser_geometry import LaserProjection
from sensor_msgs import point_cloud2
from sensor_msgs.msg import LaserScan

from lab3_0036465831.core.scan_geometry import ScanProjector, beam_angles, valid_beams

INF = float('inf')
NAN = float('nan')


def test_beam_angles_follow_task3_formula():
    angles = beam_angles(-3 * math.pi / 4, math.radians(0.25), 1081)
    assert angles.shape == (1081,)
    assert angles[0] == pytest.approx(-3 * math.pi / 4)
    assert angles[131] == pytest.approx(-3 * math.pi / 4 + 131 * math.radians(0.25))
    assert angles[-1] == pytest.approx(3 * math.pi / 4)


@pytest.mark.parametrize('value, expected', [
    (1.0, True), (0.0, False), (0.1, True), (0.099, False), (29.999, True), (30.0, False),
    (31.0, False), (NAN, False), (INF, False), (-INF, False), (-1.0, False),
])
def test_valid_beams_rule(value, expected):
    assert bool(valid_beams(np.array([value]), 0.1, 30.0)[0]) is expected


def test_valid_beams_drops_zero_even_when_range_min_is_zero():
    mask = valid_beams(np.array([0.0, 0.5, 30.0]), 0.0, 30.0)
    assert mask.tolist() == [False, True, False]


def test_nan_limits_make_every_beam_invalid():
    assert not valid_beams(np.array([1.0, 2.0]), NAN, 30.0).any()
    assert not valid_beams(np.array([1.0, 2.0]), 0.0, NAN).any()


def test_projection_matches_closed_form():
    ranges = [1.0, 0.0, 2.0, NAN, 3.0, 40.0]
    x, y = ScanProjector().project(ranges, 0.5, -0.25, 0.05, 30.0)
    expected = [(r * math.cos(0.5 - 0.25 * i), r * math.sin(0.5 - 0.25 * i))
                for i, r in enumerate(ranges) if r in (1.0, 2.0, 3.0)]
    assert np.column_stack((x, y)) == pytest.approx(np.array(expected), abs=1e-12)


@pytest.mark.parametrize('angle_min, angle_increment', [(NAN, 0.1), (0.0, INF), (0.0, NAN)])
def test_bad_angles_give_no_points(angle_min, angle_increment):
    x, y = ScanProjector().project([1.0, 2.0], angle_min, angle_increment, 0.0, 10.0)
    assert x.size == 0 and y.size == 0


def test_empty_scan_gives_no_points():
    x, y = ScanProjector().project([], 0.0, 0.1, 0.0, 10.0)
    assert x.size == 0 and y.size == 0


def test_cache_follows_geometry_changes():
    projector = ScanProjector()
    first = projector.unit_vectors(0.0, 0.1, 10)
    assert projector.unit_vectors(0.0, 0.1, 10)[0] is first[0]
    for key in ((0.0, 0.1, 11), (0.1, 0.1, 10), (0.0, 0.2, 10)):
        cos, sin = projector.unit_vectors(*key)
        angles = key[0] + np.arange(key[2]) * key[1]
        assert cos == pytest.approx(np.cos(angles)) and sin == pytest.approx(np.sin(angles))


def _scan(ranges, angle_min, angle_increment, range_min, range_max):
    scan = LaserScan()
    scan.header.frame_id = 'laser'
    scan.angle_min = angle_min
    scan.angle_increment = angle_increment
    scan.angle_max = angle_min + (len(ranges) - 1) * angle_increment
    scan.range_min = range_min
    scan.range_max = range_max
    scan.ranges = ranges
    return scan


@pytest.mark.parametrize('angle_increment', [math.radians(0.25), -math.radians(0.25)])
def test_projection_equals_laser_geometry_where_range_min_is_positive(angle_increment):
    # laser_geometry's rule (what RViz's LaserScan display draws) is range_min <= r <
    # range_max; with range_min > 0 the node's extra "!= 0" changes nothing.
    rng = np.random.default_rng(7)
    ranges = rng.uniform(0.0, 35.0, 1081)
    ranges[::17] = 0.0
    ranges[::29] = NAN
    ranges[::31] = INF
    ranges[::37] = 30.0
    ranges = ranges.astype(np.float32).tolist()
    scan = _scan(ranges, -3 * math.pi / 4, angle_increment, 0.05, 30.0)
    cloud = LaserProjection().projectLaser(scan)
    reference = np.array([p[:2] for p in point_cloud2.read_points(cloud, ('x', 'y'))])
    x, y = ScanProjector().project(ranges, scan.angle_min, scan.angle_increment,
                                   scan.range_min, scan.range_max)
    assert np.column_stack((x, y)) == pytest.approx(reference, abs=1e-5)
