"""Make Lab 2 style turtlesim chase recordings (the stand-ins for the Lab 2 bags).

    python3 tools/make_chase_bags.py --kind second_turtle --seed 1 --duration 60 --out-dir data
    python3 tools/make_chase_bags.py --kind mouse --seed 2 --print-name

Writes ``<out-dir>/chase_<kind>_<YYYY-MM-DD-HH-MM-SS>.bag`` (named as ``rosbag record -o``
names them, the time derived from the seed) and prints its path. Run in the sourced
workspace (``bash tools/rosenv python3 tools/make_chase_bags.py ...``).
"""
import argparse
import os
import sys
from typing import Optional

import genpy
import rosbag

from lab3_0036465831.ros_io import bagwrite
from lab3_0036465831.ros_io.msgs import connection_header
from lab3_0036465831.standins import chase_recording
from lab3_0036465831.cli import run_command
from lab3_0036465831.arguments import positive_number
from lab3_0036465831.errors import Lab3Error


def write_chase_bag(path: str, kind: str, seed: int, duration: float,
                    target_type: Optional[str] = None,
                    compression: str = rosbag.Compression.NONE) -> int:
    """Simulate a chase session into the bag ``path``; return the number of messages."""
    count = 0
    with bagwrite.atomic_bag_writer(path, compression) as bag:
        headers = {}
        for record in chase_recording.simulate_chase(kind, seed, duration, target_type):
            header = headers.get(record.topic)
            if header is None:
                header = headers[record.topic] = connection_header(
                    record.topic, record.pytype, _publisher(record.topic, kind))
            seconds, nanoseconds = divmod(record.time_ns, 1000000000)
            bag.write(record.topic, (record.datatype, record.data, record.md5sum, record.pytype),
                      genpy.Time(seconds, nanoseconds), raw=True, connection_header=header)
            count += 1
    return count


def _publisher(topic: str, kind: str) -> str:
    if topic.endswith('/pose') and topic.startswith('/turtle'):
        return '/turtlesim'
    if topic == '/turtle1/cmd_vel':
        return '/turtle_chaser'
    if topic == '/turtle2/cmd_vel':
        return '/teleop_twist_keyboard'
    if topic == chase_recording.TARGET_TOPICS['mouse']:
        return '/mouse_pointer'
    return '/rosout_publisher'


def main(argv=None) -> int:
    """Run the tool; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--kind', choices=chase_recording.SESSION_KINDS, required=True)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--duration', type=positive_number, default=60.0,
                        help='seconds (default 60)')
    parser.add_argument('--out-dir', default='data')
    parser.add_argument('--target-type', choices=chase_recording.TARGET_TYPES,
                        help='message type of the mouse target (default turtlesim/Pose)')
    parser.add_argument('--compression', choices=('none', 'bz2', 'lz4'), default='none')
    parser.add_argument('--print-name', action='store_true',
                        help='only print the path the bag would get')
    args = parser.parse_args(argv)
    path = os.path.join(args.out_dir, chase_recording.bag_name(args.kind, args.seed))
    if not args.print_name:
        try:
            os.makedirs(args.out_dir, exist_ok=True)
            write_chase_bag(path, args.kind, args.seed, args.duration, args.target_type,
                            args.compression)
        except (Lab3Error, ValueError, OSError) as err:
            print('make_chase_bags.py: error: %s' % err, file=sys.stderr)
            return 1
    print(path)
    return 0


if __name__ == '__main__':
    sys.exit(run_command(main, 'make_chase_bags.py'))
