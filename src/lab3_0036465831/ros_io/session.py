"""A private ROS master (and, for RViz, a private X display) with processes started in it.

The screenshot tool and the benchmarks run the nodes, roslaunch, rosbag and RViz under
their own master, never the default one on port 11311 that a person may be using: roscore
on the first free port from 11911, and for RViz an Xvfb display from :71 with software GL
(unless the session is visible on the desktop's $DISPLAY). Every process is started in its
own process group, its output in a log file of the session, and stopped by its own id
(SIGINT, then SIGTERM, then SIGKILL). No rospy here: the master is reached with the
command-line tools.
"""
import os
import re
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from typing import Callable, List, Optional, Sequence

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.output_file import atomic_output

SCREEN = (1920, 1200)
FIRST_DISPLAY = 71
FIRST_PORT = 11911


class SessionError(Lab3Error):
    """A process of the session cannot be started or does not answer."""


def free_display(first: int = FIRST_DISPLAY) -> int:
    """Return the first X display number from ``first`` that no server holds."""
    for number in range(first, first + 50):
        if not (os.path.exists('/tmp/.X%d-lock' % number)
                or os.path.exists('/tmp/.X11-unix/X%d' % number)):
            return number
    raise SessionError('no free X display number from :%d' % first)


def free_port(first: int = FIRST_PORT) -> int:
    """Return the first TCP port from ``first`` that nothing listens on locally."""
    for port in range(first, first + 100):
        with socket.socket() as sock:
            try:
                sock.bind(('localhost', port))
            except OSError:
                continue
            return port
    raise SessionError('no free TCP port from %d for a ROS master' % first)


def wait_for(ready: Callable[[], bool], timeout: float, what: str) -> None:
    """Poll ``ready`` until it is true; SessionError naming ``what`` after ``timeout`` s."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        if ready():
            return
        time.sleep(0.2)
    raise SessionError('timed out waiting for %s' % what)


def _port_open(port: int) -> bool:
    with socket.socket() as sock:
        return sock.connect_ex(('localhost', port)) == 0


class Session:
    """A private master (and display) with the processes started in it; a context manager.

    Args:
        display: start a private Xvfb display for RViz (or use $DISPLAY when visible).
        visible: RViz on the desktop's $DISPLAY instead of a private Xvfb.
        sim_time: set ``/use_sim_time`` true before anything else starts (RViz reads it
            once, at its start).
        log_dir: where the processes' logs go (default: a temporary folder, removed after a
            run without an error and kept after a failed one: see ``log_dir``).
        cwd: the processes' working directory (default: the caller's).
    """

    def __init__(self, display: bool = True, visible: bool = False, sim_time: bool = True,
                 log_dir: Optional[str] = None, cwd: Optional[str] = None) -> None:
        self.display = display
        self.visible = visible
        self.sim_time = sim_time
        self.cwd = cwd
        self.rviz_config = None
        self.own_log_dir = log_dir is None
        self.log_dir = log_dir or tempfile.mkdtemp(prefix='lab3_session.')
        os.makedirs(self.log_dir, exist_ok=True)
        self.procs: List[subprocess.Popen] = []
        self.env = dict(os.environ)
        self.env['PATH'] = '/usr/bin:/bin:' + self.env.get('PATH', '')
        # ROS nodes find each other by host name; where it does not resolve (a container,
        # a chroot), use the loopback name.
        if not self.env.get('ROS_HOSTNAME') and not self.env.get('ROS_IP'):
            try:
                socket.gethostbyname(socket.gethostname())
            except OSError:
                self.env['ROS_HOSTNAME'] = os.environ['ROS_HOSTNAME'] = 'localhost'

    @property
    def master_uri(self) -> str:
        """The session master's URI (also set in this process's environment)."""
        return self.env['ROS_MASTER_URI']

    def __enter__(self) -> 'Session':
        try:
            if self.display and not self.visible:
                self._start_display()
                self.env['LIBGL_ALWAYS_SOFTWARE'] = '1'     # Xvfb has no GPU
            elif self.display and not self.env.get('DISPLAY'):
                raise SessionError('a visible session needs a desktop ($DISPLAY is not set)')
            self._start_master()
            if self.sim_time:
                wait_for(self._set_sim_time, 20, 'the ROS master to answer')
        except BaseException:
            self.stop_all()
            raise
        return self

    def __exit__(self, exc_type, exc, trace) -> None:
        self.stop_all()
        if exc_type is None and self.own_log_dir:
            shutil.rmtree(self.log_dir, ignore_errors=True)

    def _start_master(self) -> None:
        """Start roscore on the first free port from FIRST_PORT (retrying on a race)."""
        first = FIRST_PORT
        for _ in range(5):
            port = free_port(first)
            self.env['ROS_MASTER_URI'] = 'http://localhost:%d' % port
            os.environ['ROS_MASTER_URI'] = self.env['ROS_MASTER_URI']
            core = self.start('roscore', ['roscore', '-p', str(port)])
            wait_for(lambda: core.poll() is not None or _port_open(port), 20,
                     'the ROS master on port %d' % port)
            time.sleep(1.0)     # roscore quits at once when another master took the port
            if core.poll() is None:
                return
            self.stop(core)
            first = port + 1
        raise SessionError('cannot start a ROS master (log: %s/roscore.log)' % self.log_dir)

    def _set_sim_time(self) -> bool:
        try:
            self.run(['rosparam', 'set', '/use_sim_time', 'true'], timeout=10)
        except (SessionError, subprocess.TimeoutExpired):
            return False
        return True

    def _start_display(self) -> None:
        for _ in range(5):
            number = free_display()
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
        raise SessionError('cannot start Xvfb (log: %s/xvfb.log)' % self.log_dir)

    def start(self, name: str, cmd: Sequence[str], stdin=subprocess.DEVNULL) -> subprocess.Popen:
        """Start cmd in the session; its output goes to LOG_DIR/name.log."""
        with open(os.path.join(self.log_dir, name + '.log'), 'ab') as log:
            proc = subprocess.Popen(list(cmd), env=self.env, cwd=self.cwd, stdin=stdin,
                                    stdout=log, stderr=subprocess.STDOUT,
                                    start_new_session=True)
        proc.lab3_name = name
        self.procs.append(proc)
        return proc

    def run(self, cmd: Sequence[str], timeout: float = 30) -> str:
        """Run a short command in the session; return its stdout (SessionError if it fails)."""
        done = subprocess.run(list(cmd), env=self.env, cwd=self.cwd, stdin=subprocess.DEVNULL,
                              capture_output=True, timeout=timeout)
        if done.returncode != 0:
            raise SessionError('%s failed: %s' % (' '.join(cmd),
                                                  done.stderr.decode().strip()[-300:]))
        return done.stdout.decode()

    def stop(self, proc: subprocess.Popen, timeout: float = 10) -> None:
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

    def stop_all(self) -> None:
        """Stop every process of the session, the last started first."""
        for proc in reversed(list(self.procs)):
            self.stop(proc)

    def log_tail(self, name: str, lines: int = 15) -> str:
        """Return the last lines of a process's log ('' when there is none)."""
        try:
            with open(os.path.join(self.log_dir, name + '.log'), errors='replace') as f:
                return ''.join(f.readlines()[-lines:])
        except OSError:
            return ''

    def start_rviz(self, config: str, timeout: float = 90) -> subprocess.Popen:
        """Start RViz with a configuration; return once its window is up."""
        self.rviz_config = os.path.basename(config)
        rviz = self.start('rviz', ['rviz', '-d', config])
        wait_for(lambda: rviz.poll() is not None or self.rviz_window(), timeout,
                 'the RViz window')
        if rviz.poll() is not None:
            raise SessionError('RViz exited at start:\n%s' % self.log_tail('rviz'))
        return rviz

    def rviz_window(self) -> Optional[str]:
        """Return the X id of RViz's main window, or None while it is not mapped.

        The whole tree is searched (a desktop's window manager puts its frames between the
        root and the client windows); a window titled with our configuration's name, as
        RViz titles it, wins over any other RViz a person may have open.
        """
        try:
            tree = self.run(['xwininfo', '-root', '-tree'], timeout=10)
        except (SessionError, subprocess.TimeoutExpired):
            return None
        best = None
        for match in re.finditer(r'^\s*(0x[0-9a-f]+) "([^"]*RViz[^"]*)".*?(\d+)x(\d+)',
                                 tree, re.M):
            area = int(match.group(3)) * int(match.group(4))
            ours = bool(self.rviz_config) and self.rviz_config in match.group(2)
            if area > 100 * 100 and (best is None or (ours, area) > best[1]):
                best = (match.group(1), (ours, area))
        return best[0] if best else None

    def capture(self, window: str, out: str) -> None:
        """Write the window's pixels to out (PNG) atomically."""
        os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
        with atomic_output(out) as tmp_path:
            self.run(['import', '-window', window, tmp_path], timeout=60)
