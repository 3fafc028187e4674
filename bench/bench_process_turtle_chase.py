"""Benchmark process_turtle_chase.py against a process_bag_example.py-style copy.

    bash tools/rosenv python3 bench/bench_process_turtle_chase.py [--hours 1] [--repeats 3]

Generates a chase recording of ``--hours`` (1 h: 225,000 chaser poses and as many target
poses) into a temporary directory (removed afterwards), then runs, each in its own process
and interleaved:

- the copy: ``for topic, msg, t in bag.read_messages(topics=[chaser, target]):
  out.write(topic, msg, t)``, process_bag_example.py's loop over the messages the script
  reads, writing every one of them to another bag;
- the script itself, as a user runs it (it writes one pose and one status per chaser pose,
  as many messages as the copy).

Prints the best wall time of each, their ratio, and the peak memory (max RSS) of each.
Targets: at most 1.5x the copy's time, and no more memory than the copy (both hold
rosbag's index entries of the bag read and of the bag written).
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

COPY = '''
import sys
import rosbag
with rosbag.Bag(sys.argv[2], 'w') as out_bag:
    for topic, msg, t in rosbag.Bag(sys.argv[1]).read_messages(topics=['/turtle1/pose', '%s']):
        out_bag.write(topic, msg, t)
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
    parser.add_argument('--repeats', type=int, default=3)
    args = parser.parse_args()
    work = tempfile.mkdtemp(prefix='bench_chase_')
    try:
        bag = generate(work, args.hours * 3600.0)
        copy_out = os.path.join(work, 'copy.bag')
        times = {'copy': [], 'script': []}
        rss = {'copy': 0.0, 'script': 0.0}
        for _ in range(args.repeats):
            for name, command in (('copy', [PYTHON, '-c', COPY, bag, copy_out]),
                                  ('script', [SCRIPT, bag, TARGET])):
                elapsed, peak = measure(command)
                times[name].append(elapsed)
                rss[name] = max(rss[name], peak)
        best = {name: min(values) for name, values in times.items()}
        print('\n%.3g h chase, best of %d (interleaved):' % (args.hours, args.repeats))
        for name in ('copy', 'script'):
            print('  %-7s %7.2f s   peak %6.0f MB' % (name, best[name], rss[name]))
        print('  time:   script / copy = %.2f  (target <= 1.5)' % (best['script'] / best['copy']))
        print('  memory: script / copy = %.2f  (target <= 1.0)' % (rss['script'] / rss['copy']))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
