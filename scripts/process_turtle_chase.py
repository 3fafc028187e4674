#!/usr/bin/env python3
"""Task 1: chaser turtle statistics from a turtlesim chase bag, and a processed bag.

An ordinary script, not a ROS node::

    process_turtle_chase.py BAG TARGET_POSE_TOPIC [--plot OUT.png]

It loops through the bag as process_bag_example.py does, with rosbag's ``Bag`` and
``read_messages``, follows the chaser (turtle1) pose by pose and prints its covered
distance, average velocity and chase session duration. It writes
``<BAG without .bag>_processed.bag`` beside BAG: each chaser pose on /chaser/pose and,
for each, a ChaserStatus on /chaser/status, both at the pose's record time.
"""
import argparse
import sys

import rosbag

from lab3_0036465831.cli import interrupted_status, run_command
from lab3_0036465831.core import chase
from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.msg import ChaserStatus
from lab3_0036465831.output_file import atomic_output
from lab3_0036465831.reporting import chase_plot
from lab3_0036465831.ros_io import bagio

CHASER_POSE_TOPIC = '/turtle1/pose'
OUTPUT_POSE_TOPIC = '/chaser/pose'
OUTPUT_STATUS_TOPIC = '/chaser/status'


def process_turtle_chase(bag_path: str, target_topic: str, tracker: chase.ChaseTracker,
                         warn) -> tuple:
    """Follow the chase through the bag with ``tracker``; write the processed bag.

    Returns:
        (the number of messages written, the processed bag's path).

    Raises:
        Lab3Error: bad input; no processed bag is left behind then.
    """
    output_path = chase.processed_bag_path(bag_path)
    chaser_position = chase.PoseReader(bag_path, CHASER_POSE_TOPIC, one_type=True)
    target_position = chase.PoseReader(bag_path, target_topic)
    written = 0
    # A bag rosbag cannot read is one Lab3Error; the processed bag is written under a
    # temporary name and renamed only when complete.
    with bagio.reading_errors(bag_path), atomic_output(output_path) as tmp_path:
        with rosbag.Bag(bag_path) as in_bag, rosbag.Bag(tmp_path, 'w') as out_bag:
            chaser_topics = bagio.topic_names(in_bag, CHASER_POSE_TOPIC)
            if in_bag.get_message_count(chaser_topics) == 0:
                raise Lab3Error('%s has no %s messages (the chaser turtle pose); topics in it: '
                                '%s' % (bag_path, CHASER_POSE_TOPIC, bagio.topics_text(in_bag)))
            target_topics = bagio.topic_names(in_bag, target_topic)
            if in_bag.get_message_count(target_topics) == 0:
                warn('topic %s is not in %s, so every distance_to_target is -1; topics in it: '
                     '%s' % (target_topic, bag_path, bagio.topics_text(in_bag)))
            for topic, message, t in in_bag.read_messages(topics=chaser_topics + target_topics):
                if topic in chaser_topics:
                    x, y = chaser_position(message)
                    travelled, to_target = tracker.add_chaser(x, y, t.to_nsec())
                    status = ChaserStatus()
                    status.distance_travelled = travelled
                    status.distance_to_target = to_target
                    # Task 1 v): the status carries the pose's own record time.
                    out_bag.write(OUTPUT_POSE_TOPIC, message, t)
                    out_bag.write(OUTPUT_STATUS_TOPIC, status, t)
                    written += 2
                # When the target topic is the chaser's own, each pose is also the target
                # of the poses after it.
                if topic in target_topics:
                    tracker.add_target(*target_position(message))
    return written, output_path


def main(argv=None) -> int:
    """Run the script; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog='process_turtle_chase.py',
        description='Chaser turtle (turtle1) statistics of a chase bag; writes '
                    '<bag>_processed.bag with /chaser/pose and /chaser/status.')
    parser.add_argument('bag', help='the chase recording (.bag)')
    parser.add_argument('target_topic', help='the chase target pose topic, e.g. /turtle2/pose')
    parser.add_argument('--plot', metavar='OUT.png', default=None,
                        help='also draw the chase: both paths, the distance to the target '
                             'and the speed (.png, .svg or .pdf)')
    args = parser.parse_args(argv)

    # Warnings are about the results: shown with them, or not at all when an error is the
    # one line the run ends with.
    warnings = []
    try:
        if args.plot:
            chase_plot.plot_format(args.plot)  # a bad name fails before the bag is read
            tracker = chase_plot.ChaseRecorder()
        else:
            tracker = chase.ChaseTracker()
        written, output_path = process_turtle_chase(args.bag, args.target_topic, tracker,
                                                    warnings.append)
        if args.plot:
            chase_plot.write_chase_plot(tracker, args.plot, args.bag, args.target_topic)
    except Lab3Error as err:
        print('process_turtle_chase.py: error: %s' % err, file=sys.stderr)
        return 1
    except KeyboardInterrupt as err:  # Ctrl-C, or SIGTERM/SIGHUP through run_command
        print('process_turtle_chase.py: interrupted; no output bag written', file=sys.stderr)
        return interrupted_status(err)
    for text in warnings + tracker.warnings():
        print('process_turtle_chase.py: warning: %s' % text, file=sys.stderr, flush=True)
    for line in chase.report_lines(args.bag, args.target_topic, tracker.distance_travelled,
                                   tracker.duration, tracker.average_velocity, written,
                                   output_path):
        print(line)
    return 0


if __name__ == '__main__':
    sys.exit(run_command(main, 'process_turtle_chase.py'))
