"""Benchmark bag_to_map.py against rosbag reading the same scans and tf (the floor).

    bash tools/rosenv python3 bench/bench_bag_to_map.py [--bag data/fer-bc-ground-floor.bag]

Each in its own process, interleaved, ``--repeats`` times:

- floor: ``for topic, msg, t in bag.read_messages(topics=[scan topic, /tf, /tf_static])``,
  plain rosbag (no code of this package) reading and deserializing every scan and
  transform;
- the script as a user runs it: ``bag_to_map.py BAG -o PREFIX`` with its defaults (every
  scan, 0.05 m), writing the PGM, YAML and PNG into a temporary directory.

Prints the best wall and CPU (user + system) time of each and their ratios, measured side by
side. Target: the script within 3x the floor (judged on CPU time, which other load on the
machine disturbs less than wall time); the exit status is 1 when it is missed.
"""
import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

from lab3_0036465831.arguments import whole_number
from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io import bagio
from lab3_0036465831.ros_io.scan_topics import scan_topics

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), '..'))
SCRIPT = os.path.join(REPO, 'scripts', 'bag_to_map.py')
PYTHON = '/usr/bin/python3'
TARGET_RATIO = 3.0

FLOOR = '''
import sys
import rosbag
with rosbag.Bag(sys.argv[1]) as bag:
    for topic, msg, t in bag.read_messages(topics=[sys.argv[2], '/tf', '/tf_static']):
        pass
'''


def measure(command):
    """Run a command; return (wall seconds, CPU seconds) of that process alone."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    result = subprocess.run(command, stdout=subprocess.DEVNULL)
    elapsed = time.perf_counter() - start
    if result.returncode != 0:
        raise SystemExit('failed (status %d): %s' % (result.returncode, ' '.join(command)))
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return elapsed, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def scan_topic(bag_path):
    """The bag's only LaserScan topic (what bag_to_map.py maps by default)."""
    try:
        with bagio.open_bag(bag_path) as bag:
            topics = scan_topics(bag)
    except Lab3Error as err:
        raise SystemExit('bench_bag_to_map.py: error: %s' % err) from None
    if len(topics) != 1:
        raise SystemExit('%s has %d LaserScan topics; the benchmark needs a bag with one'
                         % (bag_path, len(topics)))
    return topics[0]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--bag', default=os.path.join(REPO, 'data', 'fer-bc-ground-floor.bag'))
    parser.add_argument('--repeats', type=whole_number(1), default=3)
    args = parser.parse_args()
    if not os.path.exists(args.bag):
        print('%s is missing: run `make data` first' % args.bag, file=sys.stderr)
        return 1
    topic = scan_topic(args.bag)
    work = tempfile.mkdtemp(prefix='bench_grid_')
    try:
        commands = {
            'floor (rosbag reads scans + tf)': [PYTHON, '-c', FLOOR, args.bag, topic],
            'bag_to_map.py': [SCRIPT, args.bag, '-o', os.path.join(work, 'map')],
        }
        # One untimed run each: the bag in the page cache, the same for both.
        for command in commands.values():
            measure(command)
        times = {name: [] for name in commands}
        for _ in range(args.repeats):
            for name, command in commands.items():
                times[name].append(measure(command))
        print('%s (%.0f MB), %d runs each, best of:'
              % (os.path.basename(args.bag), os.path.getsize(args.bag) / 1e6, args.repeats))
        best = {}
        for name, runs in times.items():
            best[name] = (min(wall for wall, _ in runs), min(cpu for _, cpu in runs))
            print('  %-34s wall %6.2f s   cpu %6.2f s' % (name, *best[name]))
        floor, script = best['floor (rosbag reads scans + tf)'], best['bag_to_map.py']
        wall_ratio, cpu_ratio = script[0] / floor[0], script[1] / floor[1]
        print('bag_to_map.py / floor: wall %.2fx, cpu %.2fx (target: at most %.1fx)'
              % (wall_ratio, cpu_ratio, TARGET_RATIO))
        return 0 if cpu_ratio <= TARGET_RATIO else 1
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == '__main__':
    sys.exit(main())
