"""Benchmark laserscan_to_points.py: per-scan cost, map publishing, fast replays, a live map.

    bash tools/rosenv python3 bench/bench_laserscan.py [--bag data/fer-bc-ground-floor.bag]
        [--scans 400] [--repeats 5] [--rates 20,40,80] [--runs 3] [--map-points 1000000]
        [--live-seconds 25] [--live-hz 10] [--no-replay] [--no-live]

Everything compared is measured side by side in one run; the load average of the machine
is printed with each part (other work on the machine slows the replays down).

1. Per scan, on the same scans of the bag and the same tf2 transforms (looked up once
   beforehand, at each scan's stamp; the lookup is timed on its own), best of interleaved
   rounds:
   - numpy floor: the cached-table projection with the beam rule and the planar transform;
   - node: the floor, the points put into the ArrayMarker and the marker serialised as
     rospy's publish does (``rospy.msg.serialize_message`` into a BytesIO, ``getvalue``);
     target: at most 1.5x the floor;
   - node with ``~publish_cloud``: also the PointCloud2 built and serialised;
   - genpy Marker: the same bytes from a genpy Marker with a list of genpy Points;
   - laser_geometry + tf2_sensor_msgs, and the assignment's per-point tf2 loop.
   The node's bytes are checked to be genpy's, and its points the per-point loop's.
2. Map publishing: a map of ``--map-points`` points serialised as an ArrayMarker and as a
   PointCloud2, and 100k points as a genpy Marker, in ms per 100k points.
3. Whole-bag replays: a master on a free port, laserscan_to_points.py in per-scan mode
   (every scan must give one marker) fed by ``rosbag play --clock -r R --hz 100R`` (as
   fer.launch plays it), ``--runs`` times per rate, a fresh node per run; a scan counts as
   mapped when a marker with its stamp arrives. Target: at least 99.5 % at -r 40, every run.
4. A live map: ``--live-seconds`` of the bag (from 30 s in, when the robot moves) at the rate
   that makes the laser a ``--live-hz`` scanner, every scan accumulated
   (``_accumulate_every_n:=1``) to about a million points. Expected markers: every scan
   whose pose (tf2 at its stamp) differs from the previous processed one. Reports the
   markers that came, the delay of the last one after its scan, and the map size.
"""
import argparse
import math
import os
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
import warnings
from io import BytesIO

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), '..'))
DEFAULT_BAG = os.path.join(REPO, 'data', 'fer-bc-ground-floor.bag')
NODE = os.path.join(REPO, 'scripts', 'laserscan_to_points.py')
SCAN_TOPIC = '/scan_front'
FIXED_FRAME = 'map'
LIVE_START = 30.0  # s into the bag: the robot stands still for the first 25 s
LIVE_TAIL = 1.0  # s played after the live map's scans, so that the clock runs on
# Per-scan cost and map publishing targets of the node.
TARGET_FLOOR_RATIO = 1.5
TARGET_MAPPED_SHARE = 0.995
TARGET_RATE = 40.0
TARGET_LIVE_DELAY = 2.0


def _load(bag_path, count, skip_seconds):
    """Return ``count`` scans after ``skip_seconds`` and the map <- laser transform of each."""
    import rospy
    from lab3_0036465831.ros_io import bagio
    import tf2_py
    core = tf2_py.BufferCore(rospy.Duration(3600.0))
    # Transforms read from a bag are classes built from its definitions; tf2 warns but reads
    # them right.
    warnings.filterwarnings('ignore', message='(translation|rotation) should be of type')
    scans = []
    with bagio.open_bag(bag_path) as bag:
        start = bag.get_start_time() + skip_seconds
        for topic, message, _ in bag.read_messages(topics=['/tf', '/tf_static', SCAN_TOPIC]):
            if topic == SCAN_TOPIC:
                if message.header.stamp.to_sec() >= start and len(scans) < count:
                    scans.append(message)
                continue
            for transform in message.transforms:
                if topic == '/tf_static':
                    core.set_transform_static(transform, 'bench')
                else:
                    core.set_transform(transform, 'bench')
            if len(scans) >= count and message.transforms[0].header.stamp > scans[-1].header.stamp:
                break
    transforms = [core.lookup_transform_core(FIXED_FRAME, scan.header.frame_id,
                                             scan.header.stamp)
                  for scan in scans]
    return core, scans, transforms


def _as_the_node_receives(scan):
    """Return the scan as the node's subscription delivers it: numpy_msg(LaserScan)."""
    from rospy.numpy_msg import numpy_msg
    from sensor_msgs.msg import LaserScan
    buffer = BytesIO()
    scan.serialize(buffer)
    return numpy_msg(LaserScan)().deserialize(buffer.getvalue())


def _interleaved_best(functions, scans, transforms, repeats, chunk=50):
    """Return each function's seconds per scan: the best time of each chunk of scans over
    ``repeats`` rounds, the functions taking turns chunk by chunk (fair under a busy CPU)."""
    chunks = [(scans[i:i + chunk], transforms[i:i + chunk]) for i in range(0, len(scans), chunk)]
    best = [[math.inf] * len(chunks) for _ in functions]
    for _ in range(repeats):
        for chunk_index, (chunk_scans, chunk_transforms) in enumerate(chunks):
            for function_index, function in enumerate(functions):
                started = time.perf_counter()
                for scan, transform in zip(chunk_scans, chunk_transforms):
                    function(scan, transform)
                elapsed = time.perf_counter() - started
                if elapsed < best[function_index][chunk_index]:
                    best[function_index][chunk_index] = elapsed
    return [sum(row) / len(scans) for row in best]


def _best_of(function, repeats):
    """Return the best wall time of ``repeats`` calls of ``function``, after one untimed."""
    function()  # the allocator's first large blocks fault their pages in
    best = math.inf
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - started)
    return best


class _PublishBytes:
    """What rospy's Publisher.publish does before the socket: serialize_message, getvalue."""

    def __init__(self):
        self.buffer = BytesIO()
        self.seq = 0

    def __call__(self, message):
        from rospy.msg import serialize_message
        self.seq += 1
        serialize_message(self.buffer, self.seq, message)
        data = self.buffer.getvalue()
        self.buffer.seek(0)
        self.buffer.truncate(0)
        return data


def _genpy_marker_like(marker, points):
    """Return a genpy Marker with the fields of ``marker`` and the given Point list."""
    from visualization_msgs.msg import Marker
    reference = Marker()
    for name in Marker.__slots__:
        if name != 'points':
            setattr(reference, name, getattr(marker, name))
    reference.points = points
    return reference


def bench_per_scan(bag_path, count, repeats):
    """Time the ways of turning a scan into a published marker; print a table."""
    import tf2_geometry_msgs
    import tf2_sensor_msgs
    from geometry_msgs.msg import Point, PointStamped
    from laser_geometry import LaserProjection
    from sensor_msgs import point_cloud2

    from lab3_0036465831.ros_io.markers import make_points_marker, xy_from_points
    from lab3_0036465831.ros_io.point_cloud import XYZCloud
    from lab3_0036465831.core.planar import pose_from_transform, transform_points
    from lab3_0036465831.core.scan_geometry import ScanProjector

    core, plain_scans, transforms = _load(bag_path, count, 30.0)
    # Each function gets (the scan as the node receives it, the scan as genpy gives it):
    # the node subscribes with numpy ranges, the others take the default tuples.
    scans = [(_as_the_node_receives(scan), scan) for scan in plain_scans]
    projector = ScanProjector()
    laser_projection = LaserProjection()
    marker = make_points_marker(0.08, (0.0, 0.8, 0.3, 1.0))
    marker.header.frame_id = FIXED_FRAME
    cloud = XYZCloud()
    publish_node, publish_cloud, publish_genpy = _PublishBytes(), _PublishBytes(), _PublishBytes()

    def numpy_floor(scans, transform):
        scan = scans[0]
        x, y = projector.project(scan.ranges, scan.angle_min, scan.angle_increment,
                                 scan.range_min, scan.range_max)
        return transform_points(x, y, pose_from_transform(transform.transform))

    def node(scans, transform):
        x, y = numpy_floor(scans, transform)
        marker.header.stamp = scans[0].header.stamp
        marker.points.clear()
        marker.points.extend_xy(x, y)
        return publish_node(marker)

    def node_with_cloud(scans, transform):
        data = node(scans, transform)
        cloud.set_points(marker.header, marker.points.xyz)
        publish_cloud(cloud)
        return data

    def genpy_marker(scans, transform):
        x, y = numpy_floor(scans, transform)
        marker.header.stamp = scans[0].header.stamp
        points = [Point(px, py, 0.0) for px, py in zip(x.tolist(), y.tolist())]
        return publish_genpy(_genpy_marker_like(marker, points))

    def laser_geometry_tf2(scans, transform):
        cloud = laser_projection.projectLaser(scans[1])
        cloud = tf2_sensor_msgs.do_transform_cloud(cloud, transform)
        return [Point(x, y, z) for x, y, z in
                point_cloud2.read_points(cloud, field_names=('x', 'y', 'z'))]

    def per_point(scans, transform):
        scan = scans[1]
        points = []
        angle = scan.angle_min
        for value in scan.ranges:
            if math.isfinite(value) and value != 0.0 and scan.range_min <= value < scan.range_max:
                stamped = PointStamped()
                stamped.header = scan.header
                stamped.point.x = value * math.cos(angle)
                stamped.point.y = value * math.sin(angle)
                result = tf2_geometry_msgs.do_transform_point(stamped, transform).point
                points.append(Point(result.x, result.y, 0.0))
            angle += scan.angle_increment
        return points

    def lookup(scans, transform):
        header = scans[1].header
        return core.lookup_transform_core(FIXED_FRAME, header.frame_id, header.stamp)

    # The same points from all of them, the same bytes as genpy (a benchmark of wrong
    # code would mean nothing).
    for scan, transform in zip(scans[:5], transforms[:5]):
        reference = [(p.x, p.y) for p in per_point(scan, transform)]
        publish_genpy.seq = publish_node.seq
        node_bytes = node(scan, transform)
        assert node_bytes == genpy_marker(scan, transform), 'node bytes differ from genpy'
        for got in (xy_from_points(marker.points).tolist(),
                    [(p.x, p.y) for p in laser_geometry_tf2(scan, transform)]):
            assert len(got) == len(reference) and all(
                abs(a[0] - b[0]) < 1e-4 and abs(a[1] - b[1]) < 1e-4
                for a, b in zip(got, reference))
    valid = sum(len(numpy_floor(scan, t)[0]) for scan, t in zip(scans, transforms)) / len(scans)
    rows = [
        ('numpy floor: projection + transform', numpy_floor),
        ('node: floor + ArrayMarker + serialize', node),
        ('node with ~publish_cloud (+ PointCloud2)', node_with_cloud),
        ('floor + genpy Point list + genpy Marker', genpy_marker),
        ('laser_geometry + tf2_sensor_msgs', laser_geometry_tf2),
        ('per point tf2_geometry_msgs loop', per_point),
        ('tf2 lookup at the scan stamp (all)', lookup),
    ]
    print('Per-scan cost on %d scans of %s (%d beams, %.0f valid points per scan), best of %d '
          'interleaved rounds, load average %.1f:'
          % (len(scans), os.path.basename(bag_path), len(plain_scans[0].ranges), valid, repeats,
             os.getloadavg()[0]))
    times = _interleaved_best([function for _, function in rows], scans, transforms, repeats)
    for (label, _), seconds in zip(rows, times):
        print('  %-42s %8.4f ms/scan  %6.2fx the floor'
              % (label, 1e3 * seconds, seconds / times[0]))
    ratio = times[1] / times[0]
    print('  node / numpy floor: %.2f (target <= %.1f: %s); genpy Marker / node: %.1f; '
          'laser_geometry / node: %.1f; per point / node: %.1f'
          % (ratio, TARGET_FLOOR_RATIO, 'met' if ratio <= TARGET_FLOOR_RATIO else 'NOT met',
             times[3] / times[1], times[4] / times[1], times[5] / times[1]))
    return scans, transforms, numpy_floor


def bench_map_publish(scans, transforms, numpy_floor, map_points, repeats=7):
    """Time publishing an accumulated map: ArrayMarker, PointCloud2, genpy; ms per 100k."""
    from geometry_msgs.msg import Point

    from lab3_0036465831.ros_io.markers import make_points_marker
    from lab3_0036465831.ros_io.point_cloud import XYZCloud

    marker = make_points_marker(0.08, (0.0, 0.8, 0.3, 1.0))
    marker.header.frame_id = FIXED_FRAME
    index = 0
    append_seconds = 0.0
    while len(marker.points) < map_points:
        x, y = numpy_floor(scans[index % len(scans)], transforms[index % len(transforms)])
        take = min(len(x), map_points - len(marker.points))
        started = time.perf_counter()
        marker.points.extend_xy(x[:take], y[:take])
        append_seconds += time.perf_counter() - started
        index += 1
    publish = _PublishBytes()
    cloud = XYZCloud()

    def publish_cloud():
        cloud.set_points(marker.header, marker.points.xyz)
        publish(cloud)
    marker_seconds = _best_of(lambda: publish(marker), repeats)
    cloud_seconds = _best_of(publish_cloud, repeats)
    sample = min(100000, map_points)
    points = [Point(*row) for row in marker.points.xyz[:sample].tolist()]
    reference = _genpy_marker_like(marker, points)
    genpy_seconds = _best_of(lambda: publish(reference), repeats)
    assert _serialized(reference) == _serialized(_sample_marker(marker, sample))
    per = 100000.0
    print('Publishing an accumulated map (serialize as rospy does), load average %.1f:'
          % os.getloadavg()[0])
    print('  ArrayMarker of %7d points:  %7.1f ms, %6.2f ms per 100k points of map'
          % (len(marker.points), 1e3 * marker_seconds, 1e3 * marker_seconds * per / map_points))
    print('  XYZCloud of the same points:    %7.1f ms, %6.2f ms per 100k points (cast included)'
          % (1e3 * cloud_seconds, 1e3 * cloud_seconds * per / map_points))
    print('  genpy Marker of %7d points: %7.1f ms, %6.2f ms per 100k points, %.0fx the '
          'ArrayMarker' % (sample, 1e3 * genpy_seconds, 1e3 * genpy_seconds * per / sample,
                           (genpy_seconds / sample) / (marker_seconds / map_points)))
    print('  appending %d scans to the map: %.4f ms per scan (amortised growth)'
          % (index, 1e3 * append_seconds / index))


def _serialized(message):
    """Return the bytes of ``message`` as its serialize writes them."""
    buffer = BytesIO()
    message.serialize(buffer)
    return buffer.getvalue()


def _sample_marker(marker, count):
    """Return an ArrayMarker with the header and fields of ``marker`` and its first points."""
    from lab3_0036465831.ros_io.markers import ArrayMarker, PointArray
    sample = ArrayMarker()
    for name in ArrayMarker.__slots__:
        if name != 'points':
            setattr(sample, name, getattr(marker, name))
    sample.points = PointArray()
    sample.points.extend_xyz(marker.points.xyz[:count])
    return sample


# ------------------------------------------------------------------ ROS runs (parts 3, 4)

def _free_port():
    with socket.socket() as probe:
        probe.bind(('localhost', 0))
        return probe.getsockname()[1]


def _cpu_seconds(pid):
    """Return the user + system CPU seconds of a process (Linux /proc)."""
    with open('/proc/%d/stat' % pid) as stream:
        fields = stream.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def _stamp_of(raw):
    """Return (secs, nsecs) of a raw message that starts with a std_msgs/Header."""
    return struct.unpack_from('<II', raw, 4)


def _marker_point_count(raw):
    """Return the number of points of a raw visualization_msgs/Marker."""
    offset = 12
    for _ in range(2):  # header.frame_id, ns
        (length,) = struct.unpack_from('<I', raw, offset)
        offset += 4 + length
    (count,) = struct.unpack_from('<I', raw, offset + 117)  # after id ... frame_locked
    return count


class _Arrivals:
    """Wall arrival time of each distinct header stamp on a topic, read from the raw bytes."""

    def __init__(self, topic, sizes=None):
        import rospy
        self.lock = threading.Lock()
        self.arrived = {}
        self.sizes = {}
        self.size_of = sizes
        self.subscriber = rospy.Subscriber(topic, rospy.AnyMsg, self._callback,
                                           queue_size=None, buff_size=1 << 24)

    def _callback(self, message):
        now = time.monotonic()
        stamp = _stamp_of(message._buff)
        with self.lock:
            self.arrived.setdefault(stamp, now)
            if self.size_of is not None:
                self.sizes[stamp] = self.size_of(message._buff)

    def count(self):
        with self.lock:
            return len(self.arrived)

    def has(self, stamp):
        with self.lock:
            return stamp in self.arrived

    def snapshot(self):
        with self.lock:
            return dict(self.arrived), dict(self.sizes)


def _mappable_scan_count(bag_path):
    """Return (scans, scans with /tf after their stamp): tf2 cannot interpolate the others."""
    from lab3_0036465831.ros_io import bagio
    with bagio.open_bag(bag_path) as bag:
        last_tf = max(message.transforms[-1].header.stamp for _, message, _ in
                      bag.read_messages(topics=['/tf']))
        stamps = [message.header.stamp for _, message, _ in
                  bag.read_messages(topics=[SCAN_TOPIC])]
    return len(stamps), sum(stamp <= last_tf for stamp in stamps)


def _wait(condition, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not condition():
        time.sleep(0.05)
    return condition()


def _wait_settled(count, total, quiet=5.0, timeout=120.0):
    """Wait until ``count()`` reaches ``total`` or has not grown for ``quiet`` seconds."""
    deadline = time.monotonic() + timeout
    last, last_change = count(), time.monotonic()
    while last < total and time.monotonic() - last_change < quiet \
            and time.monotonic() < deadline:
        time.sleep(0.1)
        now = count()
        if now != last:
            last, last_change = now, time.monotonic()


class _Master:
    """A roscore on a free port, with /use_sim_time set and this process as a node in it."""

    def __enter__(self):
        port = _free_port()
        self.env = dict(os.environ, ROS_MASTER_URI='http://localhost:%d' % port)
        os.environ['ROS_MASTER_URI'] = self.env['ROS_MASTER_URI']
        self.process = subprocess.Popen(['roscore', '-p', str(port)], stdin=subprocess.DEVNULL,
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                        env=self.env)
        import rosgraph
        import rospy
        if not _wait(lambda: rosgraph.is_master_online(self.env['ROS_MASTER_URI']), 20):
            self.__exit__(None, None, None)
            raise RuntimeError('the master on port %d did not start' % port)
        rosgraph.Master('/bench').setParam('/use_sim_time', True)
        rospy.init_node('bench_laserscan', disable_signals=True)
        self.runs = 0
        return self

    def __exit__(self, *_):
        self.process.terminate()
        self.process.wait(20)

    def node(self, params=()):
        """Start laserscan_to_points.py; return (process, its name, its log path)."""
        self.runs += 1
        name = 'bench_node_%d' % self.runs
        log_path = os.path.join('/tmp', 'bench_laserscan_node_%d_%d.log'
                                % (os.getpid(), self.runs))
        with open(log_path, 'w') as log:
            process = subprocess.Popen([NODE, 'scan:=%s' % SCAN_TOPIC, '__name:=%s' % name]
                                       + list(params), stdin=subprocess.DEVNULL, stdout=log,
                                       stderr=subprocess.DEVNULL, env=self.env)
        return process, name, log_path

    def wait_ready(self, name, markers):
        """Wait until the node subscribes the scans and ``markers`` is connected to it."""
        import rosgraph

        def ready():
            _, subscribers, _ = rosgraph.Master('/bench').getSystemState()
            table = dict((topic, nodes) for topic, nodes in subscribers)
            return ('/' + name in table.get(SCAN_TOPIC, ())
                    and markers.subscriber.get_num_connections() > 0)
        if not _wait(ready, 30):
            raise RuntimeError('the node under test did not come up')

    def play(self, bag_path, rate, options=()):
        """Play the bag as fer.launch does (--hz scaled with the rate); return wall seconds."""
        started = time.monotonic()
        subprocess.run(['rosbag', 'play', '--clock', '--quiet', '--wait-for-subscribers',
                        '--rate=%g' % rate, '--hz=%g' % max(100.0, 100.0 * rate)]
                       + list(options) + [bag_path],
                       stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, check=True,
                       env=self.env)
        return time.monotonic() - started


def _stop(process, log_path):
    """Stop a node with SIGINT; return the number of 'Tf exception:' lines it printed."""
    process.send_signal(signal.SIGINT)
    try:
        process.wait(20)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
    with open(log_path) as log:
        tf_errors = sum(line.startswith('Tf exception:') for line in log)
    if os.environ.get('BENCH_KEEP_LOGS'):
        print('  (node log kept: %s)' % log_path)
    else:
        os.remove(log_path)
    return tf_errors


def bench_replay(master, bag_path, rates, runs):
    """Replay the whole bag ``runs`` times per rate; print the share of scans mapped."""
    scans, total = _mappable_scan_count(bag_path)
    print('Whole-bag replays of %s (%d scans, %d before the last /tf), per-scan mode, a fresh '
          'node per run:' % (os.path.basename(bag_path), scans, total))
    worst = {}
    for rate in rates:
        for run in range(runs):
            load = os.getloadavg()[0]
            result = _replay_once(master, bag_path, rate, total)
            share = result['mapped'] / total
            worst[rate] = min(worst.get(rate, 1.0), share)
            print('  -r %-4g run %d: %5.1f s wall, %5d/%d scans mapped (%6.2f %%), %d tf '
                  'exceptions, node CPU %.3f ms/scan, load average %.1f'
                  % (rate, run + 1, result['wall'], result['mapped'], total, 100.0 * share,
                     result['tf_errors'], 1e3 * result['cpu'] / total, load))
    for rate in rates:
        print('  -r %g: worst run %.2f %% mapped%s'
              % (rate, 100.0 * worst[rate],
                 ' (target >= %.1f %% every run: %s)'
                 % (100 * TARGET_MAPPED_SHARE,
                    'met' if worst[rate] >= TARGET_MAPPED_SHARE else 'NOT met')
                 if rate == TARGET_RATE else ''))


def _replay_once(master, bag_path, rate, total):
    markers = _Arrivals('/points')
    node, name, log_path = master.node()
    try:
        master.wait_ready(name, markers)
        cpu_before = _cpu_seconds(node.pid)
        wall = master.play(bag_path, rate)
        _wait_settled(markers.count, total)
        cpu = _cpu_seconds(node.pid) - cpu_before
        return {'wall': wall, 'mapped': markers.count(), 'cpu': cpu,
                'tf_errors': _stop(node, log_path)}
    finally:
        markers.subscriber.unregister()
        if node.poll() is None:
            _stop(node, log_path)


def _expected_map_stamps(bag_path, stamps, start, duration):
    """Return the scan stamps (secs, nsecs) the accumulating node processes, in order.

    With ``accumulate_every_n`` 1 every scan is processed unless its pose (tf2 at its
    stamp, from the transforms played: ``start`` s into the bag, for ``duration`` s) equals
    the previous processed scan's pose, or tf2 cannot give one. Only the scans of the
    first ``duration - LIVE_TAIL`` s count: after the player's last message the clock
    stops, and a lookup that waits for a later transform never returns.
    """
    import genpy
    from lab3_0036465831.ros_io import bagio
    import rospy
    import tf2_py
    from lab3_0036465831.core.planar import pose_from_transform, poses_equal
    core = tf2_py.BufferCore(rospy.Duration(3600.0))
    frames = {}
    with bagio.open_bag(bag_path) as bag:
        begin = rospy.Time.from_sec(bag.get_start_time() + start)
        for topic, message, _ in bag.read_messages(topics=['/tf_static']):
            for transform in message.transforms:
                core.set_transform_static(transform, 'bench')
        for topic, message, _ in bag.read_messages(topics=['/tf', SCAN_TOPIC], start_time=begin,
                                                   end_time=begin + rospy.Duration(duration)):
            if topic == SCAN_TOPIC:
                frames[(message.header.stamp.secs, message.header.stamp.nsecs)] = \
                    message.header.frame_id.lstrip('/')
                continue
            for transform in message.transforms:
                core.set_transform(transform, 'bench')
    last = begin + rospy.Duration(duration - LIVE_TAIL)
    expected, previous = [], None
    for stamp in sorted(stamp for stamp in stamps if genpy.Time(*stamp) <= last):
        try:
            transform = core.lookup_transform_core(FIXED_FRAME, frames.get(stamp, ''),
                                                   genpy.Time(*stamp))
        except tf2_py.TransformException:
            continue
        pose = pose_from_transform(transform.transform)
        if poses_equal(pose, previous):
            continue
        previous = pose
        expected.append(stamp)
    return expected


def bench_live_map(master, bag_path, seconds, scanner_hz):
    """A growing map of every scan at a live scanner's rate; print delays and map size."""
    from lab3_0036465831.ros_io import bagio
    with bagio.open_bag(bag_path) as bag:
        scan_hz = bag.get_message_count(SCAN_TOPIC) / (bag.get_end_time() - bag.get_start_time())
    rate = scanner_hz / scan_hz
    print('Live map: %g s of %s from %g s in at -r %.3g (a %g Hz scanner), every scan '
          'accumulated, load average %.1f:'
          % (seconds, os.path.basename(bag_path), LIVE_START, rate, scanner_hz,
             os.getloadavg()[0]))
    scans = _Arrivals(SCAN_TOPIC)
    markers = _Arrivals('/points', sizes=_marker_point_count)
    node, name, log_path = master.node(['_accumulate_points:=true', '_accumulate_every_n:=1'])
    try:
        master.wait_ready(name, markers)
        cpu_before = _cpu_seconds(node.pid)
        wall = master.play(bag_path, rate, ['--start=%g' % LIVE_START,
                                            '--duration=%g' % (seconds + LIVE_TAIL)])
        scan_times, _ = scans.snapshot()
        expected = _expected_map_stamps(bag_path, scan_times, LIVE_START, seconds + LIVE_TAIL)
        if not expected:
            raise RuntimeError('no scan of the live run can be mapped')
        _wait(lambda: markers.has(expected[-1]), 60.0)
        cpu = _cpu_seconds(node.pid) - cpu_before
        marker_times, sizes = markers.snapshot()
        tf_errors = _stop(node, log_path)
    finally:
        scans.subscriber.unregister()
        markers.subscriber.unregister()
        if node.poll() is None:
            _stop(node, log_path)
    came = [stamp for stamp in expected if stamp in marker_times]
    delays = [marker_times[stamp] - scan_times[stamp] for stamp in came]
    last = expected[-1]
    last_delay = marker_times[last] - scan_times[last] if last in marker_times else math.inf
    print('  %.1f s wall, %d scans received, %d to map (the last %g s of the bag only keep the '
          'clock going); markers for %d of them; %d tf exceptions; node CPU %.1f ms per scan'
          % (wall, len(scan_times), len(expected), LIVE_TAIL, len(came), tf_errors,
             1e3 * cpu / max(1, len(scan_times))))
    print('  map at the last scan: %d points; its marker came %.2f s after the scan '
          '(target <= %.1f s, every scan: %s); largest delay %.2f s, median %.2f s'
          % (sizes.get(last, 0), last_delay, TARGET_LIVE_DELAY,
             'met' if last_delay <= TARGET_LIVE_DELAY and len(came) == len(expected)
             else 'NOT met', max(delays) if delays else math.nan,
             sorted(delays)[len(delays) // 2] if delays else math.nan))


def main(argv=None):
    """Parse the command line and run the benchmarks."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--bag', default=DEFAULT_BAG, help='bag with /scan_front and tf')
    parser.add_argument('--scans', type=int, default=400, help='scans for the per-scan part')
    parser.add_argument('--repeats', type=int, default=5, help='timed rounds (best is kept)')
    parser.add_argument('--map-points', type=int, default=1000000,
                        help='points of the map whose publishing is timed')
    parser.add_argument('--rates', default='20,40,80',
                        help='comma-separated rosbag play rates of the replays')
    parser.add_argument('--runs', type=int, default=3, help='replays per rate')
    parser.add_argument('--live-seconds', type=float, default=25.0,
                        help='seconds of the bag mapped live (about 1000 points a scan)')
    parser.add_argument('--live-hz', type=float, default=10.0,
                        help='the scan rate of the live map run (Hz)')
    parser.add_argument('--no-replay', action='store_true', help='skip the replays')
    parser.add_argument('--no-live', action='store_true', help='skip the live map')
    args = parser.parse_args(argv)
    if not os.path.exists(args.bag):
        print('bench_laserscan.py: no such bag: %s (make data)' % args.bag, file=sys.stderr)
        return 1
    try:
        rates = [float(rate) for rate in args.rates.split(',') if rate.strip()]
    except ValueError:
        print('bench_laserscan.py: --rates must be numbers: %s' % args.rates, file=sys.stderr)
        return 1
    from lab3_0036465831.errors import Lab3Error
    try:
        scans, transforms, numpy_floor = bench_per_scan(args.bag, args.scans, args.repeats)
        bench_map_publish(scans, transforms, numpy_floor, args.map_points)
        if args.no_replay and args.no_live:
            return 0
        with _Master() as master:
            if not args.no_replay:
                bench_replay(master, args.bag, rates, args.runs)
            if not args.no_live:
                bench_live_map(master, args.bag, args.live_seconds, args.live_hz)
    except (Lab3Error, RuntimeError, OSError, subprocess.SubprocessError) as err:
        print('bench_laserscan.py: %s' % err, file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
