"""The chase plot: its data series against closed-form chases, and --plot of the script.

The series are read back from the figure's own artists (Line2D data); the script runs as a
user runs it, without a display, on a Lab 2 recording, and its main() is called in this
process (lab3_testing.in_process) for the plot's title, bad plot names and a bad bag;
memory and decimation are checked on long chases.
"""
import math
import os
import re
import shutil
import subprocess
import tracemalloc

import genpy
import numpy as np
import pytest
import rosbag

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.reporting import chase_plot
from lab3_0036465831.standins import chase_recording
from lab3_testing.chase_runs import SCRIPT, run_chase
from lab3_testing.paths import REPO

DATA_CHASE = os.path.join(REPO, 'data', 'chase_second_turtle_2023-11-05-16-11-59.bag')
PNG_MAGIC = b'\x89PNG\r\n\x1a\n'
PERIOD_NS = 16000000  # turtlesim's 62.5 Hz
CENTRE = (5.5, 5.0)
RADIUS = 3.0
SPEED = 1.5


def _circle(index):
    """The chaser's position on a circle around CENTRE, at SPEED units/s."""
    angle = SPEED * index * PERIOD_NS * 1e-9 / RADIUS
    return CENTRE[0] + RADIUS * math.cos(angle), CENTRE[1] + RADIUS * math.sin(angle)


def _record(recorder, poses, target_after=0):
    """Feed a circling chaser; the target (at CENTRE) arrives before pose ``target_after``."""
    for index in range(poses):
        if index == target_after:
            recorder.add_target(*CENTRE)
        recorder.add_chaser(*_circle(index), 10 ** 9 + index * PERIOD_NS)
    return recorder


def _lines(figure):
    return {line.get_gid(): line.get_xydata() for axes in figure.axes
            for line in axes.get_lines() if line.get_gid()}


def test_series_of_a_circling_chaser():
    recorder = _record(chase_plot.ChaseRecorder(), 1000, target_after=100)
    series = recorder.series()
    np.testing.assert_allclose(series.chaser, [_circle(i) for i in range(1000)], atol=1e-12)
    np.testing.assert_allclose(series.time, np.arange(1000) * PERIOD_NS * 1e-9, atol=1e-12)
    assert np.isnan(series.to_target[:100]).all()  # no target yet (-1 in the statuses)
    np.testing.assert_allclose(series.to_target[100:], RADIUS, atol=1e-9)
    # A chord is a little shorter than its arc: the speed is SPEED to 1e-5.
    np.testing.assert_allclose(series.speed, SPEED, rtol=1e-5)
    assert series.travelled[-1] == recorder.distance_travelled
    assert series.speed_time[0] > 0 and series.speed_time[-1] < series.time[-1]
    np.testing.assert_allclose(series.target, [CENTRE])


def test_figure_artists_hold_the_series_headless(tmp_path, monkeypatch):
    monkeypatch.delenv('DISPLAY', raising=False)
    recorder = _record(chase_plot.ChaseRecorder(), 500)
    series = recorder.series()
    figure = chase_plot.chase_figure(series, ('title',), 'target (/turtle2/pose)')
    lines = _lines(figure)
    np.testing.assert_array_equal(lines['chaser_path'], series.chaser)
    np.testing.assert_array_equal(lines['chaser_start'], series.chaser[:1])
    np.testing.assert_array_equal(lines['chaser_end'], series.chaser[-1:])
    np.testing.assert_array_equal(lines['target_path'], [CENTRE])
    np.testing.assert_array_equal(lines['distance_to_target'][:, 1], series.to_target)
    np.testing.assert_array_equal(lines['distance_to_target'][:, 0], series.time)
    np.testing.assert_array_equal(lines['speed'], np.column_stack([series.speed_time,
                                                                   series.speed]))
    world = figure.axes[0]
    assert world.get_xlim() == world.get_ylim() == (0.0, chase_recording.WORLD_SIZE)
    # An equal aspect: matplotlib 3.4+ reports it as 1.0, older ones (Noetic's) as 'equal'.
    assert world.get_aspect() in (1.0, 'equal')
    out = tmp_path / 'chase.png'
    chase_plot.write_chase_plot(recorder, str(out), '/some/where/chase.bag', '/turtle2/pose')
    assert out.read_bytes()[:8] == PNG_MAGIC
    assert os.listdir(str(tmp_path)) == ['chase.png']


def test_a_path_outside_the_world_widens_the_view():
    recorder = chase_plot.ChaseRecorder()
    recorder.add_target(-2.0, 14.0)
    for index in range(10):
        recorder.add_chaser(1.0 + index, 1.0, index * PERIOD_NS)
    world = chase_plot.chase_figure(recorder.series(), ('t',), 'target').axes[0]
    assert world.get_xlim() == world.get_ylim() == (-2.0, 14.0)


def test_long_chases_are_decimated_evenly_with_flat_memory():
    def run(poses):
        tracemalloc.start()
        recorder = _record(chase_plot.ChaseRecorder(max_points=1000), poses)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        return recorder, peak

    recorder, small_peak = run(20000)
    _, big_peak = run(200000)
    assert big_peak < 1.3 * small_peak
    series = recorder.series()
    assert 500 <= len(series.time) <= 1001
    steps = np.diff(series.time[:-1])
    np.testing.assert_allclose(steps, steps[0])  # evenly spaced in message order
    assert series.time[0] == 0.0 and series.time[-1] == pytest.approx(19999 * 0.016)
    np.testing.assert_allclose(series.chaser[-1], _circle(19999), atol=1e-9)
    np.testing.assert_allclose(series.speed, SPEED, rtol=1e-4)  # exact despite dropping


def _write_circle_bag(path, poses=600):
    pose_class = chase_recording.pose_class()
    with rosbag.Bag(str(path), 'w') as bag:
        bag.write('/turtle2/pose', pose_class(x=CENTRE[0], y=CENTRE[1]), genpy.Time(1))
        for index in range(poses):
            x, y = _circle(index)
            bag.write('/turtle1/pose', pose_class(x=x, y=y),
                      genpy.Time(1) + genpy.Duration(0, index * PERIOD_NS))
    return str(path)


def _run(*args):
    """The script as a user runs it, without a display."""
    env = {k: v for k, v in os.environ.items() if k not in ('DISPLAY', 'MPLBACKEND')}
    return subprocess.run([SCRIPT] + list(args), stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, universal_newlines=True, timeout=120, env=env)


def test_script_plot_comes_from_the_same_pass(tmp_path):
    bag = _write_circle_bag(tmp_path / 'circle.bag')
    plain = run_chase(bag, '/turtle2/pose')
    assert plain.returncode == 0, plain.stderr
    shutil.move(bag[:-4] + '_processed.bag', str(tmp_path / 'first_processed.bag'))
    out = str(tmp_path / 'circle.svg')
    plotted = run_chase(bag, '/turtle2/pose', '--plot', out)
    assert plotted.returncode == 0, plotted.stderr
    assert plotted.stdout == plain.stdout and len(plotted.stdout.splitlines()) == 7
    with open(out) as stream:
        svg = stream.read()
    distance, velocity, duration = re.findall(r': ([0-9.]+) ', plain.stdout)[:3]
    title = 'covered %s units in %s s, average %s units/s' % (distance, duration, velocity)
    assert title in svg
    assert 'circle.bag, target /turtle2/pose' in svg


@pytest.mark.skipif(not os.path.exists(DATA_CHASE), reason='make data writes the recordings')
def test_script_plots_a_lab2_recording_headless(tmp_path):
    bag = str(tmp_path / os.path.basename(DATA_CHASE))
    shutil.copy(DATA_CHASE, bag)
    out = tmp_path / 'chase_second_turtle.png'
    result = _run(bag, '/turtle2/pose', '--plot', str(out))
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines()[0] == 'Processing input bag: %s' % bag
    assert out.read_bytes()[:8] == PNG_MAGIC


@pytest.mark.parametrize('plot, match', [
    ('chase.gif', 'must end in .png, .svg, .pdf'),
    ('missing/chase.png', 'folder .* does not exist'),
    ('in_the_way', 'a directory of that name is in the way'),
])
def test_bad_plot_names_one_line_and_nothing_written(tmp_path, plot, match):
    bag = _write_circle_bag(tmp_path / 'circle.bag', poses=20)
    (tmp_path / 'in_the_way').mkdir()
    if plot == 'in_the_way':  # an existing directory named .png
        (tmp_path / 'in_the_way' / 'x.png').mkdir()
        plot = 'in_the_way/x.png'
    before = sorted(os.listdir(str(tmp_path)))
    result = run_chase(bag, '/turtle2/pose', '--plot', str(tmp_path / plot))
    assert result.returncode == 1 and result.stdout == ''
    assert result.stderr.count('\n') == 1 and 'Traceback' not in result.stderr
    assert re.search(match, result.stderr), result.stderr
    after = sorted(os.listdir(str(tmp_path)))
    # A bad name fails before the bag is read; a late failure leaves only the bag.
    assert [f for f in after if f not in before] in ([], ['circle_processed.bag'])
    assert not [f for f in after if '.tmp' in f]


def test_a_bad_bag_with_plot_writes_no_picture(tmp_path):
    bag = tmp_path / 'broken.bag'
    bag.write_bytes(b'#ROSBAG V2.0\nbroken')
    out = tmp_path / 'chase.png'
    result = run_chase(str(bag), '/turtle2/pose', '--plot', str(out))
    assert result.returncode == 1 and result.stderr.count('\n') == 1
    assert not out.exists()


def test_plot_format_refuses_before_anything_is_read(tmp_path):
    with pytest.raises(Lab3Error, match='must end in'):
        chase_plot.plot_format(str(tmp_path / 'x.jpeg'))
    assert chase_plot.plot_format(str(tmp_path / 'x.PNG')) == 'png'
