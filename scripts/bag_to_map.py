#!/usr/bin/env python3
"""An occupancy grid map straight from a bag, with the poses its tf gives (no replay).

An ordinary script, not a ROS node (no roscore needed)::

    bag_to_map.py BAG -o PREFIX [--scan-topic TOPIC] [--fixed-frame FRAME]
                  [--resolution M] [--every-n N] [--clear-range M]

Reads the bag's tf (/tf, /tf_static) into a tf2 buffer, places each scan at its own stamp
and writes PREFIX.pgm and PREFIX.yaml as map_server's map_saver writes them, and PREFIX.png,
the map with the laser's trajectory drawn on it. Defaults: the bag's only LaserScan topic,
the root of the laser's tf tree as the fixed frame, 0.05 m cells, every scan.
"""
import argparse
import os
import sys

from lab3_0036465831.cli import interrupted_status, run_command
from lab3_0036465831.arguments import positive_number, whole_number
from lab3_0036465831.core.occupancy_grid import DEFAULT_CLEAR_RANGE
from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.reporting import grid_files
from lab3_0036465831.reporting.progress import ProgressBar
from lab3_0036465831.ros_io.bag_map import map_from_bag

PROG = 'bag_to_map.py'


def main(argv=None) -> int:
    """Run the script; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog=PROG, description='Build an occupancy grid map (map_server PGM + YAML, and a '
                               'PNG with the trajectory) from the scans and tf of a bag.')
    parser.add_argument('bag', help='the recording (.bag)')
    parser.add_argument('-o', '--output', required=True, metavar='PREFIX',
                        help='write PREFIX.pgm, PREFIX.yaml and PREFIX.png')
    parser.add_argument('--scan-topic', metavar='TOPIC',
                        help='the LaserScan topic (default: the bag\'s only one)')
    parser.add_argument('--fixed-frame', metavar='FRAME',
                        help='the map\'s frame (default: the root of the laser\'s tf tree)')
    parser.add_argument('--resolution', type=positive_number, default=0.05, metavar='M',
                        help='cell size in metres (default 0.05)')
    parser.add_argument('--every-n', type=whole_number(1), default=1, metavar='N',
                        help='use every N-th scan (default 1: every scan)')
    parser.add_argument('--clear-range', type=positive_number, default=DEFAULT_CLEAR_RANGE,
                        metavar='M', help='how far a beam without a return clears free '
                                          'space (default %g m)' % DEFAULT_CLEAR_RANGE)
    args = parser.parse_args(argv)

    progress = ProgressBar(sys.stderr, 'mapping')
    try:
        grid_files.output_paths(args.output)
        result = map_from_bag(args.bag, args.scan_topic, args.fixed_frame, args.resolution,
                              args.every_n, args.clear_range, progress)
        paths = grid_files.write_map_files(args.output, result.values, result.info,
                                           result.trajectory)
    except Lab3Error as err:
        progress.close()
        print('%s: error: %s' % (PROG, err), file=sys.stderr)
        return 1
    except KeyboardInterrupt as err:
        progress.close()
        print('%s: interrupted; nothing written' % PROG, file=sys.stderr)
        return interrupted_status(err)
    except MemoryError:
        progress.close()
        print('%s: error: out of memory (try a coarser --resolution)' % PROG, file=sys.stderr)
        return 1
    progress.close()
    try:
        for line in grid_files.summary_lines(result, list(paths.values())):
            print(line, flush=True)
    except BrokenPipeError:
        # The reader of the summary went away (e.g. `| head -1`); the files are written.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return 0


if __name__ == '__main__':
    sys.exit(run_command(main, PROG))
