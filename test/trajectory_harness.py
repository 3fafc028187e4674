"""What the trajectory rostests share: processes with captured output, recorders, checks."""
import contextlib
import os
import signal
import subprocess
import threading
import time

import rosgraph
import rospy

from lab3_0036465831.ros_io.bagio import open_bag

PACKAGE = 'lab3_0036465831'
STARTUP_LINES = ['Starting the trajectory visualization node.',
                 'fixed_frame_id: %s', 'robot_frame_id: %s']
JUMP_LINE = 'Timestamp has jumped backwards. Clearing the trajectory marker.'
TF_EXCEPTION_PREFIX = 'Tf exception: '
LINE_STRIP = 4


def startup_lines(fixed_frame_id, robot_frame_id):
    """Return the three lines the node prints at start."""
    return [STARTUP_LINES[0], STARTUP_LINES[1] % fixed_frame_id,
            STARTUP_LINES[2] % robot_frame_id]


def wait_until(predicate, timeout, step=0.05):
    """Poll ``predicate`` for up to ``timeout`` wall seconds; return its last value."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value or time.monotonic() > deadline:
            return value
        time.sleep(step)


class CapturedProcess:
    """A child process (in its own process group) whose stdout and stderr are kept."""

    def __init__(self, command):
        self.command = command
        self.process = subprocess.Popen(
            command, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, universal_newlines=True, start_new_session=True)
        self._lock = threading.Lock()
        self._stdout, self._stderr = [], []
        self._readers = [threading.Thread(target=self._read, args=(stream, lines), daemon=True)
                         for stream, lines in ((self.process.stdout, self._stdout),
                                               (self.process.stderr, self._stderr))]
        for reader in self._readers:
            reader.start()

    def _read(self, stream, lines):
        for line in stream:
            with self._lock:
                lines.append(line.rstrip('\n'))

    def stdout(self):
        """Return the stdout lines so far."""
        with self._lock:
            return list(self._stdout)

    def stderr(self):
        """Return the stderr lines so far."""
        with self._lock:
            return list(self._stderr)

    def alive(self):
        """Return True while the process runs."""
        return self.process.poll() is None

    def stop(self, timeout=10.0):
        """Interrupt the process group like Ctrl-C; kill it if it does not end in time."""
        if self.alive():
            os.killpg(self.process.pid, signal.SIGINT)
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait()
        for reader in self._readers:
            reader.join(2.0)

    def describe(self):
        """Return the command and the tail of its output, for failure messages."""
        return '%s\n--- stdout (tail)\n%s\n--- stderr (tail)\n%s' % (
            ' '.join(self.command), '\n'.join(self.stdout()[-15:]),
            '\n'.join(self.stderr()[-15:]))


# LAB3_TRAJECTORY_SCRIPT runs the suites against another copy (e.g. a deliberately broken one).
NODE_SCRIPT = os.environ.get('LAB3_TRAJECTORY_SCRIPT') or os.path.join(
    os.path.dirname(os.path.abspath(__file__)), os.pardir, 'scripts',
    'trajectory_visualization.py')


def start_trajectory_node(name, params=None, remaps=None):
    """Start scripts/trajectory_visualization.py under ``name``, output captured.

    The script is run by its path, as rosrun would after finding it.
    """
    command = [os.path.normpath(NODE_SCRIPT), '__name:=%s' % name]
    command += ['_%s:=%s' % item for item in sorted((params or {}).items())]
    command += ['%s:=%s' % item for item in sorted((remaps or {}).items())]
    return CapturedProcess(command)


def play_bag(path, *options, timeout=120.0):
    """Play a bag with --clock to the end (stdin closed: rosbag reads keys from it)."""
    subprocess.run(['rosbag', 'play', '--clock', '-q'] + list(options) + [path],
                   stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, check=True,
                   timeout=timeout)


class Recorder:
    """Keep every message received on a topic, in arrival order."""

    def __init__(self, topic, message_type):
        self._lock = threading.Lock()
        self._messages = []
        self.subscriber = rospy.Subscriber(topic, message_type, self._callback,
                                           queue_size=1000)

    def _callback(self, message):
        with self._lock:
            self._messages.append(message)

    def messages(self):
        """Return the messages so far."""
        with self._lock:
            return list(self._messages)

    def connected(self):
        """Return True once a publisher is connected."""
        return self.subscriber.get_num_connections() > 0


def split_at_restarts(messages, field='points'):
    """Split Marker (or Path: field 'poses') messages into runs at each restart.

    A run starts where the trajectory got shorter than in the message before.
    """
    runs = []
    for message in messages:
        if not runs or len(getattr(message, field)) < len(getattr(runs[-1][-1], field)):
            runs.append([])
        runs[-1].append(message)
    return runs


def xyz(vector):
    """Return (x, y, z) of a Point or Vector3."""
    return (vector.x, vector.y, vector.z)


def node_output_problems(lines, expected_startup):
    """Return the stdout lines that break the printed-output contract, as messages."""
    problems = []
    if lines[:3] != expected_startup:
        problems.append('startup lines %r, expected %r' % (lines[:3], expected_startup))
    for line in lines[3:]:
        if line != JUMP_LINE and not line.startswith(TF_EXCEPTION_PREFIX):
            problems.append('unexpected stdout line %r' % line)
    return problems


def subscribed(topic, node_names):
    """Return True when every node in ``node_names`` subscribes to ``topic``."""
    _, subscriptions, _ = rosgraph.Master(rospy.get_name()).getSystemState()
    subscribers = dict(subscriptions).get(topic, [])
    return all(name in subscribers for name in node_names)


@contextlib.contextmanager
def open_bag_times(path):
    """Yield the (start, end) record times of a bag as rospy.Time."""
    with open_bag(path) as bag:
        yield rospy.Time.from_sec(bag.get_start_time()), rospy.Time.from_sec(bag.get_end_time())
