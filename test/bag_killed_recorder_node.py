#!/usr/bin/env python3
"""rostest: ``rosbag record`` killed with SIGKILL mid-recording; bag_recover.py recovers it.

Three real recorders record turtlesim/Pose on /turtle1/pose and /turtle2/pose, published
here with x counting up, and /tf_static from the two static_transform_publisher nodes of
the .test file (two latched connections): uncompressed and lz4 with 16 KB chunks (some
closed, one open when they die), and uncompressed with rosbag's default chunks of 768 KB
(a short recording: all of it in the chunk left open). Once enough is written all get
SIGKILL, leaving NAME.bag.active without an index.

bag_recover.py, run as a user runs it, must write NAME.bag holding exactly the complete
message records of the file as this test's own walk of them counts them
(test/lab3_testing/bagsurgery.py, not the package's reader), the poses in the order of
their numbers, each connection with its recorded header; ``rosbag play`` of it re-latches
both static transforms. ``rosbag reindex``, on a copy, keeps the closed chunks only:
nothing of the short recording. The test prints what each kept.
"""
import os
import re
import shutil
import signal
import struct
import subprocess
import tempfile
import unittest

import rosbag
import rospy
import rostest
from tf2_msgs.msg import TFMessage

from lab3_0036465831.standins import chase_recording
from lab3_testing import bagsurgery as surgery
from lab3_testing.collectors import Collector
from lab3_testing.processes import ChildProcess
from lab3_testing.waiting import wait_for

PKG = 'lab3_0036465831'
ENOUGH_BYTES = 60 * 1024  # three closed chunks of 16 KB and an open one
DEADLINE = 90.0
TOPICS = ['/turtle1/pose', '/turtle2/pose', '/tf_static']
STATIC_CALLERS = {'/static_a', '/static_b'}  # the .test file's static_transform_publishers


def scan(path):
    """This test's own walk of a killed file: the complete message records of its closed
    chunks and of the uncompressed chunk left open, as (topic, chaser x or None), and the
    compression of the chunk left open (None if there is none)."""
    import roslz4
    with open(path, 'rb') as f:
        buf = f.read()
    first = surgery.read_record(buf, len(b'#ROSBAG V2.0\n')).end  # after the file header
    topics, closed = {}, []
    for record in surgery.complete_records(buf, first):
        fields = {field.name: field.value for field in record.fields}
        if fields.get(b'op') != b'\x05':
            continue
        compression = fields[b'compression'].decode()
        if record.data_length == 0:  # the chunk the recorder left open
            in_open = _messages(buf[record.data_pos:], topics) if compression == 'none' else []
            return closed, in_open, compression
        data = buf[record.data_pos:record.end]
        closed += _messages(roslz4.decompress(data) if compression == 'lz4' else data, topics)
    return closed, [], None


def _messages(data, topics):
    found = []
    for record in surgery.complete_records(data, 0):
        fields = {field.name: field.value for field in record.fields}
        if fields.get(b'op') == b'\x07':
            topics[fields[b'conn']] = fields[b'topic'].decode()
        elif fields.get(b'op') == b'\x02':
            topic = topics[fields[b'conn']]
            found.append((topic, struct.unpack_from('<f', data, record.data_pos)[0]
                          if topic == '/turtle1/pose' else None))
    return found


def read_with_rosbag(path):
    """(topic, chaser x or None) of each message rosbag reads, per topic in time order,
    and the connection headers of /tf_static."""
    with rosbag.Bag(path) as bag:
        read = [(topic, struct.unpack_from('<f', raw[1])[0] if topic == '/turtle1/pose'
                 else None) for topic, raw, _ in bag.read_messages(raw=True)]
        statics = [c.header for c in bag._get_connections(topics=['/tf_static'])]
    return read, statics


def per_topic(messages):
    return {topic: [x for t, x in messages if t == topic] for topic in TOPICS}


class KilledRecorderTest(unittest.TestCase):

    def setUp(self):
        self.work = tempfile.mkdtemp(prefix='killed_recorder_')

    def tearDown(self):
        shutil.rmtree(self.work, ignore_errors=True)

    def _record(self, name, *options):
        path = os.path.join(self.work, name, 'chase.bag')
        os.mkdir(os.path.dirname(path))
        # rosbag record runs the C++ recorder as its child: its own session, killed as one.
        process = subprocess.Popen(['rosbag', 'record'] + list(options) + ['-O', path] + TOPICS,
                                   stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                   stderr=subprocess.DEVNULL, start_new_session=True)
        return process, path + '.active'

    def test_killed_recordings_are_recovered_whole(self):
        pose = chase_recording.pose_class()
        chaser = rospy.Publisher('/turtle1/pose', pose, queue_size=None)
        target = rospy.Publisher('/turtle2/pose', pose, queue_size=None)
        recorders = {'plain': self._record('plain', '--chunksize=16'),
                     'lz4': self._record('lz4', '--chunksize=16', '--lz4'),
                     'short': self._record('short')}
        wait_for(lambda: chaser.get_num_connections() == 3 and target.get_num_connections() == 3,
                 'the recorders to subscribe', DEADLINE)
        count = 0
        while not self._written_enough([active for _, active in recorders.values()]):
            self.assertLess(count, 400000, 'the recorders write nothing')
            for _ in range(20):
                chaser.publish(pose(x=float(count), y=1.0))
                target.publish(pose(x=5.0, y=float(count)))
                count += 1
            rospy.sleep(0.01)
        for process, _ in recorders.values():
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=30)
        plain = self._check_recovery(recorders['plain'][1], closed_chunks=True)
        lz4 = self._check_recovery(recorders['lz4'][1], closed_chunks=True)
        short = self._check_recovery(recorders['short'][1], closed_chunks=False)
        self.assertEqual(self._reindexed(recorders['plain'][1]), len(plain[0]))
        self.assertEqual(self._reindexed(recorders['lz4'][1]), len(lz4[0]))
        self.assertEqual(self._reindexed(recorders['short'][1]), 0)  # all of it was open
        self.assertEqual(short[0], [])
        self._check_replay_relatches(recorders['plain'][1][:-len('.active')])

    @staticmethod
    def _written_enough(actives):
        """Closed chunks in the 16 KB files, complete records in both uncompressed open
        chunks, both static transforms in them. The recorder's writes reach the file in
        buffer-sized pieces: right after it closes a chunk, the new one is still empty."""
        if not all(os.path.exists(active) and os.path.getsize(active) > ENOUGH_BYTES
                   for active in actives):
            return False
        plain, short = scan(actives[0]), scan(actives[2])
        return (plain[1] and short[1]
                and all(len([1 for topic, _ in closed + in_open if topic == '/tf_static']) == 2
                        for closed, in_open, _ in (plain, short)))

    def _check_recovery(self, active, closed_chunks):
        closed, in_open, open_compression = scan(active)
        self.assertEqual(bool(closed), closed_chunks)
        line = self._recover(active)
        recovered, statics = read_with_rosbag(active[:-len('.active')])
        kept, expected = per_topic(recovered), per_topic(closed + in_open)
        if open_compression in (None, 'none'):
            self.assertEqual(kept, expected)
        else:  # what decompresses of an lz4 chunk left open comes after the closed ones
            self.assertIn('left out what did not decompress of the lz4 chunk left open', line)
            for topic in TOPICS:
                self.assertEqual(kept[topic][:len(expected[topic])], expected[topic])
        xs = kept['/turtle1/pose']
        # In the order published, none twice (a recorder that falls behind drops some: its
        # subscriptions queue 100 messages).
        self.assertEqual(xs, sorted(set(xs)))
        self.assertIn(': %d messages on 3 topics, ' % len(recovered), line)
        self.assertEqual({header['callerid'].decode() for header in statics}, STATIC_CALLERS)
        self.assertEqual({header['latching'] for header in statics}, {b'1'})
        print('%s: %d complete message records (%d in closed chunks); bag_recover.py kept %d'
              % (active, len(closed + in_open), len(closed), len(recovered)))
        return closed, in_open

    def _recover(self, active):
        result = subprocess.run(['rosrun', PKG, 'bag_recover.py', active],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                universal_newlines=True, timeout=120)
        self.assertEqual((result.returncode, result.stderr), (0, ''))
        lines = result.stdout.splitlines()
        self.assertEqual(len(lines), 1, result.stdout)
        self.assertTrue(lines[0].startswith('bag_recover.py: wrote %s: '
                                            % active[:-len('.active')]), lines[0])
        return lines[0]

    def _reindexed(self, active):
        """What rosbag reindex keeps of a copy of the killed file."""
        # beside the original: rosbag reindex skips a file whose backup (.orig) exists
        copy = os.path.join(os.path.dirname(active), 'reindexed.bag.active')
        shutil.copyfile(active, copy)
        subprocess.run(['rosbag', 'reindex', copy], stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL, timeout=120, check=True)
        with rosbag.Bag(copy) as bag:
            kept = bag.get_message_count()
        print('%s: rosbag reindex kept %d messages' % (active, kept))
        return kept

    def _check_replay_relatches(self, bag):
        """rosbag play latches each /tf_static connection: a subscriber that comes after
        the player has published them still gets both transforms."""
        player = ChildProcess(['rosbag', 'play', '--keep-alive', bag, '--topics', '/tf_static',
                               '/tf_static:=/replayed_tf_static'])
        try:
            wait_for(lambda: self._played_past_the_end(player), 'rosbag play to publish',
                     DEADLINE)
            late = Collector('/replayed_tf_static', TFMessage)
            wait_for(lambda: late.count() >= 2, 'both latched transforms', DEADLINE)
            frames = {t.child_frame_id for m in late.messages() for t in m.transforms}
            self.assertEqual(frames, {'a', 'b'})
        finally:
            player.stop()

    @staticmethod
    def _played_past_the_end(player):
        progress = re.findall(r'Duration: ([0-9.]+) / ([0-9.]+)', player.stdout_text())
        return progress and float(progress[-1][0]) > float(progress[-1][1])


if __name__ == '__main__':
    rospy.init_node('bag_killed_recorder_test')
    rostest.rosrun(PKG, 'bag_killed_recorder', KilledRecorderTest)
