"""Benchmark laserscan_to_points.py: per-scan cost, map publishing, fast replays, a live map.

    bash tools/rosenv python3 bench/bench_laserscan.py [--bag data/fer-bc-ground-floor.bag]
        [--scans 400] [--repeats 5] [--rates 20,40,80] [--runs 3] [--map-points 1000000]
        [--live-seconds 25] [--live-hz 10] [--no-replay] [--no-live]

Parts 1 and 2 are in laserscan_costs.py, parts 3 and 4 in laserscan_replays.py (under a
private master, the package's ros_io.session.Session; BENCH_KEEP_LOGS=DIR keeps the
nodes' logs there).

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
import os
import subprocess
import sys

from laserscan_costs import bench_map_publish, bench_per_scan
from laserscan_replays import Master, bench_live_map, bench_replay

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), '..'))
DEFAULT_BAG = os.path.join(REPO, 'data', 'fer-bc-ground-floor.bag')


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
        with Master() as master:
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
