"""floorplan: the building's layout, point-to-wall distances, saving, loading, the image."""
import json
import math

import numpy as np
import pytest

from lab3_0036465831.standins.fer import floorplan
from lab3_0036465831.errors import Lab3Error


@pytest.fixture(scope='module')
def plan():
    return floorplan.ground_floor()


def test_point_segment_distance_closed_form():
    segments = np.array([(0.0, 0.0, 10.0, 0.0), (0.0, 0.0, 0.0, 0.0)])
    points = np.array([(5.0, 3.0), (-3.0, 4.0), (13.0, -4.0), (0.0, 0.0)])
    distances = floorplan.point_segment_distance(points, segments)
    # Above the middle: perpendicular; beyond either end: to the end point.
    np.testing.assert_allclose(distances[:, 0], [3.0, 5.0, 5.0, 0.0])
    # A degenerate (zero-length) segment is a point.
    np.testing.assert_allclose(distances[:, 1], [math.hypot(5, 3), 5.0, math.hypot(13, 4), 0])


def test_ground_floor_is_a_building_tens_of_metres_across(plan):
    x_min, y_min, x_max, y_max = plan.bounds()
    assert (x_min, y_min, x_max, y_max) == (0.0, 0.0, 60.0, 40.0)
    assert set(plan.kinds) == {floorplan.WALL, floorplan.GLASS}
    glass = plan.select([floorplan.GLASS])
    assert np.hypot(glass[:, 2] - glass[:, 0], glass[:, 3] - glass[:, 1]).sum() >= 20.0


def test_main_corridor_is_clear_and_doors_are_gaps(plan):
    # The corridor centre line (y = 11.5) is 1.5 m from its walls, except at the open
    # west entrance and the room doors, which are gaps in the walls.
    corridor = np.column_stack([np.linspace(1.0, 58.5, 300), np.full(300, 11.5)])
    assert plan.distance_to_walls(corridor).min() == pytest.approx(1.5)
    door = np.array([(27.5, 10.0)])  # the door of the room x 24..32
    assert plan.distance_to_walls(door)[0] == pytest.approx(0.5)


def test_distance_to_walls_ignores_glass_unless_asked(plan):
    below_glass = np.array([(30.0, 39.5)])  # in the hall, 0.5 m from the glass facade
    assert plan.distance_to_walls(below_glass)[0] > 3.0
    both = plan.distance_to_walls(below_glass, kinds=floorplan.KINDS)
    assert both[0] == pytest.approx(0.5)


def test_distance_to_walls_chunks_give_the_same_answer(plan):
    rng = np.random.default_rng(5)
    points = rng.uniform(0.0, 40.0, (1000, 3))
    whole = plan.distance_to_walls(points, chunk_size=5000)
    chunked = plan.distance_to_walls(points, chunk_size=7)
    np.testing.assert_array_equal(whole, chunked)


def test_distance_to_walls_rejects_a_flat_array(plan):
    with pytest.raises(ValueError, match='shape'):
        plan.distance_to_walls(np.zeros(4))


def test_paths_beside_the_bag():
    assert floorplan.floorplan_path('data/x.bag') == 'data/x.walls.json'
    assert floorplan.image_path('data/x.bag') == 'data/x.png'


def test_save_and_load_round_trip(plan, tmp_path):
    path = str(tmp_path / 'b.walls.json')
    floorplan.save_floorplan(plan, path, image={'file': 'b.png', 'resolution': 0.05})
    loaded = floorplan.load_floorplan(path)
    np.testing.assert_allclose(loaded.segments, plan.segments, atol=1e-6)
    assert list(loaded.kinds) == list(plan.kinds)
    assert loaded.frame_id == 'map'
    # The bag's name finds the file beside it.
    from_bag = floorplan.load_floorplan(str(tmp_path / 'b.bag'))
    assert from_bag.segments.shape == plan.segments.shape
    with open(path) as stream:
        assert json.load(stream)['image']['file'] == 'b.png'


@pytest.mark.parametrize('content, match', [
    (None, 'cannot read floor plan'),
    ('{not json', 'is not JSON'),
    ('{"format": "other"}', 'is not a floor plan'),
    ('{"format": "lab3-floorplan-1", "segments": [[1, 2]]}', 'malformed segments'),
    ('{"format": "lab3-floorplan-1", "segments": [[0, 0, 1, 1, "mirror"]]}', 'unknown'),
])
def test_load_refuses_bad_files(tmp_path, content, match):
    path = tmp_path / 'bad.walls.json'
    if content is not None:
        path.write_text(content)
    with pytest.raises(Lab3Error, match=match):
        floorplan.load_floorplan(str(path))


def test_render_draws_walls_black_glass_blue_floor_white(plan):
    image, info = floorplan.render(plan, resolution=0.1, margin=1.0)
    assert image.size == (info['width'], info['height']) == (620, 420)
    origin_x, origin_y = info['origin']

    def pixel(x, y):
        column = int((x - origin_x) / 0.1)
        row = info['height'] - 1 - int((y - origin_y) / 0.1)
        return image.getpixel((column, row))

    assert pixel(30.0, 0.0) == (0, 0, 0)        # the south outer wall
    assert pixel(30.0, 40.0) == (60, 140, 255)  # the glass facade
    assert pixel(30.0, 11.5) == (255, 255, 255)  # the main corridor
