"""reporting.grid_files: the PGM, YAML and PNG of a grid, read back with PyYAML and Pillow.

bag_to_map.py builds its grids with tf2 (test/unit/package/test_bag_to_map*.py); the files
are written from plain arrays, so these tests need no tf2 and run in the Noetic lane too,
on its PyYAML and Pillow.
"""
import os

import numpy as np
import pytest
import yaml
from PIL import Image

from lab3_0036465831.core.occupancy_grid import GridInfo
from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.reporting import grid_files
from lab3_testing.grid_maps import read_map

INFO = GridInfo(0.05, -1.25, 2.5, 40, 60)
RED, BLUE = (220, 30, 30), (30, 120, 220)


def _values():
    """A grid with every kind of value: occupied, free, unknown and the thresholds' edges."""
    values = np.full((INFO.rows, INFO.cols), -1, dtype=np.int8)
    values[5:35, 5:55] = 0
    values[5, 5:55] = 100
    values[10, 10:20] = [25, 26, 64, 65, 1, 99, -1, 0, 50, 100]
    return values


def _expected(values):
    """map_saver's trinary reading: 100 occupied (>= 65), 0 free (0..25), -1 the rest."""
    return np.where(values >= 65, 100, np.where((values >= 0) & (values <= 25), 0, -1))


def test_the_three_files_read_back_as_the_grid(tmp_path):
    values = _values()
    trajectory = np.array([[0.0, 3.5], [0.5, 3.5], [0.5, 4.0]])
    paths = grid_files.write_map_files(str(tmp_path / 'grid.yaml'), values, INFO, trajectory)
    prefix = str(tmp_path / 'grid')
    assert paths == {'.pgm': prefix + '.pgm', '.yaml': prefix + '.yaml', '.png': prefix + '.png'}
    assert sorted(os.listdir(str(tmp_path))) == ['grid.pgm', 'grid.png', 'grid.yaml']
    read, info = read_map(prefix)
    np.testing.assert_array_equal(read, _expected(values))
    assert info == pytest.approx(INFO)
    with open(prefix + '.yaml') as stream:
        meta = yaml.safe_load(stream)
    assert meta == {'image': 'grid.pgm', 'resolution': 0.05, 'origin': [-1.25, 2.5, 0.0],
                    'negate': 0, 'occupied_thresh': 0.65, 'free_thresh': 0.196}

    picture = Image.open(prefix + '.png')
    assert picture.mode == 'RGB'
    scale = picture.size[0] // INFO.cols
    assert picture.size == (INFO.cols * scale, INFO.rows * scale) and scale > 1
    pixels = np.asarray(picture)
    # North up: the image's top row is the grid's last row (an unknown one here).
    assert tuple(pixels[0, 0]) == (205, 205, 205)
    free_row, free_col = 30, 50        # free, off the trajectory
    assert tuple(pixels[(INFO.rows - 1 - free_row) * scale, free_col * scale]) == (254,) * 3
    wall_row = 5
    assert tuple(pixels[(INFO.rows - 1 - wall_row) * scale + 1, 30 * scale]) == (0, 0, 0)

    def pixel_of(x, y):
        return (int(round((y - INFO.y0) / INFO.resolution * -scale + INFO.rows * scale)),
                int(round((x - INFO.x0) / INFO.resolution * scale)))
    assert tuple(pixels[pixel_of(0.0, 3.5)]) == BLUE       # the start
    assert tuple(pixels[pixel_of(0.5, 3.75)]) == RED       # along the path
    colours = {tuple(colour) for colour in pixels.reshape(-1, 3)}
    assert {RED, BLUE, (0, 0, 0), (254,) * 3, (205,) * 3} <= colours


def test_no_trajectory_draws_the_grid_alone(tmp_path):
    grid_files.write_map_files(str(tmp_path / 'grid'), _values(), INFO, np.zeros((0, 2)))
    colours = {tuple(c) for c in np.asarray(Image.open(str(tmp_path / 'grid.png'))).reshape(-1, 3)}
    assert colours == {(0, 0, 0), (254,) * 3, (205,) * 3}


@pytest.mark.parametrize('name', ['grid', 'grid.pgm', 'grid.yaml', 'grid.png'])
def test_the_prefix_may_name_any_of_the_three(name):
    expected = {extension: os.path.join('out', 'grid' + extension)
                for extension in ('.pgm', '.yaml', '.png')}
    assert grid_files.output_paths(os.path.join('out', name)) == expected


def test_a_prefix_without_a_file_name_is_refused():
    with pytest.raises(Lab3Error, match='names no file'):
        grid_files.output_paths('out/')


def _contents(folder):
    contents = {}
    for name in sorted(os.listdir(folder)):
        path = os.path.join(folder, name)
        if os.path.isfile(path):
            with open(path, 'rb') as stream:
                contents[name] = stream.read()
    return contents


def test_all_or_nothing_an_older_set_stays(tmp_path):
    prefix = str(tmp_path / 'grid')
    grid_files.write_map_files(prefix, _values(), INFO, np.zeros((0, 2)))
    os.remove(prefix + '.png')
    os.mkdir(prefix + '.png')          # a directory in the way of one of the three
    before = _contents(str(tmp_path))
    assert sorted(before) == ['grid.pgm', 'grid.yaml']
    with pytest.raises(Lab3Error, match=r'grid\.png'):
        grid_files.write_map_files(prefix, np.zeros_like(_values()), INFO, np.zeros((0, 2)))
    assert sorted(os.listdir(str(tmp_path))) == ['grid.pgm', 'grid.png', 'grid.yaml']
    assert _contents(str(tmp_path)) == before


def test_a_missing_folder_is_one_error_and_nothing_written(tmp_path):
    with pytest.raises(Lab3Error):
        grid_files.write_map_files(str(tmp_path / 'missing' / 'grid'), _values(), INFO,
                                   np.zeros((0, 2)))
    assert os.listdir(str(tmp_path)) == []
