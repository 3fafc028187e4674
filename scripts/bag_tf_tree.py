#!/usr/bin/env python3
"""Draw the tf tree of a bag the way rqt_tf_tree shows it, without roscore or playback.

An ordinary script, not a ROS node::

    bag_tf_tree.py BAG [-o OUT.png]

Reads the bag's /tf and /tf_static (tf2_msgs/TFMessage, or tf1-era tf/tfMessage; frame ids
with a leading '/' name the same frames) and draws each frame as a box and each edge,
parent above child, with what rqt_tf_tree writes on it: the broadcaster (the publisher's
callerid recorded in the bag), the average rate, the buffer length and the most recent
transform, as tf2's buffer reports them once the bag has played to its end; static edges
say so. Several trees are drawn side by side. The picture is laid out by Graphviz's ``dot``
program (Debian package graphviz); the output's extension picks the format (.png, .svg,
.pdf, or .dot for the DOT text). The default output is ``<bag name>_tf_tree.png`` in the
current folder.
"""
import argparse
import os
import sys

from lab3_0036465831.cli import interrupted_status, run_command
from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.reporting import tf_tree_picture

PROG = 'bag_tf_tree.py'


def default_output(bag_path: str) -> str:
    """``<bag name without .bag>_tf_tree.png``, in the current folder."""
    name = os.path.basename(bag_path)
    return (name[:-len('.bag')] if name.endswith('.bag') else name) + '_tf_tree.png'


def main(argv=None) -> int:
    """Run the script; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog=PROG, description='Draw the tf tree of a bag (its /tf and /tf_static) as '
                               'rqt_tf_tree shows it.')
    parser.add_argument('bag', help='the bag (.bag)')
    parser.add_argument('-o', '--output', default=None,
                        help='the picture to write: .png, .svg, .pdf or .dot '
                             '(default: <bag name>_tf_tree.png here)')
    args = parser.parse_args(argv)
    output = args.output or default_output(args.bag)

    def warn(text: str) -> None:
        print('%s: warning: %s' % (PROG, text), file=sys.stderr)

    try:
        picture = tf_tree_picture.draw_bag(args.bag, output, warn)
    except Lab3Error as err:
        print('%s: error: %s' % (PROG, err), file=sys.stderr)
        return 1
    except KeyboardInterrupt as err:  # Ctrl-C, or SIGTERM/SIGHUP through run_command
        print('%s: interrupted; no picture written' % PROG, file=sys.stderr)
        return interrupted_status(err)
    print('%s: wrote %s: %d frames, %d edges, %d tree%s'
          % (PROG, output, len(picture.frames), len(picture.edges), len(picture.trees),
             '' if len(picture.trees) == 1 else 's'), file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(run_command(main, PROG))
