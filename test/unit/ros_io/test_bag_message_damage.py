"""Message data that does not deserialize with its connection's definition.

process_turtle_chase.py's main() and bagio's open_bag (the reader of the answers, the
benches and bag_to_map.py) both end in one line saying that a message of the bag does not
deserialize. genpy reads a message from its first bytes: bytes left over after it are not
a message that fails, and such a bag is read.
"""
import io
import struct

import genpy
import pytest
import rosbag
from geometry_msgs.msg import PoseStamped

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io import bagio
from lab3_0036465831.standins import chase_recording

from lab3_testing import bagsurgery as surgery
from lab3_testing.bag_damages import assert_refused

import process_turtle_chase

DOES_NOT_DESERIALIZE = r'cannot read bag %s: a message does not deserialize: '


def _write_with_payload(path, topic, pytype, payloads):
    """A bag with valid chaser poses and the given raw payloads on ``topic``."""
    pose = chase_recording.pose_class()
    with rosbag.Bag(path, 'w') as bag:
        for index, payload in enumerate(payloads):
            t = genpy.Time(100, index * 1000)
            bag.write('/turtle1/pose', pose(x=index, y=1.0), t)
            bag.write(topic, (pytype._type, payload, pytype._md5sum, pytype), t, raw=True)
    return path


def _pose_bytes(x):
    return struct.pack('<5f', x, 2.0, 0.0, 0.0, 0.0)


def _serialize(message):
    buffer = io.BytesIO()
    message.serialize(buffer)
    return buffer.getvalue()


def _pose_stamped_bytes(frame_id_length_delta=0, tail=b''):
    message = PoseStamped()
    message.header.frame_id = 'map'
    message.pose.position.x = 3.0
    buffer = bytearray(_serialize(message))
    struct.pack_into('<I', buffer, 12, 3 + frame_id_length_delta)  # frame_id's length
    return bytes(buffer) + tail


def _run(tmp_path, topic, pytype, payloads):
    path = _write_with_payload(str(tmp_path / 'chase.bag'), topic, pytype, payloads)
    return path, surgery.run_main(process_turtle_chase.main, [path, topic])


@pytest.mark.parametrize('topic, pytype, payload', [
    ('/turtle2/pose', chase_recording.pose_class(), _pose_bytes(1.0)[:19]),
    ('/target', PoseStamped, _pose_stamped_bytes(1000)),
    ('/target', PoseStamped, _pose_stamped_bytes()[:40]),
], ids=['a fixed-size message cut short', 'a length past the end', 'a message cut short'])
def test_a_message_that_does_not_deserialize_is_one_line(tmp_path, topic, pytype, payload):
    good = _pose_bytes(1.0) if topic == '/turtle2/pose' else _pose_stamped_bytes()
    path, run = _run(tmp_path, topic, pytype, [good, payload, good])
    assert_refused(run, path, DOES_NOT_DESERIALIZE)


def test_bytes_left_over_after_a_message_are_read_as_genpy_reads_them(tmp_path):
    pose = chase_recording.pose_class()
    path, run = _run(tmp_path, '/turtle2/pose', pose,
                     [_pose_bytes(1.0), _pose_bytes(4.0) + b'\0', _pose_bytes(2.0)])
    assert run.status == 0, run.stderr
    with rosbag.Bag(path[:-4] + '_processed.bag') as processed:
        statuses = [m for _, m, _ in processed.read_messages(topics=['/chaser/status'])]
    # Pose i of the chaser, at (i, 1), comes before target i (written at the same time):
    # no target yet, then (1, 2), then the 21-byte one read as (4, 2).
    assert [s.distance_to_target for s in statuses] == pytest.approx(
        [-1.0, 1.0, (2.0 ** 2 + 1.0) ** 0.5])


def test_a_message_checked_on_open_bag_too(tmp_path):
    """The reader of the answers, the benches and bag_to_map.py gives the same one line."""
    path = _write_with_payload(str(tmp_path / 'chase.bag'), '/target', PoseStamped,
                               [_pose_stamped_bytes(), _pose_stamped_bytes(1000)])
    with pytest.raises(Lab3Error, match=DOES_NOT_DESERIALIZE % r'.*chase\.bag'):
        with bagio.open_bag(path) as bag:
            list(bag.read_messages(topics=['/target']))
