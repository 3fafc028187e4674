"""Unit tests of lab3_0036465831.core.point_map: accumulation, grid deduplication, the bound."""
import numpy as np

from lab3_0036465831.core.point_map import PointMap


def _apply(store, point_map, x, y):
    """Keep a list in step with the map, as the node keeps its marker."""
    keep, drop = point_map.add(np.asarray(x, float), np.asarray(y, float))
    store.extend(zip(np.asarray(x)[keep].tolist(), np.asarray(y)[keep].tolist()))
    del store[:drop]
    return store


def test_default_keeps_every_point():
    store, point_map = [], PointMap()
    _apply(store, point_map, [0.0, 0.0, 1.0], [0.0, 0.0, 1.0])
    _apply(store, point_map, [0.0], [0.0])
    assert len(store) == len(point_map) == 4


def test_voxel_keeps_first_point_per_cell_across_batches():
    store, point_map = [], PointMap(voxel_size=0.1)
    _apply(store, point_map, [0.01, 0.02, 0.15, -0.01], [0.0, 0.05, 0.0, 0.0])
    assert store == [(0.01, 0.0), (0.15, 0.0), (-0.01, 0.0)]
    _apply(store, point_map, [0.05, 0.25, 0.26], [0.05, 0.0, 0.0])
    assert store == [(0.01, 0.0), (0.15, 0.0), (-0.01, 0.0), (0.25, 0.0)]
    assert len(point_map) == 4


def test_max_points_drops_the_oldest():
    store, point_map = [], PointMap(max_points=3)
    _apply(store, point_map, [1, 2], [0, 0])
    _apply(store, point_map, [3, 4], [0, 0])
    assert store == [(2, 0), (3, 0), (4, 0)]
    assert point_map.dropped == 1 and len(point_map) == 3


def test_voxel_cell_freed_when_its_point_is_dropped():
    store, point_map = [], PointMap(voxel_size=1.0, max_points=2)
    _apply(store, point_map, [0.5, 1.5], [0.5, 0.5])
    _apply(store, point_map, [2.5], [0.5])  # drops (0.5, 0.5): its cell is free again
    _apply(store, point_map, [0.6, 1.6], [0.5, 0.5])
    assert store == [(2.5, 0.5), (0.6, 0.5)]


def test_negative_coordinates_and_clear():
    store, point_map = [], PointMap(voxel_size=0.5)
    _apply(store, point_map, [-0.1, 0.1, -0.6], [-0.1, -0.1, -0.1])
    assert len(store) == 3
    point_map.clear()
    store.clear()
    _apply(store, point_map, [-0.1], [-0.1])
    assert store == [(-0.1, -0.1)]


def test_large_map_matches_a_set_of_cells():
    rng = np.random.default_rng(1)
    point_map = PointMap(voxel_size=0.05)
    seen, kept = set(), 0
    for _ in range(20):
        x, y = rng.uniform(-20, 20, 1000), rng.uniform(-20, 20, 1000)
        keep, _ = point_map.add(x, y)
        for px, py, k in zip(x, y, keep):
            cell = (int(np.floor(px / 0.05)), int(np.floor(py / 0.05)))
            assert k == (cell not in seen)
            seen.add(cell)
        kept += int(keep.sum())
    assert kept == len(point_map) == len(seen)
