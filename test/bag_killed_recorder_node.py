#!/usr/bin/env python3
"""rostest: ``rosbag record`` killed with SIGKILL mid-recording; the chase script reads it.

Two real recorders (uncompressed and lz4, 16 KB chunks, so some chunks are closed and one
is open when they die) record turtlesim/Pose on /turtle1/pose and /turtle2/pose, published
here with x counting up; once enough is written both get SIGKILL, leaving NAME.bag.active
without an index. process_turtle_chase.py, run as a user runs it, must then print one
warning saying how much it read and process exactly the complete records in the file.
The reference is test/bagsurgery.py's own walk of the file's records (not the package's
reader); rosbag reindex, on a copy, keeps fewer messages (it drops the open chunk).
"""
import os
import re
import shutil
import signal
import struct
import subprocess
import tempfile
import time
import unittest

import rosbag
import rospy
import rostest

from lab3_0036465831.standins import chase_recording
from lab3_testing import bagsurgery as surgery

PKG = 'lab3_0036465831'
ENOUGH_BYTES = 60 * 1024  # three closed chunks of 16 KB and an open one
DEADLINE = 90.0


def _poses_in_closed_and_open_chunks(path):
    """Walk the killed file's records: chaser x of every complete message, chunk by chunk."""
    import roslz4
    with open(path, 'rb') as f:
        buf = f.read()
    first = surgery.read_record(buf, len(b'#ROSBAG V2.0\n')).end  # after the file header
    topics, closed, left_open = {}, [], []
    for record in surgery.complete_records(buf, first):
        fields = {field.name: field.value for field in record.fields}
        if fields.get(b'op') == b'\x05':
            if record.data_length == 0:  # the chunk the recorder left open
                if fields[b'compression'] == b'none':
                    left_open = _chaser_xs(buf[record.data_pos:], topics)
                break
            data = buf[record.data_pos:record.end]
            if fields[b'compression'] == b'lz4':
                data = roslz4.decompress(data)
            closed += _chaser_xs(data, topics)
    return closed, left_open


def _chaser_xs(data, topics):
    """The x of each complete /turtle1/pose message record in a chunk's data."""
    xs = []
    for record in surgery.complete_records(data, 0):
        fields = {field.name: field.value for field in record.fields}
        if fields.get(b'op') == b'\x07':
            topics[fields[b'conn']] = fields[b'topic']
        elif topics.get(fields.get(b'conn')) == b'/turtle1/pose':
            xs.append(struct.unpack_from('<f', data, record.data_pos)[0])
    return xs


class KilledRecorderTest(unittest.TestCase):

    def setUp(self):
        self.work = tempfile.mkdtemp(prefix='killed_recorder_')

    def tearDown(self):
        shutil.rmtree(self.work, ignore_errors=True)

    def _record(self, name, *options):
        path = os.path.join(self.work, name, 'chase.bag')
        os.mkdir(os.path.dirname(path))
        # rosbag record runs the C++ recorder as its child: its own session, killed as one.
        process = subprocess.Popen(['rosbag', 'record', '--chunksize=16'] + list(options)
                                   + ['-O', path, '/turtle1/pose', '/turtle2/pose'],
                                   stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                   stderr=subprocess.DEVNULL, start_new_session=True)
        return process, path + '.active'

    def _wait(self, condition, what):
        deadline = time.monotonic() + DEADLINE
        while not condition():
            self.assertLess(time.monotonic(), deadline, 'timed out waiting for ' + what)
            time.sleep(0.01)

    def test_killed_recordings_are_read_up_to_their_last_complete_record(self):
        pose = chase_recording.pose_class()
        chaser = rospy.Publisher('/turtle1/pose', pose, queue_size=None)
        target = rospy.Publisher('/turtle2/pose', pose, queue_size=None)
        recorders = [self._record('plain'), self._record('lz4', '--lz4')]
        self._wait(lambda: chaser.get_num_connections() == 2
                   and target.get_num_connections() == 2, 'both recorders to subscribe')
        count = 0
        while not self._written_enough(recorders):
            self.assertLess(count, 200000, 'the recorders write nothing')
            for _ in range(20):
                chaser.publish(pose(x=0.01 * count, y=1.0))
                target.publish(pose(x=5.0, y=0.01 * count))
                count += 1
            time.sleep(0.01)
        for process, _ in recorders:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=30)
        plain = recorders[0][1]
        closed, left_open = _poses_in_closed_and_open_chunks(plain)
        self.assertGreater(len(closed), 0, 'no chunk was closed: too few bytes for 16 KB chunks')
        self.assertGreater(len(left_open), 0)
        warning, written = self._process(plain)
        self.assertRegex(warning, r'has no index \(its recorder was stopped before it closed '
                                  r'the bag\): read \d+ messages in \d+ chunks')
        self.assertEqual(self._chaser_xs_of_output(plain), closed + left_open)
        self.assertEqual(written, 2 * len(closed + left_open))
        # rosbag reindex, the other way, loses the chunk that was open.
        copy = os.path.join(self.work, 'reindexed.bag')
        shutil.copyfile(plain, copy)
        subprocess.run(['rosbag', 'reindex', copy], stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL, timeout=120, check=True)
        with rosbag.Bag(copy) as bag:
            reindexed = bag.get_message_count(topic_filters=['/turtle1/pose'])
        self.assertEqual(reindexed, len(closed))

        lz4 = recorders[1][1]
        closed, _ = _poses_in_closed_and_open_chunks(lz4)
        self.assertGreater(len(closed), 0)
        warning, written = self._process(lz4)
        self.assertRegex(warning, r'; the lz4 chunk it left open, at byte \d+, gave \d+ of them')
        xs = self._chaser_xs_of_output(lz4)
        self.assertEqual(xs[:len(closed)], closed)  # and what the open chunk gave after them

    @staticmethod
    def _written_enough(recorders):
        """Closed chunks in both files, and complete records in the plain one's open chunk.

        The recorder's writes reach the file in buffer-sized pieces: right after it closes a
        chunk, the new one is still empty in the file.
        """
        if not all(os.path.exists(active) and os.path.getsize(active) > ENOUGH_BYTES
                   for _, active in recorders):
            return False
        return len(_poses_in_closed_and_open_chunks(recorders[0][1])[1]) > 0

    def _process(self, active):
        result = subprocess.run(['rosrun', PKG, 'process_turtle_chase.py', active,
                                 '/turtle2/pose'], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, universal_newlines=True, timeout=120)
        self.assertEqual(result.returncode, 0, result.stderr)
        warnings = result.stderr.splitlines()
        self.assertEqual(len(warnings), 1, result.stderr)
        self.assertTrue(warnings[0].startswith('process_turtle_chase.py: warning: %s has no '
                                               'index' % active), warnings[0])
        written = int(re.search(r'^Wrote (\d+) messages to .*chase_processed\.bag$',
                                result.stdout, re.M).group(1))
        return warnings[0], written

    def _chaser_xs_of_output(self, active):
        output = os.path.join(os.path.dirname(active), 'chase_processed.bag')
        with rosbag.Bag(output) as bag:
            return [message.x for _, message, _ in bag.read_messages(topics=['/chaser/pose'])]


if __name__ == '__main__':
    rospy.init_node('bag_killed_recorder_test')
    rostest.rosrun(PKG, 'bag_killed_recorder', KilledRecorderTest)
