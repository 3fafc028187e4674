#!/usr/bin/env python3
"""Generate the stand-in fer-bc-ground-floor.bag and its ground truth.

Usage: python3 tools/make_fer_bag.py [--output data/fer-bc-ground-floor.bag] [--seed 3]

Writes, beside the bag:
  <stem>.walls.json  the floor plan's segments and kinds (load with floorplan.load_floorplan)
  <stem>.png         the floor plan drawn north up (resolution and origin in the JSON)
Run it through the workspace: `bash tools/rosenv python3 tools/make_fer_bag.py`.
"""
import argparse
import os
import sys

from lab3_0036465831.standins.fer import mission
from lab3_0036465831.cli import run_command
from lab3_0036465831.arguments import whole_number
from lab3_0036465831.errors import Lab3Error

DEFAULT_OUTPUT = os.path.join('data', 'fer-bc-ground-floor.bag')


def main(argv=None) -> int:
    """Parse the command line, generate, report on stderr."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--output', default=DEFAULT_OUTPUT, help='bag to write')
    parser.add_argument('--seed', type=whole_number(0), default=3,
                        help='random seed (noise, jitter; numpy takes 0 or more)')
    args = parser.parse_args(argv)
    try:
        summary = mission.generate(args.output, args.seed)
    except Lab3Error as err:
        print('make_fer_bag.py: %s' % err, file=sys.stderr)
        return 1
    print('make_fer_bag.py: wrote %s: %d messages, %d scans, %.1f s of mission '
          '(ray casting %.1f s, bag writing %.1f s)'
          % (args.output, summary['messages'], summary['scans'], summary['duration'],
             summary['raycast_s'], summary['write_s']), file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(run_command(main, 'make_fer_bag.py'))
