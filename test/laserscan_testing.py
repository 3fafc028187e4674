"""Shared pieces of the laserscan rostests: bags written by the tests, the node under test
run as a child process (so its stdout can be asserted), playback and references.

The references are independent of the package's library: a per-beam loop for the
projection, laser_geometry for what RViz's LaserScan display draws, and tf2's own
BufferCore plus tf2_geometry_msgs for the transform into the fixed frame.
"""
import math
import os
import shutil
import signal
import struct
import subprocess
import tempfile
import threading
import time

import numpy as np
import rosbag
import rosgraph
import rospkg
import rospy
import tf2_geometry_msgs
import tf2_py
from geometry_msgs.msg import PointStamped, TransformStamped
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker

from lab3_0036465831.ros_io.msgs import connection_header, laser_scan, planar_transform
from lab3_0036465831.ros_io.markers import xy_from_points

PACKAGE = 'lab3_0036465831'


# ---------------------------------------------------------------- bags written by tests

def make_transform(stamp, parent, child, x, y, z, yaw):
    """Return a TransformStamped of a yaw-only pose (stamp in seconds)."""
    return planar_transform(rospy.Time.from_sec(stamp), parent, child, x, y, z, yaw)


def make_scan(stamp, frame_id, ranges, angle_min=-3 * math.pi / 4,
              angle_increment=math.radians(0.25), range_min=0.05, range_max=30.0):
    """Return a LaserScan with the given ranges and geometry."""
    return laser_scan(rospy.Time.from_sec(stamp), frame_id, [float(r) for r in ranges],
                      angle_min, angle_increment, range_min, range_max, scan_time=0.025)


def latched_header(topic, message_class):
    """Return the full connection header rosbag play needs to re-latch a topic."""
    return connection_header(topic, message_class, '/test_writer', latching=True)


def write_bag(path, tf_messages, static_transforms, scans, scan_topic='/scan_front',
              tf_class=TFMessage, record_offset=0.0):
    """Write a bag: /tf_static (latched) first, then /tf and scans at their stamps.

    Args:
        path: bag file to write.
        tf_messages: list of lists of TransformStamped (one /tf message each).
        static_transforms: list of TransformStamped for one latched /tf_static message.
        scans: list of LaserScan.
        scan_topic: the scan topic.
        tf_class: message class of /tf (tf/tfMessage for tf1-era bags).
        record_offset: seconds added to the stamps to give the record times (the clock).
    """
    offset = rospy.Duration.from_sec(record_offset)
    records = []
    for transforms in tf_messages:
        records.append((transforms[0].header.stamp, '/tf', tf_class(transforms=transforms)))
    for scan in scans:
        records.append((scan.header.stamp, scan_topic, scan))
    records.sort(key=lambda record: (record[0], record[1] != '/tf'))
    with rosbag.Bag(path, 'w') as bag:
        if static_transforms:
            first = records[0][0] if records else rospy.Time(1)
            bag.write('/tf_static', TFMessage(transforms=static_transforms), first + offset,
                      connection_header=latched_header('/tf_static', TFMessage))
        for stamp, topic, message in records:
            bag.write(topic, message, stamp + offset)


def read_scans(path, topic='/scan_front'):
    """Return the scans of a bag as read back (float32 ranges, as the node gets them)."""
    with rosbag.Bag(path) as bag:
        return [message for _, message, _ in bag.read_messages(topics=[topic])]


def reference_buffer(path):
    """Return a tf2 BufferCore holding every transform of a bag (/tf and /tf_static)."""
    core = tf2_py.BufferCore(rospy.Duration(3600.0))
    with rosbag.Bag(path) as bag:
        for topic, message, _ in bag.read_messages(topics=['/tf', '/tf_static']):
            for transform in message.transforms:
                clean = TransformStamped()
                clean.header.stamp = transform.header.stamp
                clean.header.frame_id = transform.header.frame_id.lstrip('/')
                clean.child_frame_id = transform.child_frame_id.lstrip('/')
                for axis in 'xyz':
                    setattr(clean.transform.translation, axis,
                            getattr(transform.transform.translation, axis))
                for axis in 'xyzw':
                    setattr(clean.transform.rotation, axis,
                            getattr(transform.transform.rotation, axis))
                if topic == '/tf_static':
                    core.set_transform_static(clean, 'bag')
                else:
                    core.set_transform(clean, 'bag')
    return core


# ------------------------------------------------------------------------- references

def reference_projection(scan):
    """Return the (N, 2) laser-frame points of a scan, one beam at a time (the display's rule)."""
    points = []
    for index, value in enumerate(scan.ranges):
        if math.isfinite(value) and value != 0.0 and scan.range_min <= value < scan.range_max:
            angle = scan.angle_min + index * scan.angle_increment
            if math.isfinite(angle):  # a NaN/inf angle makes a point nothing can draw
                points.append((value * math.cos(angle), value * math.sin(angle)))
    return np.array(points, dtype=np.float64).reshape(-1, 2)


def laser_geometry_projection(scan):
    """Return the (N, 2) points laser_geometry (RViz's LaserScan display rule) makes."""
    from laser_geometry import LaserProjection
    from sensor_msgs import point_cloud2
    cloud = LaserProjection().projectLaser(scan)
    return np.array([p[:2] for p in point_cloud2.read_points(cloud, ('x', 'y'))],
                    dtype=np.float64).reshape(-1, 2)


def reference_fixed_points(core, fixed_frame, scan):
    """Return the scan's points in the fixed frame, via tf2 at the scan stamp, and the pose."""
    transform = core.lookup_transform_core(fixed_frame, scan.header.frame_id.lstrip('/'),
                                           scan.header.stamp)
    out = []
    for x, y in reference_projection(scan):
        point = PointStamped()
        point.header = scan.header
        point.point.x = x
        point.point.y = y
        result = tf2_geometry_msgs.do_transform_point(point, transform).point
        out.append((result.x, result.y))
    t = transform.transform
    pose = (t.translation.x, t.translation.y, t.translation.z,
            t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w)
    return np.array(out, dtype=np.float64).reshape(-1, 2), pose


def marker_xy(marker):
    """Return the (N, 2) x, y of a marker's points."""
    return xy_from_points(marker.points)


# ---------------------------------------------------------------- processes and topics

class NodeUnderTest:
    """A node of scripts/ run as a child process, its stdout and stderr kept in files.

    The script is run by its path (its shebang and executable bit are part of the test);
    rosrun would do the same, but stops to ask when the workspace shows it twice.
    """

    def __init__(self, script, name, args=()):
        """Start ``scripts/<script> __name:=name args...``."""
        self.directory = tempfile.mkdtemp(prefix='laserscan_%s_' % name)
        self.name = '/' + name
        self._final = None  # (stdout, stderr) once stopped
        self._stdout = open(os.path.join(self.directory, 'stdout.txt'), 'w+')
        self._stderr = open(os.path.join(self.directory, 'stderr.txt'), 'w+')
        self.process = subprocess.Popen(
            [os.path.join(rospkg.RosPack().get_path(PACKAGE), 'scripts', script),
             '__name:=%s' % name] + list(args),
            stdin=subprocess.DEVNULL, stdout=self._stdout, stderr=self._stderr)

    def stdout_lines(self):
        """Return what the node printed so far, as lines."""
        if self._final is not None:
            return self._final[0].splitlines()
        with open(self._stdout.name) as stream:
            return stream.read().splitlines()

    def stderr_text(self):
        """Return what the node wrote on stderr so far."""
        if self._final is not None:
            return self._final[1]
        with open(self._stderr.name) as stream:
            return stream.read()

    def alive(self):
        """Return whether the process is still running."""
        return self.process.poll() is None

    def stop(self):
        """Stop the node with SIGINT (as Ctrl-C would), then SIGKILL if it lingers."""
        if self.alive():
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if self._final is None:
            self._final = ('\n'.join(self.stdout_lines()), self.stderr_text())
            self._stdout.close()
            self._stderr.close()
            shutil.rmtree(self.directory, ignore_errors=True)


def wait_for(condition, timeout, what):
    """Wait (wall clock) until ``condition()`` is true; raise AssertionError naming ``what``."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return
        time.sleep(0.05)
    raise AssertionError('timed out after %.0f s waiting for %s' % (timeout, what))


def subscribed(node_name, topics):
    """Return whether the node subscribes to every one of ``topics`` (asks the master)."""
    _, subscribers, _ = rosgraph.Master('/laserscan_test').getSystemState()
    table = {topic: set(nodes) for topic, nodes in subscribers}
    return all(node_name in table.get(topic, ()) for topic in topics)


def play(bag_path, *options, timeout=120.0):
    """Play a bag with --clock, waiting for subscribers; return when it has finished."""
    command = ['rosbag', 'play', '--clock', '--quiet', '--wait-for-subscribers']
    command += list(options) + [bag_path]
    subprocess.run(command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                   check=True, timeout=timeout)


class MarkerCollector:
    """Every Marker (or ``message_class``) received on a topic, kept in arrival order."""

    def __init__(self, topic, message_class=Marker):
        """Subscribe to ``topic`` with an unbounded queue."""
        self._lock = threading.Lock()
        self._markers = []
        self.subscriber = rospy.Subscriber(topic, message_class, self._callback,
                                           queue_size=None, buff_size=1 << 26)

    def _callback(self, marker):
        with self._lock:
            self._markers.append(marker)

    def markers(self):
        """Return a copy of the list of markers received so far."""
        with self._lock:
            return list(self._markers)

    def clear(self):
        """Forget the markers received so far."""
        with self._lock:
            self._markers = []

    def connected(self):
        """Return whether some publisher is connected."""
        return self.subscriber.get_num_connections() > 0


# ------------------------------------------------------------ the tf chain scenario bag

CHAIN_START = 1000.0  # s, stamps and record times of the scenario bag


def chain_bag(path, duration=3.0, still=0.0, scan_frame='laser', tf_class=TFMessage,
              seed=5, record_offset=0.0):
    """Write a bag of a robot in a tf chain map -> odom -> base_link -> laser; return scans.

    map -> odom drifts on /tf at 10 Hz, odom -> base_link moves on /tf at 50 Hz,
    base_link -> laser is a latched /tf_static (mounted backwards, off-centre and raised).
    Scans come at 40 Hz with stamps between the tf ticks; tf runs 0.5 s past the last
    scan. For the first ``still`` seconds nothing moves (identical poses).

    Returns:
        The scans as written (read them back with read_scans for float32 values).
    """
    def moved(stamp):
        return max(0.0, stamp - CHAIN_START - still)

    tf_messages = []
    end = CHAIN_START + duration + 0.5
    for tick in range(int(round((end - CHAIN_START) / 0.02)) + 1):
        stamp = CHAIN_START + 0.02 * tick
        s = moved(stamp)
        base = make_transform(stamp, 'odom', 'base_link', 1.0 + 1.5 * math.sin(0.4 * s),
                              0.5 * s, 0.0, -0.4 + 0.6 * s)
        transforms = [base]
        if tick % 5 == 0:
            transforms.insert(0, make_transform(stamp, 'map', 'odom', 0.5 + 0.02 * s, -0.3,
                                                0.0, 0.2 + 0.01 * s))
        tf_messages.append(transforms)
    static = [make_transform(CHAIN_START, 'base_link', 'laser', 0.25, -0.05, 0.3, 3.0)]
    rng = np.random.default_rng(seed)
    scans = []
    stamp = CHAIN_START + 0.107
    while stamp <= CHAIN_START + duration:
        ranges = rng.uniform(0.2, 25.0, 1081)
        ranges[rng.integers(0, 11):: 11] = 0.0
        ranges[rng.integers(0, 37):: 37] = float('nan')
        ranges[rng.integers(0, 23):: 23] = 31.0
        scans.append(make_scan(stamp, scan_frame, ranges))
        stamp += 0.025
    write_bag(path, tf_messages, static, scans, tf_class=tf_class,
              record_offset=record_offset)
    return scans


def awkward_scans():
    """Return scans of every awkward kind, 0.05 s apart from t = 100 s."""
    rng = np.random.default_rng(11)
    fer_like = rng.uniform(0.0, 34.0, 1081)
    fer_like[::13] = 0.0
    fer_like[::41] = float('nan')
    fer_like[5::43] = float('inf')
    fer_like[7::47] = -float('inf')
    fer_like[9::53] = 30.0
    fer_like[11::59] = 0.04
    fer_like[3::61] = -2.0
    stage_like = rng.uniform(0.3, 8.0, 361)
    stage_like[::5] = 8.0  # Stage: no return is exactly range_max
    kinds = [
        dict(frame_id='laser', ranges=fer_like),
        dict(frame_id='laser', ranges=fer_like[::-1], angle_min=3 * math.pi / 4,
             angle_increment=-math.radians(0.25)),
        dict(frame_id='laser', ranges=fer_like, range_min=0.0),
        dict(frame_id='base_laser_link', ranges=stage_like, angle_min=-math.pi / 2,
             angle_increment=math.pi / 360, range_min=0.0, range_max=8.0),
        dict(frame_id='/laser', ranges=fer_like[:100]),  # shorter than angle_max says
        dict(frame_id='laser', ranges=[]),
        dict(frame_id='laser', ranges=fer_like[:50], angle_increment=float('nan')),
        dict(frame_id='laser', ranges=fer_like[:50], angle_min=float('inf')),
        dict(frame_id='laser', ranges=[float('nan')] * 20 + [float('inf')] * 20),
    ]
    scans = []
    for index, kind in enumerate(kinds):
        ranges = kind.pop('ranges')
        scan = make_scan(100.0 + 0.05 * index, ranges=ranges, **kind)
        if index == 4:
            scan.angle_max = scan.angle_min + 1080 * scan.angle_increment
        scans.append(scan)
    return scans


STARTUP_LINES = [
    'Starting the LaserScan to points node.',
    'fixed_frame_id: %s',
    'accumulate_points: %s',
    'accumulate_every_n: %d',
]


def startup_lines(fixed_frame_id='map', accumulate_points=False, accumulate_every_n=50):
    """Return the four lines the Task 4 node must print first, as the assignment words them."""
    return [STARTUP_LINES[0], STARTUP_LINES[1] % fixed_frame_id,
            STARTUP_LINES[2] % accumulate_points, STARTUP_LINES[3] % accumulate_every_n]


def accumulation_schedule(scans, every_n, first=0):
    """Return the indices of the scans the node processes: first, first + n, ... (Task 4 g))."""
    return list(range(first, len(scans), every_n))


def expected_accumulation(core, fixed_frame, scans, indices):
    """Return [(index, points)] of the scheduled scans whose pose differs from the previous
    processed one (the identical-pose rule of Task 4 g)), and the poses by index."""
    processed = []
    poses = {}
    previous = None
    for index in indices:
        points, pose = reference_fixed_points(core, fixed_frame, scans[index])
        poses[index] = pose
        if pose == previous:
            continue
        previous = pose
        processed.append((index, points))
    return processed, poses


class RawMarkerCollector:
    """Markers on a topic kept serialised (rospy.AnyMsg), with their stamps read from the
    bytes: a collector that does not compete for the CPU with a node publishing big maps."""

    def __init__(self, topic):
        """Subscribe to ``topic`` with an unbounded queue."""
        self._lock = threading.Lock()
        self._raw = []
        self.subscriber = rospy.Subscriber(topic, rospy.AnyMsg, self._callback,
                                           queue_size=None, buff_size=1 << 24)

    def _callback(self, message):
        with self._lock:
            self._raw.append(bytes(message._buff))

    def stamps(self):
        """Return the header stamps of the markers received so far."""
        with self._lock:
            raw = list(self._raw)
        # Header: uint32 seq, then the stamp as uint32 secs, uint32 nsecs.
        return [rospy.Time(*struct.unpack_from('<II', buff, 4)) for buff in raw]

    def last(self):
        """Return the last marker received, deserialised (None before any)."""
        with self._lock:
            if not self._raw:
                return None
            buff = self._raw[-1]
        return Marker().deserialize(buff)

    def connected(self):
        """Return whether some publisher is connected."""
        return self.subscriber.get_num_connections() > 0
