"""Message data that does not deserialize with its connection's definition.

process_turtle_chase.py's main() (the raw reader) and bagio's read_messages (the
deserializing reader of the answers, the benches and bag_to_map.py) both name the message,
its byte, its chunk and its connection, in one line.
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


@pytest.mark.parametrize('payload, pattern', [
    (_pose_bytes(1.0)[:19], r'is 19 bytes, but a message of its type \(connection 1\) is 20'),
    (_pose_bytes(1.0) + b'\0', r'is 21 bytes, but a message of its type \(connection 1\) is 20'),
])
def test_fixed_size_message_of_the_wrong_size(tmp_path, payload, pattern):
    pose = chase_recording.pose_class()
    path = _write_with_payload(str(tmp_path / 'chase.bag'), '/turtle2/pose', pose,
                               [_pose_bytes(1.0), payload, _pose_bytes(2.0)])
    assert_refused(surgery.run_main(process_turtle_chase.main, [path, '/turtle2/pose']), path,
                   r'is damaged: the message at byte \d+ \(in the chunk at byte 4117\) ' + pattern)


def _pose_stamped_bytes(frame_id_length_delta=0, tail=b''):
    message = PoseStamped()
    message.header.frame_id = 'map'
    message.pose.position.x = 3.0
    buffer = bytearray(_serialize(message))
    struct.pack_into('<I', buffer, 12, 3 + frame_id_length_delta)  # frame_id's length
    return bytes(buffer) + tail


def _serialize(message):
    buffer = io.BytesIO()
    message.serialize(buffer)
    return buffer.getvalue()


@pytest.mark.parametrize('payload, pattern', [
    (_pose_stamped_bytes(1000), r'a length inside its 75 bytes runs past their end'),
    (_pose_stamped_bytes(tail=b'xyz'), r'3 bytes are left over after one '
                                       r'geometry_msgs/PoseStamped of 75 bytes'),
    (_pose_stamped_bytes(-1), r'1 bytes are left over after one geometry_msgs/PoseStamped'),
    (_pose_stamped_bytes()[:40], r'a length inside its 40 bytes runs past their end'),
])
def test_variable_size_message_that_does_not_fit(tmp_path, payload, pattern):
    path = _write_with_payload(str(tmp_path / 'chase.bag'), '/target', PoseStamped,
                               [_pose_stamped_bytes(), payload])
    assert_refused(surgery.run_main(process_turtle_chase.main, [path, '/target']), path,
                   r'the message at byte \d+ \(in the chunk at byte 4117\) \(connection 1\) '
                   r'does not fit its type: ' + pattern)


def test_a_message_checked_on_read_messages_too(tmp_path):
    """The deserializing reader (answers, benches, bag_to_map) checks the same way."""
    path = _write_with_payload(str(tmp_path / 'chase.bag'), '/target', PoseStamped,
                               [_pose_stamped_bytes(), _pose_stamped_bytes(1000)])
    with bagio.open_bag(path) as bag:
        with pytest.raises(Lab3Error, match=r'chase\.bag is damaged: the message at byte \d+ '
                                            r'.* does not fit its type'):
            list(bag.read_messages(topics=['/target']))
