"""Benchmark process_turtle_chase.py against a plain rosbag read-and-write (the floor).

    bash tools/rosenv python3 bench/bench_process_turtle_chase.py [--hours 1] [--factor 10]

Generates a chase recording of ``--hours`` (1 h: 225,000 chaser poses) and one ``--factor``
times longer into a temporary directory (removed afterwards), then, each in its own process:

- floor: ``for topic, msg, t in bag.read_messages(topics=[chaser, target]): out.write(...)``,
  the plain read-and-write of process_bag_example.py over the same messages the script
  reads; also the same loop with raw=True (no deserialization) for reference;
- the script itself, run as a user runs it.

Prints the best wall time of each over ``--repeats`` interleaved runs, the ratios measured
side by side, and the peak memory (max RSS) of the script on the short and the long bag.
Target: at most 1.15x the floor, and memory that does not grow with the bag.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), '..'))
SCRIPT = os.path.join(REPO, 'scripts', 'process_turtle_chase.py')
GENERATOR = os.path.join(REPO, 'tools', 'make_chase_bags.py')
PYTHON = '/usr/bin/python3'
TARGET = '/turtle2/pose'

FLOOR = '''
import sys
import rosbag
raw = sys.argv[3] == 'raw'
with rosbag.Bag(sys.argv[1]) as in_bag, rosbag.Bag(sys.argv[2], 'w') as out_bag:
    for topic, msg, t in in_bag.read_messages(topics=['/turtle1/pose', '%s'], raw=raw):
        out_bag.write(topic, msg, t, raw=raw)
''' % TARGET


def measure(command):
    """Run a command; return (wall seconds, peak RSS in MB) of that process alone."""
    start = time.perf_counter()
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(process.pid, 0)
    elapsed = time.perf_counter() - start
    if not os.WIFEXITED(status) or os.WEXITSTATUS(status) != 0:
        raise SystemExit('failed (status %d): %s' % (status, ' '.join(command)))
    return elapsed, usage.ru_maxrss / 1024.0


def generate(directory, seconds):
    print('generating a %.3g h chase in %s ...' % (seconds / 3600.0, directory), flush=True)
    start = time.perf_counter()
    path = subprocess.run([PYTHON, GENERATOR, '--kind', 'second_turtle', '--seed', '11',
                           '--duration', str(seconds), '--out-dir', directory],
                          stdout=subprocess.PIPE, check=True,
                          universal_newlines=True).stdout.strip()
    print('  %s: %.0f MB in %.1f s' % (os.path.basename(path), os.path.getsize(path) / 1e6,
                                       time.perf_counter() - start), flush=True)
    return path


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--hours', type=float, default=1.0)
    parser.add_argument('--factor', type=float, default=10.0,
                        help='length of the memory-test bag, in units of --hours')
    parser.add_argument('--repeats', type=int, default=3)
    args = parser.parse_args()
    work = tempfile.mkdtemp(prefix='bench_chase_')
    try:
        bag = generate(os.path.join(work, 'short'), args.hours * 3600.0)
        floor_out = os.path.join(work, 'floor.bag')
        times = {'floor': [], 'floor raw': [], 'script': []}
        rss = {}
        for _ in range(args.repeats):
            for name, command in (
                    ('floor', [PYTHON, '-c', FLOOR, bag, floor_out, 'plain']),
                    ('floor raw', [PYTHON, '-c', FLOOR, bag, floor_out, 'raw']),
                    ('script', [SCRIPT, bag, TARGET])):
                elapsed, peak = measure(command)
                times[name].append(elapsed)
                rss[name] = max(rss.get(name, 0.0), peak)
        best = {name: min(values) for name, values in times.items()}
        print('\n%.3g h chase, best of %d (interleaved):' % (args.hours, args.repeats))
        for name in ('floor', 'floor raw', 'script'):
            print('  %-10s %7.2f s   peak %6.0f MB' % (name, best[name], rss[name]))
        print('  ratio script / floor     = %.2f  (target <= 1.15)' % (best['script']
                                                                       / best['floor']))
        print('  ratio script / raw floor = %.2f' % (best['script'] / best['floor raw']))
        shutil.rmtree(os.path.join(work, 'short'))
        os.remove(floor_out)

        long_bag = generate(os.path.join(work, 'long'), args.hours * args.factor * 3600.0)
        elapsed, long_peak = measure([SCRIPT, long_bag, TARGET])
        print('\nmemory: script peak %.0f MB on %.1f h, %.0f MB on %.1f h (%.1fx longer, '
              '%.2fx the memory; %.1f s)' % (rss['script'], args.hours, long_peak,
                                             args.hours * args.factor, args.factor,
                                             long_peak / rss['script'], elapsed))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
