#!/usr/bin/env python3
"""Task 1: chaser turtle statistics from a turtlesim chase bag, and a processed bag.

An ordinary script, not a ROS node::

    process_turtle_chase.py BAG TARGET_POSE_TOPIC

Prints the chaser's (turtle1's) covered distance, average velocity and chase session
duration, and writes ``<BAG without .bag>_processed.bag`` beside BAG with the chaser poses
on /chaser/pose and one lab3_0036465831/ChaserStatus per pose on /chaser/status.
"""
import argparse
import collections
import os
import struct
import sys

from lab3_0036465831.ros_io import bagio, bagtypes, bagwrite
from lab3_0036465831.core import chase
from lab3_0036465831.reporting import chase_plot
from lab3_0036465831.cli import interrupted_status, run_command
from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.reporting.progress import ProgressBar
from lab3_0036465831.msg import ChaserStatus

CHASER_POSE_TOPIC = '/turtle1/pose'
OUTPUT_POSE_TOPIC = '/chaser/pose'
OUTPUT_STATUS_TOPIC = '/chaser/status'
_STATUS_LAYOUT = struct.Struct('<2d')  # ChaserStatus: float64 distance_travelled, _to_target

ChaseResult = collections.namedtuple(
    'ChaseResult', 'distance duration average_velocity written output_path pose_count')


def _position_readers(connections) -> dict:
    """Map (topic, md5sum) of each connection to a reader of its positions."""
    readers = {}
    for connection in connections:
        key = (connection.topic, connection.md5sum)
        if key not in readers:
            readers[key] = chase.position_reader(bagtypes.message_class(connection),
                                                 connection.topic)
    return readers


def _topics_list(bag) -> str:
    topics = bagio.bag_topics(bag)
    return ', '.join(topics) if topics else 'none'


class _PoseWriter:
    """Write a chaser pose to /chaser/pose and its ChaserStatus to /chaser/status."""

    def __init__(self, out_bag, pose_connection) -> None:
        self._bag = out_bag
        self._pose_class = bagtypes.message_class(pose_connection)
        self._pose_header = {'topic': OUTPUT_POSE_TOPIC, 'type': pose_connection.datatype,
                             'md5sum': pose_connection.md5sum,
                             'message_definition': pose_connection.msg_def}

    def write(self, message: bagio.RawMessage, travelled: float, to_target: float) -> int:
        """Write both; return the number of messages written (2)."""
        self._bag.write(OUTPUT_POSE_TOPIC, (message.datatype, message.data, message.md5sum,
                                            self._pose_class),
                        message.time, raw=True, connection_header=self._pose_header)
        # Task 1 v): the status carries the pose's own record time.
        self._bag.write(OUTPUT_STATUS_TOPIC, (ChaserStatus._type,
                                              _STATUS_LAYOUT.pack(travelled, to_target),
                                              ChaserStatus._md5sum, ChaserStatus),
                        message.time, raw=True)
        bagwrite.trim_write_index(self._bag)
        return 2


def _poses(count: int, role: str) -> str:
    """Return e.g. '2 chaser poses' or '1 target pose'."""
    return '%d %s pose%s' % (count, role, '' if count == 1 else 's')


def _follow_chase(messages, chaser_readers: dict, target_readers: dict,
                  pose_writer: _PoseWriter, tracker: chase.ChaseTracker):
    """Track the chase through the messages in bag order, writing each chaser pose.

    Returns:
        (the ChaseTracker at the end, the number of messages written).
    """
    written = 0
    for message in messages:
        key = (message.topic, message.md5sum)
        chaser_reader = chaser_readers.get(key)
        if chaser_reader is not None:
            x, y = chaser_reader(message.data)
            travelled, to_target = tracker.add_chaser(x, y, message.time.to_nsec())
            written += pose_writer.write(message, travelled, to_target)
        # A chaser pose on the target topic too counts as a target after its own status.
        target_reader = target_readers.get(key)
        if target_reader is not None:
            tracker.add_target(*target_reader(message.data))
    return tracker, written


def process_turtle_chase(bag_path: str, target_topic: str, progress=None, warn=None,
                         tracker=None) -> ChaseResult:
    """Compute the chase statistics of a bag and write its processed bag.

    Args:
        bag_path: the chase recording.
        target_topic: the topic of the chase target's pose.
        progress: called with the fraction of the bag read so far.
        warn: called with a one-line warning.
        tracker: the ChaseTracker to follow the chase with (a new one if None).

    Returns:
        The statistics, the number of messages written and the output bag's path.

    Raises:
        Lab3Error: bad input; no output bag is left behind then.
    """
    warn = warn or (lambda text: None)
    output_path = chase.processed_bag_path(bag_path)
    with bagio.open_bag(bag_path, warn) as bag:
        chaser_connections = bagio.bag_connections(bag, [CHASER_POSE_TOPIC])
        if bagio.count_messages(bag, chaser_connections) == 0:
            raise Lab3Error('%s has no %s messages (the chaser turtle pose); topics in it: %s'
                            % (bag_path, CHASER_POSE_TOPIC, _topics_list(bag)))
        chaser_types = {(c.datatype, c.md5sum) for c in chaser_connections}
        if len(chaser_types) > 1:
            raise Lab3Error('%s carries several message types on %s: %s' % (
                bag_path, CHASER_POSE_TOPIC, ', '.join(sorted(t for t, _ in chaser_types))))
        target_connections = bagio.bag_connections(bag, [target_topic])
        if not target_connections:
            warn('topic %s is not in %s, so every distance_to_target is -1; topics in it: %s'
                 % (target_topic, bag_path, _topics_list(bag)))
        chaser_readers = _position_readers(chaser_connections)
        target_readers = _position_readers(target_connections)
        if os.path.isdir(output_path):
            raise Lab3Error('cannot write %s: a directory of that name is in the way'
                            % output_path)
        # A full disk is a Lab3Error too; the writer then removes its temporary file.
        with bagwrite.atomic_bag_writer(output_path) as out_bag:
            messages = bagio.stream_raw_messages(
                bag, chaser_connections + target_connections, progress)
            tracker, written = _follow_chase(messages, chaser_readers, target_readers,
                                             _PoseWriter(out_bag, chaser_connections[0]),
                                             tracker or chase.ChaseTracker())
    if tracker.unusable_chaser_poses or tracker.unusable_targets:
        counts = [_poses(count, role) for count, role in (
            (tracker.unusable_chaser_poses, 'chaser'), (tracker.unusable_targets, 'target'))
            if count]
        total = tracker.unusable_chaser_poses + tracker.unusable_targets
        warn('%s with a non-finite x or y (NaN or inf) %s left out of the statistics'
             % (' and '.join(counts), 'was' if total == 1 else 'were'))
    if tracker.average_velocity is None:
        warn('the chase session lasts 0 s (%s), so the average velocity is shown as 0.00'
             % _poses(tracker.pose_count, 'chaser'))
    return ChaseResult(tracker.distance_travelled, tracker.duration, tracker.average_velocity,
                       written, output_path, tracker.pose_count)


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

    progress = ProgressBar(sys.stderr)
    # Warnings are about the results: shown with them, or not at all when an error is the
    # one line the run ends with.
    warnings = []
    try:
        recorder = chase_plot.ChaseRecorder() if args.plot else None
        if args.plot:
            chase_plot.plot_format(args.plot)  # a bad name fails before the bag is read
        result = process_turtle_chase(args.bag, args.target_topic, progress, warnings.append,
                                      recorder)
        if args.plot:
            chase_plot.write_chase_plot(recorder, args.plot, args.bag, args.target_topic)
    except Lab3Error as err:
        progress.close()
        print('process_turtle_chase.py: error: %s' % err, file=sys.stderr)
        return 1
    except KeyboardInterrupt as err:  # Ctrl-C, or SIGTERM/SIGHUP through run_command
        progress.close()
        print('process_turtle_chase.py: interrupted; no output bag written', file=sys.stderr)
        return interrupted_status(err)
    progress.close()
    for text in warnings:
        print('process_turtle_chase.py: warning: %s' % text, file=sys.stderr, flush=True)
    for line in chase.report_lines(args.bag, args.target_topic, result.distance,
                                   result.duration, result.average_velocity, result.written,
                                   result.output_path):
        print(line)
    return 0


if __name__ == '__main__':
    sys.exit(run_command(main, 'process_turtle_chase.py'))
