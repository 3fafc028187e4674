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
import time

from lab3_0036465831.ros_io import bagio
from lab3_0036465831.standins.fer import mission
from lab3_0036465831.standins.fer import floorplan
from lab3_0036465831.errors import Lab3Error

DEFAULT_OUTPUT = os.path.join('data', 'fer-bc-ground-floor.bag')


def generate(output: str, seed: int) -> dict:
    """Write the bag, the floor plan JSON and its image; return a summary."""
    directory = os.path.dirname(os.path.abspath(output))
    if not os.path.isdir(directory):  # before a minute of work, not after it
        raise Lab3Error('output directory does not exist: %s' % directory)
    plan = floorplan.ground_floor()
    trajectory = mission.mission()
    started = time.monotonic()
    data = mission.simulate(plan, trajectory, seed=seed)
    simulated = time.monotonic()
    with bagio.atomic_bag_writer(output) as bag:
        count = mission.write_bag(bag, data)
    written = time.monotonic()
    image, info = floorplan.render(plan)
    image_file = floorplan.image_path(output)
    info['file'] = os.path.basename(image_file)
    image.save(image_file + '.tmp.png')
    os.replace(image_file + '.tmp.png', image_file)
    floorplan.save_floorplan(plan, floorplan.floorplan_path(output), image=info)
    return {'messages': count, 'scans': data.scan_times.size,
            'duration': trajectory.duration, 'raycast_s': simulated - started,
            'write_s': written - simulated}


def _seed(text: str) -> int:
    """Parse a random seed: numpy's generators take non-negative integers only."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError('not an integer: %r' % text) from None
    if value < 0:
        raise argparse.ArgumentTypeError('must be 0 or more, got %d' % value)
    return value


def main(argv=None) -> int:
    """Parse the command line, generate, report on stderr."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--output', default=DEFAULT_OUTPUT, help='bag to write')
    parser.add_argument('--seed', type=_seed, default=3, help='random seed (noise, jitter)')
    args = parser.parse_args(argv)
    try:
        summary = generate(args.output, args.seed)
    except Lab3Error as err:
        print('make_fer_bag.py: %s' % err, file=sys.stderr)
        return 1
    print('make_fer_bag.py: wrote %s: %d messages, %d scans, %.1f s of mission '
          '(ray casting %.1f s, bag writing %.1f s)'
          % (args.output, summary['messages'], summary['scans'], summary['duration'],
             summary['raycast_s'], summary['write_s']), file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
