#!/usr/bin/env python3
"""Convert a CARMEN log with corrected poses (FLASER lines; gzip or plain) to a bag.

Usage: python3 tools/carmen_to_bag.py LOG OUT.bag [--max-range M] [--angle-min-deg A]
                                      [--angle-increment-deg D] [--topic /scan_front]

The bag has fer-bc-ground-floor.bag's structure (tf map -> base_link -> laser, LaserScan on
/scan_front in frame laser, no return = 0.0); see lab3_0036465831/standins/carmen.py.
Run it through the workspace: `bash tools/rosenv python3 tools/carmen_to_bag.py LOG OUT.bag`.
"""
import argparse
import sys

from lab3_0036465831.standins import carmen
from lab3_0036465831.cli import run_command
from lab3_0036465831.arguments import positive_number
from lab3_0036465831.errors import Lab3Error


def main(argv=None) -> int:
    """Parse the command line, convert, print a one-line summary."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('log', help='CARMEN log (.log or .log.gz)')
    parser.add_argument('output', help='bag to write')
    parser.add_argument('--max-range', type=positive_number, default=None,
                        help='the no-return reading (default: detected, the largest '
                             'reading when it is frequent)')
    parser.add_argument('--angle-min-deg', type=float, default=-90.0,
                        help='angle of the first beam in degrees (default -90)')
    parser.add_argument('--angle-increment-deg', type=positive_number, default=None,
                        help='beam spacing in degrees (default: 180 degrees over the beams)')
    parser.add_argument('--topic', default='/scan_front', help='LaserScan topic')
    args = parser.parse_args(argv)
    if not args.output.endswith('.bag'):
        print('carmen_to_bag.py: the output must be a .bag file, got %s' % args.output,
              file=sys.stderr)
        return 1
    try:
        summary = carmen.convert(args.log, args.output, args.max_range, args.angle_min_deg,
                                 args.angle_increment_deg, args.topic)
    except Lab3Error as err:
        print('carmen_to_bag.py: %s' % err, file=sys.stderr)
        return 1
    max_range = ('%g m' % summary['max_range'] if summary['max_range'] is not None
                 else 'none found')
    print('Wrote %d scans of %d beams (%d messages, %.1f s) to %s; max-range reading %s, '
          '%d no-return readings as 0.0; %d scans reordered, %d duplicates dropped'
          % (summary['scans'], summary['beams'], summary['messages'],
             summary['end'] - summary['start'], args.output, max_range, summary['no_return'],
             summary['reordered'], summary['dropped']))
    return 0


if __name__ == '__main__':
    sys.exit(run_command(main, 'carmen_to_bag.py'))
