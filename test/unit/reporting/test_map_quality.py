"""reporting.map_quality: the share of map points on the true walls, FER and Stage."""
import os

import numpy as np
import pytest

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.reporting import map_quality
from lab3_0036465831.standins.fer.floorplan import (GLASS, WALL, FloorPlan, floorplan_path,
                                                    save_floorplan)
from lab3_testing.paths import REPO as TOP

WORLD = os.path.join(TOP, 'worlds', 'simple_rps.world')


@pytest.fixture
def fer_bag(tmp_path):
    """A bag path with a floor plan beside it: a 10 m wall along y = 0 and glass at y = 5."""
    plan = FloorPlan(np.array([[0.0, 0.0, 10.0, 0.0], [0.0, 5.0, 10.0, 5.0]]), [WALL, GLASS])
    bag = str(tmp_path / 'stand-in.bag')
    save_floorplan(plan, floorplan_path(bag))
    return bag


def test_fer_points_on_the_wall_count_and_points_off_it_do_not(fer_bag):
    xs = np.linspace(0.5, 9.5, 40)
    on_wall = np.column_stack([xs, np.full(40, 0.04), np.zeros(40)])
    assert map_quality.fer_share_on_walls(fer_bag, on_wall) == 1.0
    assert map_quality.fer_share_on_walls(fer_bag, on_wall + [0.0, 0.02, 0.0]) == 0.0
    assert map_quality.fer_share_on_walls(fer_bag, on_wall + [0.0, 0.02, 0.0],
                                          tolerance=0.1) == 1.0
    # Half of them on the wall; glass is not a wall a laser maps.
    mixed = np.vstack([on_wall[:20, :2], np.column_stack([xs[:20], np.full(20, 5.0)])])
    assert map_quality.fer_share_on_walls(fer_bag, mixed) == 0.5


def test_fer_without_ground_truth_or_points_has_no_share(fer_bag, tmp_path):
    assert map_quality.fer_share_on_walls(str(tmp_path / 'real.bag'), np.ones((5, 3))) is None
    assert map_quality.fer_share_on_walls(fer_bag, np.zeros((0, 3))) is None
    with open(floorplan_path(fer_bag), 'w') as stream:
        stream.write('{broken')
    with pytest.raises(Lab3Error):
        map_quality.fer_share_on_walls(fer_bag, np.ones((5, 3)))


def test_stage_points_are_taken_from_odom_to_the_world():
    ys = np.linspace(-3.0, 3.0, 50)
    # The floor plan's west boundary (size 10 x 8 m at the origin) seen from odom, which
    # is Stage's world frame.
    on_boundary = np.stack([np.full(50, -4.99), ys, np.zeros(50)], axis=1)
    assert map_quality.stage_share_on_walls(WORLD, on_boundary) == 1.0
    # The same boundary as odometry relative to the start (-3.5, -1.0) would have it, in
    # x, lies off the walls.
    from_start = on_boundary[:, :2] + [3.5, 0.0]
    assert map_quality.stage_share_on_walls(WORLD, from_start) == 0.0
    assert map_quality.stage_share_on_walls(WORLD, on_boundary + [-3.0, 0.0, 0.0]) == 0.0
    assert map_quality.stage_share_on_walls(WORLD, np.zeros((0, 3))) is None


def test_stage_world_that_cannot_be_read_is_an_error(tmp_path):
    with pytest.raises(Lab3Error):
        map_quality.stage_share_on_walls(str(tmp_path / 'none.world'), np.ones((3, 2)))
