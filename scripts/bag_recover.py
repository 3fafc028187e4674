#!/usr/bin/env python3
"""Recover a recording whose recorder was stopped before it closed the bag.

An ordinary script, not a ROS node::

    bag_recover.py NAME.bag.active [-o OUT.bag]

A ``rosbag record`` killed (``kill -9``, a crash, a power loss) leaves ``NAME.bag.active``
without an index, which rosbag refuses to read; ``rosbag reindex`` drops the chunk the
recorder had open, which for a short recording is all of it. This writes every complete
message of it, each under its recorded connection header (callerid, latching, message
definition), to an ordinary indexed bag, by default ``NAME.bag`` beside it, and says in one
line how many messages and seconds it kept and what of the file it left out. The input is
never changed or replaced.
"""
import argparse
import os
import sys

from lab3_0036465831.cli import interrupted_status, run_command
from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io import bag_recovery

PROG = 'bag_recover.py'
ACTIVE = '.active'


def choose_output(bag: str, output) -> str:
    """The bag to write: ``output``, else ``bag`` without ``.active`` (``NAME.bag.active``
    gives ``NAME.bag``), or ``NAME_recovered.bag`` for any other name; never ``bag`` itself.

    Raises:
        Lab3Error: the output would be the input, or the default output exists already.
    """
    if output is None:
        if bag.endswith(ACTIVE):
            output = bag[:-len(ACTIVE)]
        else:
            output = (bag[:-len('.bag')] if bag.endswith('.bag') else bag) + '_recovered.bag'
        if os.path.lexists(output):
            raise Lab3Error('%s exists already; name another output with -o OUT.bag (or move '
                            'it away)' % output)
    if os.path.exists(output) and os.path.samefile(bag, output):
        raise Lab3Error('the output %s is the input %s, which is never replaced; name another '
                        'with -o OUT.bag' % (output, bag))
    return output


def main(argv=None) -> int:
    """Run the script; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog=PROG, description='Recover the complete messages of a recording left without '
                               'an index (NAME.bag.active) into an ordinary bag.')
    parser.add_argument('bag', help='the recording left without an index (NAME.bag.active)')
    parser.add_argument('-o', '--output', default=None,
                        help='the bag to write (default: the input without .active, or '
                             'NAME_recovered.bag for a NAME.bag)')
    args = parser.parse_args(argv)
    try:
        bag_recovery.check_recoverable(args.bag)
        output = choose_output(args.bag, args.output)
        recovered = bag_recovery.recover(args.bag, output)
    except Lab3Error as err:
        print('%s: error: %s' % (PROG, err), file=sys.stderr)
        return 1
    except KeyboardInterrupt as err:  # Ctrl-C, or SIGTERM/SIGHUP through run_command
        print('%s: interrupted; nothing written' % PROG, file=sys.stderr)
        return interrupted_status(err)
    print('%s: wrote %s: %d messages on %d topic%s, %.2f s of recording; left out %s'
          % (PROG, output, recovered.messages, recovered.topics,
             '' if recovered.topics == 1 else 's',
             (recovered.last_ns - recovered.first_ns) / 1e9,
             recovered.left_out or 'nothing (every record in it is complete)'))
    return 0


if __name__ == '__main__':
    sys.exit(run_command(main, PROG))
