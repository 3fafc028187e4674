"""Parts 3 and 4 of the laser benchmark (bench_laserscan.py): fast replays, a live map.

Both run laserscan_to_points.py, rosbag play and this process as a node under a private
master (the package's ros_io.session.Session: roscore on a free port, /use_sim_time set,
each process's output in a log of the session, stopped by its own id).
"""
import math
import os
import struct
import threading
import time

from lab3_0036465831.ros_io.msgs import header_stamp
from lab3_0036465831.ros_io.session import Session, wait_for

from laserscan_costs import FIXED_FRAME, SCAN_TOPIC

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), '..'))
NODE = os.path.join(REPO, 'scripts', 'laserscan_to_points.py')
LIVE_START = 30.0  # s into the bag: the robot stands still for the first 25 s
LIVE_TAIL = 1.0  # s played after the live map's scans, so that the clock runs on
TARGET_MAPPED_SHARE = 0.995
TARGET_RATE = 40.0
TARGET_LIVE_DELAY = 2.0


def _cpu_seconds(pid):
    """Return the user + system CPU seconds of a process (Linux /proc)."""
    with open('/proc/%d/stat' % pid) as stream:
        fields = stream.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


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
        stamp = header_stamp(message._buff)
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


class Master:
    """The benchmark's private master (a Session without a display), this process a node in it.

    The nodes' logs are removed after the run, unless BENCH_KEEP_LOGS names a folder for them.
    """

    def __init__(self):
        self.session = Session(display=False, sim_time=True,
                               log_dir=os.environ.get('BENCH_KEEP_LOGS') or None)
        self.runs = 0

    def __enter__(self):
        self.session.__enter__()
        try:
            import rospy
            rospy.init_node('bench_laserscan', disable_signals=True)
        except BaseException as err:
            self.session.__exit__(type(err), err, err.__traceback__)
            raise
        return self

    def __exit__(self, *exc):
        self.session.__exit__(*exc)
        if not self.session.own_log_dir:
            print('  (the nodes\' logs are in %s)' % self.session.log_dir)

    def node(self, params=()):
        """Start laserscan_to_points.py in the session; return (process, its node name)."""
        self.runs += 1
        name = 'bench_node_%d' % self.runs
        process = self.session.start(name, [NODE, 'scan:=%s' % SCAN_TOPIC, '__name:=%s' % name]
                                     + list(params))
        return process, name

    def stop(self, process):
        """Stop a node (SIGINT first); return the number of 'Tf exception:' lines it printed."""
        self.session.stop(process, timeout=20)
        log_path = os.path.join(self.session.log_dir, process.lab3_name + '.log')
        with open(log_path, errors='replace') as log:
            return sum(line.startswith('Tf exception:') for line in log)

    def wait_ready(self, name, markers):
        """Wait until the node subscribes the scans and ``markers`` is connected to it."""
        import rosgraph

        def ready():
            _, subscribers, _ = rosgraph.Master('/bench').getSystemState()
            table = dict((topic, nodes) for topic, nodes in subscribers)
            return ('/' + name in table.get(SCAN_TOPIC, ())
                    and markers.subscriber.get_num_connections() > 0)
        wait_for(ready, 30, 'the node under test to come up')

    def play(self, bag_path, rate, options=()):
        """Play the bag as fer.launch does (--hz scaled with the rate); return wall seconds."""
        started = time.monotonic()
        self.session.run(['rosbag', 'play', '--clock', '--quiet', '--wait-for-subscribers',
                          '--rate=%g' % rate, '--hz=%g' % max(100.0, 100.0 * rate)]
                         + list(options) + [bag_path], timeout=3600)
        return time.monotonic() - started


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
    node, name = master.node()
    try:
        master.wait_ready(name, markers)
        cpu_before = _cpu_seconds(node.pid)
        wall = master.play(bag_path, rate)
        _wait_settled(markers.count, total)
        cpu = _cpu_seconds(node.pid) - cpu_before
        return {'wall': wall, 'mapped': markers.count(), 'cpu': cpu,
                'tf_errors': master.stop(node)}
    finally:
        markers.subscriber.unregister()
        if node.poll() is None:
            master.stop(node)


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
    node, name = master.node(['_accumulate_points:=true', '_accumulate_every_n:=1'])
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
        tf_errors = master.stop(node)
    finally:
        scans.subscriber.unregister()
        markers.subscriber.unregister()
        if node.poll() is None:
            master.stop(node)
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
