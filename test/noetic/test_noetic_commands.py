"""The package's commands on ROS Noetic's Python and libraries, end to end (the Noetic lane).

tools/noetic_lane.sh runs these (and test/unit) in its Python 3.8 venv. Each command runs
as a user runs it, through its command line, on the built-in data (make data), and what it
prints and writes is compared with the same command run by the machine's own Python
(Debian 12's, /usr/bin/python3). A command that needs a compiled ROS module the lane lacks
is skipped, saying which (lab3_testing.compiled_ros).
"""
import os
import shutil
import subprocess
import sys

import pytest
import rosbag

from lab3_testing.compiled_ros import COMPILED, NOETIC_LANE, module
from lab3_testing.noetic_versions import pins, python_version
from lab3_testing.paths import DATA, SCRIPTS, TOOLS, fer_bag

MACHINE_PYTHON = '/usr/bin/python3'
CHASE_BAG = 'chase_second_turtle_2023-11-05-16-11-59.bag'

pytestmark = pytest.mark.skipif(not NOETIC_LANE, reason='the Noetic lane\'s own tests '
                                '(tools/noetic_lane.sh, make noetic)')


def _run(command, cwd, python=None):
    """Run a command (a script: its own executable, or with ``python``); return the result."""
    result = subprocess.run(([python] if python else []) + command, cwd=str(cwd),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            universal_newlines=True, timeout=300)
    assert result.returncode == 0, result.stderr
    return result


def _both(tmp_path, command, inputs=()):
    """Run ``command`` on this lane's Python and on the machine's, each in its own folder
    holding copies of ``inputs``; return both results and folders."""
    runs = []
    for name, python in (('noetic', sys.executable), ('machine', MACHINE_PYTHON)):
        folder = tmp_path / name
        folder.mkdir()
        for path in inputs:
            shutil.copy(path, str(folder))
        runs.append((_run(command, folder, python), folder))
    return runs


def test_the_lane_runs_noetic_s_python_and_libraries():
    import matplotlib
    import numpy
    import PIL
    import roslz4
    import yaml
    assert '%d.%d' % sys.version_info[:2] == python_version()
    wanted = pins()
    assert (numpy.__version__, matplotlib.__version__, PIL.__version__, yaml.__version__) == (
        wanted['numpy'], wanted['matplotlib'], wanted['Pillow'], wanted['PyYAML'])
    # Exactly the requirements in the venv (pip and setuptools come with it).
    import pkg_resources
    site = os.path.dirname(os.path.dirname(numpy.__file__))
    installed = {dist.project_name: dist.version for dist in pkg_resources.working_set
                 if dist.location == site}
    assert installed == dict(wanted, pip=installed.get('pip'),
                             setuptools=installed.get('setuptools'))
    # The scripts' #!/usr/bin/env python3 finds this Python.
    assert os.path.realpath(shutil.which('python3')) == os.path.realpath(sys.executable)
    assert roslz4.LZ4Compressor.__module__ == 'roslz4'     # the stand-in, not compiled
    assert not hasattr(roslz4, '_roslz4')
    for name in COMPILED:       # what the skips say is so
        with pytest.raises(ImportError):
            __import__(name)


def _assert_same_bags(ours, theirs):
    """The same bytes of the same messages at the same times (the distances too: they are
    written out so that Python 3.8 and 3.11 round them alike)."""
    with open(ours, 'rb') as mine, open(theirs, 'rb') as other:
        assert mine.read() == other.read()
    with rosbag.Bag(ours) as bag:
        assert bag.get_message_count() > 1000


@pytest.mark.parametrize('plot', [None, 'chase.png', 'chase.svg'])
def test_the_chase_script_with_and_without_a_plot(tmp_path, plot):
    command = [os.path.join(SCRIPTS, 'process_turtle_chase.py'), CHASE_BAG, '/turtle2/pose']
    command += ['--plot', plot] if plot else []
    (ours, here), (theirs, there) = _both(tmp_path, command, [os.path.join(DATA, CHASE_BAG)])
    assert ours.stdout == theirs.stdout and ours.stderr == theirs.stderr == ''
    assert 'Chaser turtle statistics:\nCovered distance: ' in ours.stdout
    processed = CHASE_BAG[:-4] + '_processed.bag'
    _assert_same_bags(str(here / processed), str(there / processed))
    if plot == 'chase.png':
        from PIL import Image
        with Image.open(str(here / plot)) as picture:
            assert picture.format == 'PNG' and picture.size == (700, 1050)
    elif plot:
        with open(str(here / plot)) as svg:
            text = svg.read()
        assert text.startswith('<?xml') and CHASE_BAG in text   # the title, as text


@pytest.mark.parametrize('output', ['tf.dot', 'tf.png'])
def test_the_tf_tree_picture(tmp_path, output):
    command = [os.path.join(SCRIPTS, 'bag_tf_tree.py'), fer_bag(), '-o', output]
    (ours, here), (theirs, there) = _both(tmp_path, command)
    assert ours.stdout == theirs.stdout
    with open(str(here / output), 'rb') as mine, open(str(there / output), 'rb') as other:
        mine, other = mine.read(), other.read()
    if output.endswith('.dot'):
        assert mine == other and b'base_link' in mine
    else:
        assert mine.startswith(b'\x89PNG') and len(mine) > 1000


def test_the_answer_sheet(tmp_path):
    module('make_answers')
    command = [os.path.join(TOOLS, 'make_answers.py'), '--bag', fer_bag(), '--output',
               'answers.md']
    (_, here), (_, there) = _both(tmp_path, command)
    with open(str(here / 'answers.md')) as mine, open(str(there / 'answers.md')) as other:
        assert mine.read() == other.read()


_MAP_OF_THE_FER_BAG = """
import sys
import numpy as np
from lab3_0036465831.ros_io import bag_map
made = bag_map.map_from_bag(sys.argv[1], every_n=int(sys.argv[3]))
np.savez(sys.argv[2], values=made.values, info=np.array(made.info, dtype=float),
         trajectory=made.trajectory)
"""
_WRITE_THE_GRID = """
import sys
import numpy as np
from lab3_0036465831.core.occupancy_grid import GridInfo
from lab3_0036465831.reporting import grid_files
saved = np.load(sys.argv[1])
resolution, x0, y0, rows, cols = saved['info']
info = GridInfo(float(resolution), float(x0), float(y0), int(rows), int(cols))
grid_files.write_map_files('grid', saved['values'], info, saved['trajectory'])
"""


def test_the_grid_writer_writes_the_same_files(tmp_path):
    """The FER bag's map, made on the machine's Python (bag_to_map needs tf2) from every
    4th scan (the whole grid, with its walls, free space and trajectory, in half the time),
    written as PGM, YAML and PNG by the grid writer on this lane's numpy, Pillow and PyYAML:
    the same bytes as on the machine's, and the same picture (each Pillow compresses its own
    way, and Pillow 8 changed how an ellipse is drawn: the start marker's rim may differ)."""
    import numpy as np
    from PIL import Image
    from lab3_0036465831.reporting.grid_files import _START_COLOUR
    saved = str(tmp_path / 'fer_map.npz')
    _run([MACHINE_PYTHON, '-c', _MAP_OF_THE_FER_BAG, fer_bag(), saved, '4'], tmp_path)
    (_, here), (_, there) = _both(tmp_path, ['-c', _WRITE_THE_GRID, saved])
    for name in ('grid.pgm', 'grid.yaml'):
        with open(str(here / name), 'rb') as mine, open(str(there / name), 'rb') as other:
            assert mine.read() == other.read(), name
    mine, other = (np.asarray(Image.open(str(folder / 'grid.png')).convert('RGB'))
                   for folder in (here, there))
    assert mine.shape == other.shape
    differ = np.any(mine != other, axis=2)
    # Beyond compression, only a few pixels at the rim of the start marker.
    assert differ.sum() <= 64, differ.sum()
    rim = np.all(mine == _START_COLOUR, axis=2) | np.all(other == _START_COLOUR, axis=2)
    assert np.all(rim[differ])


def test_the_grid_from_a_bag(tmp_path):
    module('bag_to_map')
    command = [os.path.join(SCRIPTS, 'bag_to_map.py'), fer_bag(), '-o', 'grid']
    (ours, here), (theirs, there) = _both(tmp_path, command)
    assert ours.stdout.replace(str(here), '') == theirs.stdout.replace(str(there), '')
    for name in ('grid.pgm', 'grid.yaml'):
        with open(str(here / name), 'rb') as mine, open(str(there / name), 'rb') as other:
            assert mine.read() == other.read(), name
