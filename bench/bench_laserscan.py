"""Benchmark the laser nodes' per-scan processing and a whole-bag replay.

    bash tools/rosenv python3 bench/bench_laserscan.py [--bag data/fer-bc-ground-floor.bag]
        [--scans 400] [--rates 10,20,40,80,160] [--no-replay]

1. Per scan, on the same scans of the bag and the same tf2 transforms (looked up once
   beforehand, at each scan's stamp; the lookup is timed on its own), side by side:
   - node: what laserscan_to_points.py does after its lookup: the cached-table numpy
     projection with the beam rule, the planar transform, the Point list of the marker;
   - laser_geometry + tf2_sensor_msgs: LaserProjection.projectLaser, do_transform_cloud,
     then the Point list from the transformed cloud;
   - per point: the assignment's loop (angle += increment), one PointStamped per valid
     beam through tf2_geometry_msgs.do_transform_point, one Point each.
   The ratios to the node are printed, and the node's own split (numpy / Point list).
2. Whole-bag replay: a private master (ros_io.session), laserscan_to_points.py (per-scan mode, so
   every scan must give one marker) fed by ``rosbag play --clock -r R --hz 100R`` for each
   rate in turn, a fresh node per rate; a scan counts as delivered when a marker with its
   stamp arrives. Reports the highest rate that drops no scan, and the node's CPU time per
   scan there.
"""
import argparse
import math
import os
import signal
import subprocess
import sys
import time
import warnings

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io.msgs import header_stamp
from lab3_0036465831.ros_io.session import Session

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), '..'))
DEFAULT_BAG = os.path.join(REPO, 'data', 'fer-bc-ground-floor.bag')
NODE = os.path.join(REPO, 'scripts', 'laserscan_to_points.py')
SCAN_TOPIC = '/scan_front'


def _load(bag_path, count, skip_seconds):
    """Return ``count`` scans after ``skip_seconds`` and the map <- laser transform of each."""
    import rosbag
    import rospy
    import tf2_py
    core = tf2_py.BufferCore(rospy.Duration(3600.0))
    # Transforms read from a bag are rosbag's own classes; tf2 warns but reads them right.
    warnings.filterwarnings('ignore', message='(translation|rotation) should be of type')
    scans = []
    with rosbag.Bag(bag_path) as bag:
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
    transforms = [core.lookup_transform_core('map', scan.header.frame_id, scan.header.stamp)
                  for scan in scans]
    return core, scans, transforms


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


def bench_per_scan(bag_path, count, repeats):
    """Time the three ways of turning a scan into fixed-frame marker points; print a table."""
    import rospy
    import tf2_geometry_msgs
    import tf2_sensor_msgs
    from geometry_msgs.msg import Point, PointStamped
    from laser_geometry import LaserProjection
    from sensor_msgs import point_cloud2

    from lab3_0036465831.ros_io.markers import points_from_xy
    from lab3_0036465831.core.planar import pose_from_transform, transform_points
    from lab3_0036465831.core.scan_geometry import ScanProjector

    core, scans, transforms = _load(bag_path, count, 30.0)
    projector = ScanProjector()
    laser_projection = LaserProjection()

    def node_numpy(scan, transform):
        x, y = projector.project(scan.ranges, scan.angle_min, scan.angle_increment,
                                 scan.range_min, scan.range_max)
        return transform_points(x, y, pose_from_transform(transform.transform))

    def node(scan, transform):
        return points_from_xy(*node_numpy(scan, transform))

    def node_genpy_points(scan, transform):
        x, y = node_numpy(scan, transform)
        return [Point(px, py, 0.0) for px, py in zip(x.tolist(), y.tolist())]

    def laser_geometry_tf2(scan, transform):
        cloud = laser_projection.projectLaser(scan)
        cloud = tf2_sensor_msgs.do_transform_cloud(cloud, transform)
        return [Point(x, y, z) for x, y, z in
                point_cloud2.read_points(cloud, field_names=('x', 'y', 'z'))]

    def per_point(scan, transform):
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

    def lookup(scan, transform):
        return core.lookup_transform_core('map', scan.header.frame_id, scan.header.stamp)

    # The same points from all three (a benchmark of wrong code would mean nothing).
    for scan, transform in zip(scans[:5], transforms[:5]):
        reference = [(p.x, p.y) for p in per_point(scan, transform)]
        for other in (node, laser_geometry_tf2):
            got = [(p.x, p.y) for p in other(scan, transform)]
            assert len(got) == len(reference) and all(
                abs(a[0] - b[0]) < 1e-4 and abs(a[1] - b[1]) < 1e-4
                for a, b in zip(got, reference)), other.__name__
    valid = sum(len(node(scan, t)) for scan, t in zip(scans, transforms)) / len(scans)
    rospy.logdebug('bench: %d scans loaded', len(scans))
    rows = [
        ('node (numpy + fast Point list)', node),
        ('  of which numpy projection + transform', node_numpy),
        ('  node maths + genpy Point(x, y, z)', node_genpy_points),
        ('laser_geometry + tf2_sensor_msgs', laser_geometry_tf2),
        ('per point tf2_geometry_msgs loop', per_point),
        ('tf2 lookup at the scan stamp (both)', lookup),
    ]
    print('Per-scan cost on %d scans of %s (%d beams, %.0f valid points per scan), best of %d '
          'interleaved rounds, load average %.1f:'
          % (len(scans), os.path.basename(bag_path), len(scans[0].ranges), valid, repeats,
             os.getloadavg()[0]))
    times = _interleaved_best([function for _, function in rows], scans, transforms, repeats)
    for (label, _), seconds in zip(rows, times):
        print('  %-42s %8.3f ms/scan  %6.1fx the node'
              % (label, 1e3 * seconds, seconds / times[0]))
    print('  ratio laser_geometry + tf2_sensor_msgs / node: %.1f' % (times[3] / times[0]))
    print('  ratio per-point tf2_geometry_msgs / node:      %.1f' % (times[4] / times[0]))
    return len(scans)


# ------------------------------------------------------------------------ replay part

def _cpu_seconds(pid):
    """Return the user + system CPU seconds of a process (Linux /proc)."""
    with open('/proc/%d/stat' % pid) as stream:
        fields = stream.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


class _StampCounter:
    """Distinct header stamps of the markers on /points, read from the raw bytes.

    ``set.add`` and ``len`` of a set are single atomic steps in CPython, so the callback
    thread and the counting thread need no lock.
    """

    def __init__(self):
        import rospy
        self.stamps = set()
        self.subscriber = rospy.Subscriber('/points', rospy.AnyMsg, self._callback,
                                           queue_size=None, buff_size=1 << 24)

    def _callback(self, message):
        self.stamps.add(header_stamp(message._buff))

    def count(self):
        return len(self.stamps)


def _mappable_scan_count(bag_path):
    """Return (scans, scans with /tf after their stamp): tf2 cannot interpolate the others."""
    import rosbag
    with rosbag.Bag(bag_path) as bag:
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


def bench_replay(bag_path, rates):
    """Replay the whole bag at increasing rates; print drops per rate and the best rate."""
    # A private master (with /use_sim_time set), stopped with everything it started.
    with Session(display=False, sim_time=True) as session:
        import rospy
        env = session.env
        rospy.init_node('bench_laserscan', disable_signals=True)
        scans, total = _mappable_scan_count(bag_path)
        print('Whole-bag replay of %s (%d scans, %d before the last /tf), per-scan mode, one '
              'node per rate; load average %.1f:'
              % (os.path.basename(bag_path), scans, total, os.getloadavg()[0]))
        best = None
        for index, rate in enumerate(rates):
            result = _replay_once(bag_path, rate, total, env, 'bench_node_%d' % index)
            print('  -r %-6g %5.1f s wall, %5d/%d scans mapped, %d dropped, %d tf exceptions,'
                  ' node CPU %.2f ms/scan'
                  % (rate, result['wall'], result['mapped'], total, total - result['mapped'],
                     result['tf_errors'], 1e3 * result['cpu'] / total))
            if result['mapped'] != total:
                break
            best = rate
        if best is None:
            print('  no rate tried replayed the bag without drops')
        else:
            print('  highest rate without a dropped scan: -r %g' % best)


def _replay_once(bag_path, rate, total, env, name):
    import rosgraph
    counter = _StampCounter()
    log_path = os.path.join('/tmp', 'bench_laserscan_node_%d.log' % os.getpid())
    with open(log_path, 'w') as log:
        node = subprocess.Popen([NODE, 'scan:=%s' % SCAN_TOPIC, '__name:=%s' % name],
                                stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.DEVNULL,
                                env=env)
    try:
        def ready():
            _, subscribers, _ = rosgraph.Master('/bench').getSystemState()
            table = dict((topic, nodes) for topic, nodes in subscribers)
            return ('/' + name in table.get(SCAN_TOPIC, ())
                    and counter.subscriber.get_num_connections() > 0)
        if not _wait(ready, 30):
            raise RuntimeError('the node under test did not come up (rate %g)' % rate)
        cpu_before = _cpu_seconds(node.pid)
        started = time.monotonic()
        subprocess.run(['rosbag', 'play', '--clock', '--quiet', '--wait-for-subscribers',
                        '--rate=%g' % rate, '--hz=%g' % max(100.0, 100.0 * rate), bag_path],
                       stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, check=True,
                       env=env)
        wall = time.monotonic() - started
        _wait(lambda: counter.count() >= total, 5.0)
        cpu = _cpu_seconds(node.pid) - cpu_before
        with open(log_path) as log:
            tf_errors = sum(line.startswith('Tf exception:') for line in log)
        return {'wall': wall, 'mapped': counter.count(), 'tf_errors': tf_errors, 'cpu': cpu}
    finally:
        counter.subscriber.unregister()
        node.send_signal(signal.SIGINT)
        try:
            node.wait(20)
        except subprocess.TimeoutExpired:
            node.kill()
            node.wait()
        os.remove(log_path)


def main(argv=None):
    """Parse the command line and run the benchmarks."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--bag', default=DEFAULT_BAG, help='bag with /scan_front and tf')
    parser.add_argument('--scans', type=int, default=400, help='scans for the per-scan part')
    parser.add_argument('--repeats', type=int, default=6, help='timed runs (best is kept)')
    parser.add_argument('--rates', default='10,20,40,80,160',
                        help='comma-separated rosbag play rates to try, ascending')
    parser.add_argument('--no-replay', action='store_true', help='skip the replay part')
    args = parser.parse_args(argv)
    if not os.path.exists(args.bag):
        print('bench_laserscan.py: no such bag: %s (make data)' % args.bag, file=sys.stderr)
        return 1
    try:
        rates = [float(rate) for rate in args.rates.split(',') if rate.strip()]
    except ValueError:
        print('bench_laserscan.py: --rates must be numbers: %s' % args.rates, file=sys.stderr)
        return 1
    try:
        bench_per_scan(args.bag, args.scans, args.repeats)
        if not args.no_replay:
            bench_replay(args.bag, rates)
    except (Lab3Error, RuntimeError, OSError, subprocess.SubprocessError) as err:
        print('bench_laserscan.py: %s' % err, file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
