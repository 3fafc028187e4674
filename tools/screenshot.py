#!/usr/bin/env python3
"""Take the assignment's RViz screenshots (Task 4 h) from the real RViz.

Usage (in the sourced workspace, e.g. through tools/rosenv):
  python3 tools/screenshot.py fer   [--bag data/fer-bc-ground-floor.bag] [--out media/map_fer.png]
  python3 tools/screenshot.py stage [--out media/map_stage.png] [--duration SIM_S]
                                    [--record bags/stage_exploration]
  python3 tools/screenshot.py check PNG...

`fer` replays the whole bag with accumulation on into the trajectory and mapping nodes,
with RViz showing rviz/lab3.rviz; `stage` runs an autopilot exploration of the Stage
stand-in with rviz/lab3_stage.rviz. When the replay or the exploration is over and the last
map marker has arrived, the RViz window is captured (`import -window`). RViz runs on a
private Xvfb display with software GL unless --visible is given (then on $DISPLAY, for a
person to watch), under a private ROS master (port 11911 or the next free one), never the
default 11311. With --record the exploration is recorded as the assignment asks
(PREFIX_<date>.bag with /tf and /base_scan); the new bag replaces older PREFIX_*.bag only
when the whole run succeeded. `check` tells whether PNGs look like an RViz frame with a map.
"""
import argparse
import glob
import math
import os
import re
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time

import numpy as np

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), '..'))
SCREEN = (1920, 1200)
FIRST_DISPLAY = 71
FIRST_PORT = 11911

# RViz's default background (Global Options: Background Color) and the share of colourful
# pixels (markers, scan) a view with a map in it must have.
BACKGROUND = (48, 48, 48)
MIN_MARKER_SHARE = 0.01
MIN_HUE_SHARE = 0.001
# Share of the FER map's points that must lie within 5 cm of the ground-truth walls.
MIN_ON_WALLS = 0.9


class ScreenshotError(Exception):
    """A reason the screenshot cannot be taken."""


# ---------------------------------------------------------------------------------------
# What a screenshot must show: pure numpy, used by `check` and by the unit tests.

def find_view(rgb: np.ndarray, background=BACKGROUND, tolerance: int = 6):
    """Return (top, bottom, left, right) of the 3D view: the box of background pixels.

    The view is the one large area painted in RViz's background colour; the panels around
    it are light. Rows and columns count as view when a tenth of them is background.
    """
    diff = np.abs(rgb[:, :, :3].astype(np.int16) - np.array(background, np.int16))
    is_background = np.all(diff <= tolerance, axis=2)
    rows = np.flatnonzero(is_background.mean(axis=1) > 0.1)
    cols = np.flatnonzero(is_background.mean(axis=0) > 0.1)
    if rows.size == 0 or cols.size == 0:
        raise ScreenshotError('no RViz 3D view (background %s) in the image' % (background,))
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1


def frame_stats(rgb: np.ndarray) -> dict:
    """Measure an RViz frame: where the view is and how much of it the markers cover.

    Colourful pixels (max - min channel > 60) are the markers and the LaserScan display: the
    grid, the background and the panels are grey. Their hues are binned in 12 bins of 30
    degrees; `hues` lists the bins holding at least MIN_HUE_SHARE of the view.
    """
    top, bottom, left, right = find_view(rgb)
    view = rgb[top:bottom, left:right, :3].astype(np.int16)
    high = view.max(axis=2)
    low = view.min(axis=2)
    colourful = (high - low) > 60
    pixels = view.shape[0] * view.shape[1]
    r, g, b = (view[:, :, i][colourful].astype(float) for i in range(3))
    chroma = (high - low)[colourful].astype(float)
    hue = np.degrees(np.arctan2(np.sqrt(3.0) * (g - b), 2 * r - g - b)) % 360.0
    counts = np.bincount((hue // 30).astype(int) % 12, minlength=12)
    wide = view.astype(np.int32)
    packed = (wide[:, :, 0] << 16) | (wide[:, :, 1] << 8) | wide[:, :, 2]
    hues = [int(i * 30) for i in range(12) if counts[i] >= MIN_HUE_SHARE * pixels]
    return {
        'size': (rgb.shape[1], rgb.shape[0]),
        'view': (left, top, right - left, bottom - top),
        'view_share': pixels / float(rgb.shape[0] * rgb.shape[1]),
        'marker_share': float(colourful.sum()) / pixels,
        'hues': hues,
        'distinct_levels': int(np.unique(packed).size),
        'mean_chroma': float(chroma.mean()) if chroma.size else 0.0,
    }


def colour_share(rgb: np.ndarray, colour, hue_tolerance: float = 20.0) -> float:
    """Return the share of the 3D view's pixels drawn in a marker's colour.

    colour is (r, g, b[, a]) in 0..1, as in a Marker message. A pixel counts when it is
    colourful (max - min channel > 40) and its hue is within hue_tolerance degrees of the
    colour's: shading and blending with the background change the value, not the hue.
    """
    top, bottom, left, right = find_view(rgb)
    view = rgb[top:bottom, left:right, :3].astype(float)
    r, g, b = view[:, :, 0], view[:, :, 1], view[:, :, 2]
    chroma = view.max(axis=2) - view.min(axis=2)
    hue = np.degrees(np.arctan2(np.sqrt(3.0) * (g - b), 2 * r - g - b)) % 360.0
    cr, cg, cb = (float(c) for c in colour[:3])
    target = math.degrees(math.atan2(math.sqrt(3.0) * (cg - cb), 2 * cr - cg - cb)) % 360.0
    distance = np.abs(hue - target) % 360.0
    distance = np.minimum(distance, 360.0 - distance)
    return float(np.mean((chroma > 40) & (distance <= hue_tolerance)))


def map_frame_problems(rgb: np.ndarray) -> list:
    """Return why rgb is not an RViz frame with a map and a trajectory in it ([] if it is)."""
    try:
        stats = frame_stats(rgb)
    except ScreenshotError as err:
        return [str(err)]
    problems = []
    if stats['size'][0] < 800 or stats['size'][1] < 600:
        problems.append('image %dx%d is smaller than an RViz window' % stats['size'])
    if stats['view_share'] < 0.3:
        problems.append('the 3D view covers only %.0f%% of the image'
                        % (100 * stats['view_share']))
    if stats['marker_share'] < MIN_MARKER_SHARE:
        problems.append('markers cover %.2f%% of the view (blank, or just the grid)'
                        % (100 * stats['marker_share']))
    if stats['marker_share'] > 0.8:
        problems.append('markers cover %.0f%% of the view: not a map'
                        % (100 * stats['marker_share']))
    if len(stats['hues']) < 2:
        problems.append('only %d marker colour(s) in view: need the map points and the '
                        'trajectory' % len(stats['hues']))
    return problems


def load_png(path):
    """Load an image as an RGB uint8 array (PIL)."""
    from PIL import Image
    with Image.open(path) as image:
        return np.asarray(image.convert('RGB'))


# ---------------------------------------------------------------------------------------
# The last marker on a topic, decoded cheaply from its serialised bytes.

def marker_points(buff: bytes) -> np.ndarray:
    """Return the (N, 3) points of a serialised visualization_msgs/Marker."""
    offset = 12                                     # header seq, stamp
    for _ in range(2):                              # header.frame_id, ns
        (length,) = struct.unpack_from('<I', buff, offset)
        offset += 4 + length
    # id, type, action; pose and scale; color; lifetime; frame_locked
    offset += 3 * 4 + 10 * 8 + 4 * 4 + 2 * 4 + 1
    (count,) = struct.unpack_from('<I', buff, offset)
    offset += 4
    return np.frombuffer(buff, '<f8', count * 3, offset).reshape(count, 3)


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


# ---------------------------------------------------------------------------------------
# Processes: a display, a master, the nodes; stopped by their own ids.

def _free_display(first=FIRST_DISPLAY):
    for number in range(first, first + 50):
        if not (os.path.exists('/tmp/.X%d-lock' % number)
                or os.path.exists('/tmp/.X11-unix/X%d' % number)):
            return number
    raise ScreenshotError('no free X display number from :%d' % first)


def _free_port(first=FIRST_PORT):
    for port in range(first, first + 100):
        with socket.socket() as sock:
            try:
                sock.bind(('localhost', port))
            except OSError:
                continue
            return port
    raise ScreenshotError('no free TCP port from %d for a ROS master' % first)


class Session:
    """A private display and ROS master with the processes started in it."""

    def __init__(self, visible=False, log_dir=None):
        self.visible = visible
        self.rviz_config = None
        self.own_log_dir = log_dir is None
        self.log_dir = log_dir or tempfile.mkdtemp(prefix='lab3_screenshot.')
        os.makedirs(self.log_dir, exist_ok=True)
        self.procs = []
        self.env = dict(os.environ)
        self.env['PATH'] = '/usr/bin:/bin:' + self.env.get('PATH', '')
        # ROS nodes find each other by host name; where it does not resolve (a container,
        # a chroot), use the loopback name.
        if not self.env.get('ROS_HOSTNAME') and not self.env.get('ROS_IP'):
            try:
                socket.gethostbyname(socket.gethostname())
            except OSError:
                self.env['ROS_HOSTNAME'] = os.environ['ROS_HOSTNAME'] = 'localhost'

    def __enter__(self):
        if not self.visible:
            self._start_display()
        elif not self.env.get('DISPLAY'):
            raise ScreenshotError('--visible needs a desktop ($DISPLAY is not set)')
        if not self.visible:
            self.env['LIBGL_ALWAYS_SOFTWARE'] = '1'     # Xvfb has no GPU
        self._start_master()
        # Both runs are on a sim clock (the bag's, the simulator's). RViz reads the
        # parameter once at start, so it must be set before RViz starts.
        self._wait(lambda: self._set_sim_time(), 20, 'the ROS master to answer')
        return self

    def _start_master(self):
        """Start roscore on the first free port from FIRST_PORT (retrying on a race)."""
        first = FIRST_PORT
        for _ in range(5):
            port = _free_port(first)
            self.env['ROS_MASTER_URI'] = 'http://localhost:%d' % port
            os.environ['ROS_MASTER_URI'] = self.env['ROS_MASTER_URI']
            core = self.start('roscore', ['roscore', '-p', str(port)])
            self._wait(lambda: core.poll() is not None or self._master_up(port), 20,
                       'the ROS master on port %d' % port)
            time.sleep(1.0)     # roscore quits at once when another master took the port
            if core.poll() is None:
                return
            self.stop(core)
            first = port + 1
        raise ScreenshotError('cannot start a ROS master (log: %s/roscore.log)' % self.log_dir)

    def _set_sim_time(self):
        try:
            self.run(['rosparam', 'set', '/use_sim_time', 'true'], timeout=10)
        except (ScreenshotError, subprocess.TimeoutExpired):
            return False
        return True

    def __exit__(self, exc_type, exc, trace):
        self.stop_all()
        if exc_type is None and self.own_log_dir:
            shutil.rmtree(self.log_dir, ignore_errors=True)
        elif exc_type is not None:
            _say('the processes\' logs are in %s' % self.log_dir)

    def _start_display(self):
        for _ in range(5):
            number = _free_display()
            proc = self.start('xvfb', ['Xvfb', ':%d' % number, '-screen', '0',
                                       '%dx%dx24' % SCREEN, '-nolisten', 'tcp'])
            socket_path = '/tmp/.X11-unix/X%d' % number
            deadline = time.time() + 10
            while time.time() < deadline and proc.poll() is None \
                    and not os.path.exists(socket_path):
                time.sleep(0.1)
            if proc.poll() is None and os.path.exists(socket_path):
                self.env['DISPLAY'] = ':%d' % number
                return
            self.stop(proc)
        raise ScreenshotError('cannot start Xvfb (log: %s/xvfb.log)' % self.log_dir)

    @staticmethod
    def _master_up(port):
        with socket.socket() as sock:
            return sock.connect_ex(('localhost', port)) == 0

    @staticmethod
    def _wait(ready, timeout, what):
        deadline = time.time() + timeout
        while time.time() < deadline:
            if ready():
                return
            time.sleep(0.2)
        raise ScreenshotError('timed out waiting for %s' % what)

    def start(self, name, cmd, stdin=subprocess.DEVNULL):
        """Start cmd in the session; its output goes to LOG_DIR/name.log."""
        log = open(os.path.join(self.log_dir, name + '.log'), 'ab')
        proc = subprocess.Popen(cmd, env=self.env, cwd=TOP, stdin=stdin, stdout=log,
                                stderr=subprocess.STDOUT, start_new_session=True)
        proc.lab3_name = name
        self.procs.append(proc)
        return proc

    def run(self, cmd, timeout=30):
        """Run a short command in the session; return its stdout."""
        done = subprocess.run(cmd, env=self.env, cwd=TOP, stdin=subprocess.DEVNULL,
                              capture_output=True, timeout=timeout)
        if done.returncode != 0:
            raise ScreenshotError('%s failed: %s' % (' '.join(cmd),
                                                     done.stderr.decode().strip()[-300:]))
        return done.stdout.decode()

    def stop(self, proc, timeout=10):
        """Stop one process (and its process group) with SIGINT, then SIGTERM, SIGKILL."""
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if proc.poll() is not None:
                break
            try:
                os.killpg(proc.pid, sig)
            except ProcessLookupError:
                break
            try:
                proc.wait(timeout)
            except subprocess.TimeoutExpired:
                continue
        if proc in self.procs:
            self.procs.remove(proc)

    def stop_all(self):
        for proc in reversed(list(self.procs)):
            self.stop(proc)

    def log_tail(self, name, lines=15):
        try:
            with open(os.path.join(self.log_dir, name + '.log'), errors='replace') as f:
                return ''.join(f.readlines()[-lines:])
        except OSError:
            return ''

    def rviz_window(self):
        """Return the X id of RViz's main window, or None while it is not mapped.

        The whole tree is searched (a desktop's window manager puts its frames between the
        root and the client windows); a window titled with our configuration's name, as
        RViz titles it, wins over any other RViz a person may have open.
        """
        try:
            tree = self.run(['xwininfo', '-root', '-tree'], timeout=10)
        except (ScreenshotError, subprocess.TimeoutExpired):
            return None
        best = None
        for match in re.finditer(r'^\s*(0x[0-9a-f]+) "([^"]*RViz[^"]*)".*?(\d+)x(\d+)',
                                 tree, re.M):
            area = int(match.group(3)) * int(match.group(4))
            ours = bool(self.rviz_config) and self.rviz_config in match.group(2)
            if area > 100 * 100 and (best is None or (ours, area) > best[1]):
                best = (match.group(1), (ours, area))
        return best[0] if best else None

    def capture(self, window, out):
        """Write the window's pixels to out (PNG) atomically."""
        os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
        tmp = '%s.tmp.png' % out
        self.run(['import', '-window', window, tmp], timeout=60)
        os.replace(tmp, out)


# ---------------------------------------------------------------------------------------
# The two runs.

def _say(msg):
    print('screenshot: %s' % msg, file=sys.stderr, flush=True)


def _package_name():
    from lab3_0036465831.reporting.answers import package_name
    return package_name(os.path.join(TOP, 'package.xml'))


def _start_rviz(session, config):
    session.rviz_config = os.path.basename(config)
    rviz = session.start('rviz', ['rviz', '-d', config])
    session._wait(lambda: rviz.poll() is not None or session.rviz_window(), 90,
                  'the RViz window')
    if rviz.poll() is not None:
        raise ScreenshotError('RViz exited at start:\n%s' % session.log_tail('rviz'))
    return rviz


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
        except ScreenshotError:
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
    import rosbag
    bag_path = os.path.abspath(args.bag)
    if not os.path.isfile(bag_path):
        raise ScreenshotError('no bag %s (make data builds it)' % args.bag)
    with rosbag.Bag(bag_path) as bag:
        start_time, end_time = bag.get_start_time(), bag.get_end_time()
    monitor = _Monitor()
    rviz = _start_rviz(session, args.config or os.path.join(TOP, 'rviz', 'lab3.rviz'))
    _say('replaying %s (%.0f s of data, all of it) at %gx with launch/fer.launch'
         % (os.path.relpath(bag_path), end_time - start_time, args.rate))
    launch = session.start('fer', ['roslaunch', _package_name(), 'fer.launch',
                                   'bag:=%s' % bag_path, 'rate:=%g' % args.rate, 'start:=0',
                                   'accumulate_points:=true', 'rviz:=false'])
    _wait_for_run(session, monitor, launch, start_time, end_time, args.rate)
    stats = _finish(session, monitor, rviz, args.new_out, settle=3.0)
    stats['on_walls'] = _share_on_walls(bag_path, monitor.points('points'))
    if stats['on_walls'] is not None and stats['on_walls'] < MIN_ON_WALLS:
        raise ScreenshotError('the map is smeared: only %.1f%% of its points lie within 5 cm '
                              'of the walls (a replay too fast for this machine? try a lower '
                              '--rate); the capture is %s'
                              % (100 * stats['on_walls'], args.new_out))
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


def _share_on_stage_walls(world_path, points, tolerance=0.05):
    """Return the share of Stage map points (odom) within tolerance of the world's walls."""
    from lab3_0036465831.errors import Lab3Error
    from lab3_0036465831.standins.stage.sim import OccupancyGrid
    from lab3_0036465831.standins.stage.world import load_world
    if not len(points):
        return None
    try:
        world = load_world(world_path)
    except Lab3Error:
        return None
    grid = OccupancyGrid(world)
    # Walls grown by the tolerance (a square of cells: a little more than a disc).
    grow = int(math.ceil(tolerance / grid.resolution))
    padded = np.pad(grid.laser, grow)
    near = np.zeros_like(grid.laser)
    rows, cols = grid.laser.shape
    for dr in range(2 * grow + 1):
        for dc in range(2 * grow + 1):
            near |= padded[dr:dr + rows, dc:dc + cols]
    # odom is the robot's start pose (Stage's odometry starts at zero there).
    origin = world.robot.odom_origin
    c, s = math.cos(origin.yaw), math.sin(origin.yaw)
    x = origin.x + c * points[:, 0] - s * points[:, 1]
    y = origin.y + s * points[:, 0] + c * points[:, 1]
    row, col = grid.cell_of(x, y)
    inside = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
    hits = np.zeros(len(points), dtype=bool)
    hits[inside] = near[row[inside], col[inside]]
    return float(hits.mean())


def _share_on_walls(bag_path, points, tolerance=0.05):
    """Return the share of map points within tolerance of the ground-truth walls, or None."""
    from lab3_0036465831.errors import Lab3Error
    from lab3_0036465831.standins.fer.floorplan import floorplan_path, load_floorplan
    if not len(points) or not os.path.isfile(floorplan_path(bag_path)):
        return None
    try:
        plan = load_floorplan(floorplan_path(bag_path))
    except Lab3Error:
        return None
    return float(np.mean(plan.distance_to_walls(points) <= tolerance))


def run_stage(args, session):
    """Explore the Stage stand-in with launch/stage.launch's autopilot; capture the map.

    With --record, the launch's recorder writes PREFIX_<date>.bag (/tf and /base_scan) and
    the launch ends with the autopilot; RViz, started apart, keeps the last markers.
    """
    launch_args = ['autopilot:=true', 'rviz:=false', 'speedup:=%g' % args.speedup,
                   'duration:=%g' % args.duration]
    prefix = os.path.abspath(args.record) if args.record else None
    old_bags = set(glob.glob(prefix + '_*.bag')) if prefix else set()
    if prefix:
        launch_args += ['record:=true', 'bag_prefix:=%s' % prefix]
    monitor = _Monitor()
    rviz = _start_rviz(session, args.config or os.path.join(TOP, 'rviz', 'lab3_stage.rviz'))
    _say('exploring the Stage world for %g s of sim time at %gx with launch/stage.launch%s'
         % (args.duration, args.speedup, ', recording' if prefix else ''))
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
        stats['on_walls'] = _share_on_stage_walls(
            os.path.join(TOP, 'worlds', 'simple_rps.world'), monitor.points('points'))
        if stats['on_walls'] is not None and stats['on_walls'] < MIN_ON_WALLS:
            raise ScreenshotError('the map is smeared: only %.1f%% of its points lie within '
                                  '5 cm of the walls; the capture is %s'
                                  % (100 * stats['on_walls'], args.new_out))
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
            one.add_argument('--rate', type=float, default=10.0,
                             help='rosbag play rate (default 10)')
        else:
            # 75 s covers the world and keeps the recording under 4 MB (about 50 kB/s).
            one.add_argument('--duration', type=float, default=75.0,
                             help='sim seconds of exploration (default 75)')
            one.add_argument('--speedup', type=float, default=4.0,
                             help='simulator speed-up (default 4)')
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
    started = time.time()
    # The capture goes to a new file first: a failed run leaves the old screenshot alone.
    args.new_out = os.path.join(os.path.dirname(os.path.abspath(args.out)),
                                '.%s.new.png' % os.path.splitext(os.path.basename(args.out))[0])
    try:
        with Session(visible=args.visible, log_dir=args.log_dir) as session:
            stats = runner(args, session)
    except (ScreenshotError, OSError, subprocess.SubprocessError) as err:
        print('screenshot: %s' % err, file=sys.stderr)
        return 1
    os.replace(args.new_out, args.out)
    print('Wrote %s: %d map points, trajectory of %d positions (%.1f m), in %.0f s'
          % (os.path.relpath(args.out), stats['map_points'], stats['trajectory_points'],
             stats['trajectory_length'], time.time() - started))
    if stats.get('bag'):
        print('  recorded %s (/tf and /base_scan)' % os.path.relpath(stats['bag']))
    if stats.get('on_walls') is not None:
        print('  %.1f%% of the map points lie within 5 cm of the %s'
              % (100 * stats['on_walls'], 'ground-truth walls' if args.what == 'fer'
                 else 'world\'s walls'))
    return 0


if __name__ == '__main__':
    sys.exit(main())
