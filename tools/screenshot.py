#!/usr/bin/env python3
"""Take the assignment's RViz screenshots (Task 4 h) from the real RViz.

Usage (in the sourced workspace, e.g. through tools/rosenv):
  python3 tools/screenshot.py fer   [--bag data/fer-bc-ground-floor.bag] [--out media/map_fer.png]
  python3 tools/screenshot.py stage [--out media/map_stage.png] [--duration SIM_S]
                                    [--world WORLD] [--record bags/stage_exploration]
  python3 tools/screenshot.py check PNG...

`fer` replays the whole bag with accumulation on into the trajectory and mapping nodes,
with RViz showing rviz/lab3.rviz; `stage` runs an autopilot exploration of the Stage
stand-in with rviz/lab3_stage.rviz. When the replay or the exploration is over and the last
map marker has arrived, the RViz window is captured (`import -window`). RViz runs on a
private Xvfb display with software GL unless --visible is given (then on $DISPLAY, for a
person to watch), under a private ROS master (port 11911 or the next free one), never the
default 11311 (lab3_0036465831.ros_io.session). The Stage run explores --world (default
worlds/simple_rps.world), and its map is checked against that world's walls; the FER map
against the floor plan beside the bag. With --record the exploration is recorded as the
assignment asks (PREFIX_<date>.bag with /tf and /base_scan); the new bag replaces older
PREFIX_*.bag only when the whole run succeeded. `check` tells whether PNGs look like an
RViz frame with a map.
"""
import argparse
import glob
import os
import re
import shutil
import subprocess
import sys
import time

import numpy as np

from lab3_0036465831.cli import run_command
from lab3_0036465831.arguments import positive_number
from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.reporting import map_quality, package_info
from lab3_0036465831.reporting.rviz_image import (FrameError, find_view, frame_stats,
                                                  load_png, map_frame_problems)
from lab3_0036465831.ros_io.msgs import marker_points
from lab3_0036465831.ros_io.session import Session

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), '..'))
DEFAULT_WORLD = os.path.join(TOP, 'worlds', 'simple_rps.world')


class ScreenshotError(Lab3Error):
    """A reason the screenshot cannot be taken."""


class _Monitor:
    """Watch /clock and the two markers from inside the tool (a rospy node)."""

    def __init__(self):
        import rospy
        from rosgraph_msgs.msg import Clock
        rospy.init_node('lab3_screenshot', anonymous=True, disable_signals=True)
        self.clock = None
        self.clock_wall = time.time()
        self.markers = {}
        self.marker_wall = {}
        self.subs = [rospy.Subscriber('/clock', Clock, self._on_clock, queue_size=1)]
        # Raw bytes: deserialising a map of 10^5 points in Python on every update would
        # take more CPU than the nodes under test.
        for topic in ('points', 'robot_positions'):
            self.subs.append(rospy.Subscriber(topic, rospy.AnyMsg, self._on_marker,
                                              callback_args=topic, queue_size=1))

    def _on_clock(self, msg):
        if self.clock is None or msg.clock != self.clock:
            self.clock = msg.clock
            self.clock_wall = time.time()

    def _on_marker(self, msg, topic):
        self.markers[topic] = msg._buff
        self.marker_wall[topic] = time.time()

    def points(self, topic):
        buff = self.markers.get(topic)
        return marker_points(buff) if buff else np.zeros((0, 3))


def _say(msg):
    print('screenshot: %s' % msg, file=sys.stderr, flush=True)


def _package_name():
    return package_info.package_name(os.path.join(TOP, 'package.xml'))


def _check_on_walls(stats, share, out, hint=''):
    """Record the map's share of points on the true walls; refuse a smeared map."""
    stats['on_walls'] = share
    if share is not None and share < map_quality.MIN_ON_WALLS:
        raise ScreenshotError('the map is smeared: only %.1f%% of its points lie within %g cm '
                              'of the walls%s; the capture is %s'
                              % (100 * share, 100 * map_quality.WALL_TOLERANCE, hint, out))


def _finish(session, monitor, rviz, out, settle, timeout=180):
    """Wait for the last marker to settle and RViz to draw it; capture; report.

    RViz may still be working through queued markers when the last one was sent, so the
    window is captured every couple of seconds until two captures in a row show the same
    3D view: then RViz has drawn everything it was sent.
    """
    deadline = time.time() + timeout
    while time.time() < deadline:
        last = max(monitor.marker_wall.values() or [0.0])
        if time.time() - last > settle:
            break
        time.sleep(0.5)
    previous = None
    while True:
        time.sleep(settle)
        if rviz.poll() is not None:
            raise ScreenshotError('RViz died during the run:\n%s' % session.log_tail('rviz'))
        window = session.rviz_window()
        if window is None:
            raise ScreenshotError('the RViz window is gone')
        session.capture(window, out)
        frame = load_png(out)
        try:
            top, bottom, left, right = find_view(frame)
            view = frame[top:bottom, left:right]
        except FrameError:
            view = frame
        if previous is not None and previous.shape == view.shape \
                and np.array_equal(previous, view):
            break
        if time.time() > deadline:
            _say('RViz is still drawing after %d s; keeping the last capture' % timeout)
            break
        previous = view
    for line in session.log_tail('rviz', 200).splitlines():
        if ('[ WARN]' in line or '[ERROR]' in line) and 'media_export' not in line:
            _say('RViz: %s' % re.sub(r'\x1b\[[0-9;]*m', '', line).strip())
    problems = map_frame_problems(load_png(out))
    if problems:
        raise ScreenshotError('%s does not look like a map: %s' % (out, '; '.join(problems)))
    points = monitor.points('points')
    trajectory = monitor.points('robot_positions')
    length = float(np.linalg.norm(np.diff(trajectory[:, :2], axis=0), axis=1).sum()) \
        if len(trajectory) > 1 else 0.0
    return {'map_points': len(points), 'trajectory_points': len(trajectory),
            'trajectory_length': length}


def run_fer(args, session):
    """Replay the FER bag with launch/fer.launch (accumulating) into RViz; capture the map."""
    from lab3_0036465831.ros_io import bagio
    bag_path = os.path.abspath(args.bag)
    if not os.path.isfile(bag_path):
        raise ScreenshotError('no bag %s (make data builds it)' % args.bag)
    try:
        with bagio.open_bag(bag_path) as bag:
            start_time, end_time = bag.get_start_time(), bag.get_end_time()
    except Lab3Error as err:
        raise ScreenshotError(str(err)) from err
    monitor = _Monitor()
    rviz = session.start_rviz(args.config or os.path.join(TOP, 'rviz', 'lab3.rviz'))
    _say('replaying %s (%.0f s of data, all of it) at %gx with launch/fer.launch'
         % (os.path.relpath(bag_path), end_time - start_time, args.rate))
    launch = session.start('fer', ['roslaunch', _package_name(), 'fer.launch',
                                   'bag:=%s' % bag_path, 'rate:=%g' % args.rate, 'start:=0',
                                   'accumulate_points:=true', 'rviz:=false'])
    _wait_for_run(session, monitor, launch, start_time, end_time, args.rate)
    stats = _finish(session, monitor, rviz, args.new_out, settle=3.0)
    _check_on_walls(stats, map_quality.fer_share_on_walls(bag_path, monitor.points('points')),
                    args.new_out, ' (a replay too fast for this machine? try a lower --rate)')
    return stats


def _wait_for_run(session, monitor, launch, start_time, end_time, rate):
    """Wait until the sim clock reaches end_time or stops; report progress every 10 s."""
    expected = (end_time - start_time) / rate
    started = time.time()
    last_report = 0.0
    while True:
        time.sleep(0.5)
        if launch.poll() is not None:
            break
        clock = monitor.clock.to_sec() if monitor.clock is not None else None
        if clock is not None and (clock >= end_time - 0.05
                                  or time.time() - monitor.clock_wall > 5.0):
            break
        if time.time() - last_report > 10:
            last_report = time.time()
            done = 0.0 if clock is None else (clock - start_time) / (end_time - start_time)
            _say('  %3.0f%%, %d map points so far' % (100 * min(1.0, max(0.0, done)),
                                                      len(monitor.points('points'))))
        if time.time() - started > 3 * expected + 90:
            raise ScreenshotError('the run takes far longer than %.0f s:\n%s'
                                  % (expected, session.log_tail(launch.lab3_name)))
    if monitor.clock is None:
        raise ScreenshotError('no /clock ever came:\n%s' % session.log_tail(launch.lab3_name))


def run_stage(args, session):
    """Explore the Stage stand-in with launch/stage.launch's autopilot; capture the map.

    With --record, the launch's recorder writes PREFIX_<date>.bag (/tf and /base_scan) and
    the launch ends with the autopilot; RViz, started apart, keeps the last markers.
    """
    world = os.path.abspath(args.world)
    launch_args = ['autopilot:=true', 'rviz:=false', 'speedup:=%g' % args.speedup,
                   'duration:=%g' % args.duration, 'world:=%s' % world]
    prefix = os.path.abspath(args.record) if args.record else None
    old_bags = set(glob.glob(prefix + '_*.bag')) if prefix else set()
    if prefix:
        launch_args += ['record:=true', 'bag_prefix:=%s' % prefix]
    monitor = _Monitor()
    rviz = session.start_rviz(args.config or os.path.join(TOP, 'rviz', 'lab3_stage.rviz'))
    _say('exploring %s for %g s of sim time at %gx with launch/stage.launch%s'
         % (os.path.relpath(world), args.duration, args.speedup,
            ', recording' if prefix else ''))
    launch = session.start('stage', ['roslaunch', _package_name(), 'stage.launch']
                           + launch_args)
    try:
        # The autopilot drives for `duration` s from the first sim second or so.
        _wait_for_run(session, monitor, launch, 0.0, args.duration + 1.0, args.speedup)
        if prefix:
            try:
                launch.wait(60)
            except subprocess.TimeoutExpired:
                raise ScreenshotError('stage.launch did not end after the autopilot') from None
        stats = _finish(session, monitor, rviz, args.new_out, settle=2.0)
        _check_on_walls(stats, map_quality.stage_share_on_walls(world, monitor.points('points')),
                        args.new_out)
    except BaseException:
        if prefix:
            session.stop(launch)
            for path in set(glob.glob(prefix + '_*.bag*')) - old_bags:
                os.unlink(path)
        raise
    if prefix:
        session.stop(launch)
        new_bags = sorted(set(glob.glob(prefix + '_*.bag')) - old_bags)
        if len(new_bags) != 1:
            raise ScreenshotError('expected one new %s_*.bag, found %d'
                                  % (args.record, len(new_bags)))
        for path in old_bags:                   # the new recording replaces the old
            os.unlink(path)
        stats['bag'] = new_bags[0]
    return stats


def check(paths):
    """Print each PNG's measurements; return the number of PNGs that fail."""
    failures = 0
    for path in paths:
        try:
            rgb = load_png(path)
        except OSError as err:
            print('%s: cannot read: %s' % (path, err))
            failures += 1
            continue
        problems = map_frame_problems(rgb)
        if problems:
            failures += 1
            print('%s: NOT a map frame: %s' % (path, '; '.join(problems)))
        else:
            stats = frame_stats(rgb)
            print('%s: ok, %dx%d, view %dx%d, markers cover %.1f%% of the view, hues %s'
                  % ((path,) + stats['size'] + stats['view'][2:]
                     + (100 * stats['marker_share'], stats['hues'])))
    return failures


def _set_aside(capture, log_dir):
    """Move a rejected capture from beside the screenshot into the kept logs; return where.

    The output's folder (media/) keeps only whole, accepted screenshots.
    """
    if not os.path.exists(capture):
        return None
    if not os.path.isdir(log_dir):
        os.remove(capture)
        return None
    kept = os.path.join(log_dir, os.path.basename(capture).lstrip('.'))
    shutil.move(capture, kept)
    return kept


def main(argv=None):
    """Parse the command line and take the screenshots."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    sub = parser.add_subparsers(dest='what', required=True)
    for name, default_out in (('fer', 'media/map_fer.png'), ('stage', 'media/map_stage.png')):
        one = sub.add_parser(name)
        one.add_argument('--out', default=os.path.join(TOP, default_out))
        one.add_argument('--visible', action='store_true',
                         help='RViz on $DISPLAY instead of a private Xvfb')
        one.add_argument('--log-dir', help='where the processes\' logs go')
        one.add_argument('--config', help='another RViz configuration (default: rviz/%s)'
                         % ('lab3.rviz' if name == 'fer' else 'lab3_stage.rviz'))
        if name == 'fer':
            one.add_argument('--bag', default=os.path.join(TOP, 'data',
                                                           'fer-bc-ground-floor.bag'))
            one.add_argument('--rate', type=positive_number, default=10.0,
                             help='rosbag play rate (default 10)')
        else:
            # 75 s covers the world and keeps the recording under 4 MB (about 50 kB/s).
            one.add_argument('--duration', type=positive_number, default=75.0,
                             help='sim seconds of exploration (default 75)')
            one.add_argument('--speedup', type=positive_number, default=4.0,
                             help='simulator speed-up (default 4)')
            one.add_argument('--world', default=DEFAULT_WORLD,
                             help='the Stage world to explore (default worlds/simple_rps.world)')
            one.add_argument('--record', metavar='PREFIX',
                             help='also record the exploration (rosbag record -o PREFIX)')
    one = sub.add_parser('check')
    one.add_argument('png', nargs='+')
    args = parser.parse_args(argv)
    if args.what == 'check':
        return 1 if check(args.png) else 0
    runner = run_fer if args.what == 'fer' else run_stage
    if args.what == 'fer' and not os.path.isfile(args.bag):
        print('screenshot: no bag %s (make data builds it)' % args.bag, file=sys.stderr)
        return 1
    if args.what == 'stage' and not os.path.isfile(args.world):
        print('screenshot: no world file %s' % args.world, file=sys.stderr)
        return 1
    started = time.time()
    # The capture goes to a new file first: a failed run leaves the old screenshot alone.
    args.new_out = os.path.join(os.path.dirname(os.path.abspath(args.out)),
                                '.%s.new.png' % os.path.splitext(os.path.basename(args.out))[0])
    session = Session(visible=args.visible, log_dir=args.log_dir, cwd=TOP)
    try:
        with session:
            stats = runner(args, session)
    except (Lab3Error, OSError, subprocess.SubprocessError) as err:
        print('screenshot: %s' % err, file=sys.stderr)
        kept = _set_aside(args.new_out, session.log_dir)
        if kept:
            _say('the rejected capture is %s' % kept)
        if os.path.isdir(session.log_dir):
            _say('the processes\' logs are in %s' % session.log_dir)
        return 1
    except KeyboardInterrupt:
        _set_aside(args.new_out, session.log_dir)
        raise
    os.replace(args.new_out, args.out)
    print('Wrote %s: %d map points, trajectory of %d positions (%.1f m), in %.0f s'
          % (os.path.relpath(args.out), stats['map_points'], stats['trajectory_points'],
             stats['trajectory_length'], time.time() - started))
    if stats.get('bag'):
        print('  recorded %s (/tf and /base_scan)' % os.path.relpath(stats['bag']))
    if stats.get('on_walls') is not None:
        print('  %.1f%% of the map points lie within %g cm of the %s'
              % (100 * stats['on_walls'], 100 * map_quality.WALL_TOLERANCE,
                 'ground-truth walls' if args.what == 'fer' else 'world\'s walls'))
    return 0


if __name__ == '__main__':
    sys.exit(run_command(main, 'screenshot'))
