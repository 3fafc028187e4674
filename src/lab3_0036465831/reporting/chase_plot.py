"""The picture of a turtle chase (Task 1): both paths, the distance to the target, the speed.

:class:`ChaseRecorder` is the chase statistics' own tracker that also keeps the series the
figure draws, so they come from the same pass over the bag as the printed numbers. Memory
stays flat however long the bag: each series keeps at most ``max_points`` samples. When a
series fills up, every other kept sample is dropped and from then on only every
2nd, 4th, ... sample is taken (the stride doubles), so the kept samples stay evenly spaced
in message order; the last sample is always kept. The distance travelled is summed over
every pose (by the tracker), so the speed between kept samples (distance gained over time
elapsed) is exact whatever was dropped.

:func:`chase_figure` draws the figure with matplotlib's object API on the Agg canvas (no
display, no pyplot state): the turtlesim world (0 to 11.09 units on both axes, equal
aspect) with both paths, start and end marked, and below it the distance to the target and
the chaser's speed over the time since the first chaser pose.
"""
from __future__ import annotations

import os
from typing import List, NamedTuple, Optional, Sequence, Tuple

import numpy as np

from lab3_0036465831.core.chase import TURTLESIM_WORLD_SIZE as WORLD_SIZE, ChaseTracker
from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.output_file import atomic_output

FORMATS = ('png', 'svg', 'pdf')
MAX_POINTS = 5000
# The speed is the distance gained over windows of at least this long (seconds), so that
# the jitter of record times between two poses 16 ms apart does not show as speed.
SPEED_WINDOW = 0.1
_NS = 1e-9


class _Decimated:
    """Rows taken in order, at most ``limit`` kept, evenly spaced, the last one kept."""

    def __init__(self, limit: int) -> None:
        self._limit, self._stride, self._seen = max(2, limit), 1, 0
        self._rows: List[tuple] = []
        self._last: Optional[tuple] = None

    def add(self, row: tuple) -> None:
        if self._seen % self._stride == 0:
            self._rows.append(row)
            if len(self._rows) >= self._limit:
                del self._rows[1::2]
                self._stride *= 2
        self._seen += 1
        self._last = row

    def array(self, width: int) -> np.ndarray:
        rows = self._rows[:-1] if self._rows and self._rows[-1] is self._last else self._rows
        return np.array(rows + [self._last] * (self._last is not None),
                        dtype=float).reshape(-1, width)


class ChaseSeries(NamedTuple):
    """What the chase figure draws.

    Attributes:
        time: seconds since the first chaser pose, of each kept chaser sample.
        chaser: (N, 2) chaser positions; travelled: (N,) distance covered so far.
        to_target: (N,) distance to the last target, NaN before there is one.
        target: (M, 2) target positions.
        speed_time, speed: the chaser's average speed over consecutive windows (their
            middle times, seconds; units/s).
    """

    time: np.ndarray
    chaser: np.ndarray
    travelled: np.ndarray
    to_target: np.ndarray
    target: np.ndarray
    speed_time: np.ndarray
    speed: np.ndarray


def _speed(time: np.ndarray, travelled: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Average speed over windows of at least SPEED_WINDOW s (and at most ~500 of them)."""
    if len(time) < 2 or time[-1] <= time[0]:
        return np.zeros(0), np.zeros(0)
    span = time[-1] - time[0]
    count = max(1, int(min(span / SPEED_WINDOW, 500)))
    edges = np.linspace(time[0], time[-1], count + 1)
    gained = np.diff(np.interp(edges, time, travelled))
    return (edges[:-1] + edges[1:]) / 2, gained / np.diff(edges)


class ChaseRecorder(ChaseTracker):
    """A ChaseTracker that also keeps the series of the chase figure (see module doc)."""

    def __init__(self, max_points: int = MAX_POINTS) -> None:
        super().__init__()
        self._chaser_rows = _Decimated(max_points)
        self._target_rows = _Decimated(max_points)
        self._plot_start_ns: Optional[int] = None

    def add_target(self, x: float, y: float) -> None:
        super().add_target(x, y)
        self._target_rows.add((x, y))

    def add_chaser(self, x: float, y: float, time_ns: int) -> Tuple[float, float]:
        travelled, to_target = super().add_chaser(x, y, time_ns)
        if self._plot_start_ns is None:
            self._plot_start_ns = time_ns
        elapsed = (time_ns - self._plot_start_ns) * _NS
        self._chaser_rows.add((elapsed, x, y, travelled,
                               to_target if to_target >= 0.0 else np.nan))
        return travelled, to_target

    def series(self) -> ChaseSeries:
        """Return the series kept so far."""
        chaser = self._chaser_rows.array(5)
        time, travelled = chaser[:, 0], chaser[:, 3]
        speed_time, speed = _speed(time, travelled)
        return ChaseSeries(time, chaser[:, 1:3], travelled, chaser[:, 4],
                           self._target_rows.array(2), speed_time, speed)


def _limits(*arrays: np.ndarray) -> Tuple[float, float]:
    """The world's 0 to WORLD_SIZE, widened to any position outside it."""
    values = np.concatenate([a.ravel() for a in arrays] + [np.array([0.0, WORLD_SIZE])])
    values = values[np.isfinite(values)]
    return float(values.min()), float(values.max())


def chase_figure(series: ChaseSeries, title: Sequence[str], target_label: str):
    """Return the matplotlib Figure of a chase (not yet drawn to any file).

    Lines carry gids: chaser_path, target_path, chaser_start, chaser_end, target_start,
    target_end, distance_to_target, speed.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    # constrained_layout=: the keyword matplotlib 3.1 (ROS Noetic's) knows; layout= is 3.5+.
    figure = Figure(figsize=(7.0, 10.5), dpi=100, constrained_layout=True)
    FigureCanvasAgg(figure)
    grid = figure.add_gridspec(3, 1, height_ratios=(3.3, 1.0, 1.0))
    world = figure.add_subplot(grid[0])
    distance = figure.add_subplot(grid[1])
    speed = figure.add_subplot(grid[2], sharex=distance)
    figure.suptitle('\n'.join(title), fontsize=11)

    paths = ((series.chaser, 'chaser (turtle1)', 'tab:blue', 'chaser'),
             (series.target, target_label, 'tab:orange', 'target'))
    for points, label, color, name in paths:
        if not len(points):
            continue
        world.plot(points[:, 0], points[:, 1], color=color, linewidth=1.2, label=label,
                   gid=name + '_path')
        world.plot(points[:1, 0], points[:1, 1], 'o', color=color, markersize=8,
                   markeredgecolor='black', gid=name + '_start')
        world.plot(points[-1:, 0], points[-1:, 1], 's', color=color, markersize=8,
                   markeredgecolor='black', gid=name + '_end')
    low, high = _limits(series.chaser, series.target)
    world.set_xlim(low, high)
    world.set_ylim(low, high)
    world.set_aspect('equal')
    world.set_xlabel('x [turtlesim units]')
    world.set_ylabel('y [turtlesim units]')
    world.grid(True, alpha=0.3)
    world.plot([], [], 'o', color='white', markeredgecolor='black', label='start')
    world.plot([], [], 's', color='white', markeredgecolor='black', label='end')
    world.legend(loc='upper right', fontsize=8, framealpha=0.8)

    distance.plot(series.time, series.to_target, color='tab:red', gid='distance_to_target')
    distance.set_ylabel('distance to\ntarget [units]')
    if not np.isfinite(series.to_target).any():
        distance.text(0.5, 0.5, 'no target pose yet', transform=distance.transAxes,
                      ha='center', va='center')
    distance.grid(True, alpha=0.3)
    speed.plot(series.speed_time, series.speed, color='tab:green', gid='speed')
    speed.set_ylabel('chaser speed\n[units/s]')
    speed.set_xlabel('time since the first chaser pose [s]')
    speed.grid(True, alpha=0.3)
    return figure


def plot_format(path: str) -> str:
    """The image format a file name asks for (its extension), one of FORMATS.

    Raises:
        Lab3Error: another extension, or the folder does not exist.
    """
    extension = os.path.splitext(path)[1].lstrip('.').lower()
    if extension not in FORMATS:
        raise Lab3Error('cannot plot to %s: the file name must end in %s'
                        % (path, ', '.join('.' + f for f in FORMATS)))
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise Lab3Error('cannot plot to %s: the folder %s does not exist' % (path, directory))
    return extension


def write_chase_plot(recorder: ChaseRecorder, path: str, bag_path: str,
                     target_topic: str) -> None:
    """Draw the recorded chase to ``path`` (temporary name, renamed when complete).

    The title names the bag (its file name) and the target topic, and gives the statistics
    the script prints.

    Raises:
        Lab3Error: a bad file name or folder, or the file cannot be written.
    """
    fmt = plot_format(path)
    velocity = recorder.average_velocity or 0.0
    title = ('%s, target %s' % (os.path.basename(bag_path), target_topic),
             'covered %.2f units in %.2f s, average %.2f units/s'
             % (recorder.distance_travelled, recorder.duration, velocity))
    figure = chase_figure(recorder.series(), title, 'target (%s)' % target_topic)
    from matplotlib import rc_context

    # Text stays text in an SVG (so that it can be searched), not outlines.
    with atomic_output(path) as tmp_path, rc_context({'svg.fonttype': 'none'}):
        figure.savefig(tmp_path, format=fmt)
