"""The streaming bag reader and writer used by process_turtle_chase.py (bagio additions).

Its order must be exactly rosbag's read_messages order, on every kind of bag.
"""
import os
import re
import shutil
import struct

import genpy
import pytest
import rosbag
from geometry_msgs.msg import Point
from std_msgs.msg import String

from lab3_0036465831.ros_io import bagchunk, bagio, bagwrite
from lab3_0036465831.standins import chase_recording
from lab3_0036465831.errors import Lab3Error
from lab3_testing.paths import REAL_DATA

REAL_BAG = os.path.join(REAL_DATA, 'turtle_tf_chase_2014-03-31.bag')


def write_bag(path, times, compression='none', chunk_threshold=1024):
    """Write /a (turtlesim/Pose), /b (Point) and /c (String) messages at the given times."""
    pose = chase_recording.pose_class()
    with rosbag.Bag(str(path), 'w', compression=compression,
                    chunk_threshold=chunk_threshold) as bag:
        for index, (topic, t_ns) in enumerate(times):
            t = genpy.Time(*divmod(t_ns, 10**9))
            if topic == '/a':
                bag.write(topic, pose(x=index, y=-index), t)
            elif topic == '/b':
                bag.write(topic, Point(x=index, y=0.5), t)
            else:
                bag.write(topic, String(data='message %d' % index), t)
    return path


def with_ties(count=3000):
    """Three topics, several messages per record time, ties across chunk boundaries."""
    base = 1699192800 * 10**9
    topics = ('/a', '/b', '/c', '/b', '/a')
    return [(topics[i % 5], base + (i // 7) * 1000) for i in range(count)]


def streamed(path, topics):
    with bagio.open_bag_streaming(str(path)) as bag:
        connections = bagio.bag_connections(bag, topics)
        return [(m.topic, m.time, m.data, m.datatype, m.md5sum)
                for m in bagio.stream_raw_messages(bag, connections)]


def through_rosbag(path, topics):
    with rosbag.Bag(str(path)) as bag:
        return [(topic, t, raw[1], raw[0], raw[2])
                for topic, raw, t in bag.read_messages(topics=topics, raw=True)]


@pytest.mark.parametrize('compression', ['none', 'bz2', 'lz4'])
@pytest.mark.parametrize('topics', [['/a', '/b', '/c'], ['/a', '/b'], ['/b']])
def test_stream_order_is_rosbags_with_ties_and_many_chunks(tmp_path, compression, topics):
    path = write_bag(tmp_path / 'ties.bag', with_ties(), compression)
    with rosbag.Bag(str(path)) as bag:
        assert bag.get_compression_info().compression == compression
        assert len(bag._chunks) > 20
    expected = through_rosbag(path, topics)
    assert len(expected) > 1000
    assert streamed(path, topics) == expected


def test_stream_falls_back_to_rosbag_when_chunks_overlap_in_time(tmp_path, monkeypatch):
    base = 1699192800 * 10**9
    times = [('/a' if i % 2 else '/b', base + ((i * 7919) % 1000) * 10**6) for i in range(2000)]
    path = write_bag(tmp_path / 'shuffled.bag', times)
    expected = through_rosbag(path, ['/a', '/b'])
    calls = []
    read_messages = rosbag.Bag.read_messages

    def spy(bag, *args, **kwargs):
        calls.append(kwargs)
        return read_messages(bag, *args, **kwargs)
    monkeypatch.setattr(rosbag.Bag, 'read_messages', spy)
    assert streamed(path, ['/a', '/b']) == expected
    assert calls == [{'topics': ['/a', '/b'], 'raw': True}]
    # Chunks in time order do not go through rosbag.
    assert streamed(write_bag(tmp_path / 'ties.bag', with_ties(500)), ['/a']) \
        == through_rosbag(tmp_path / 'ties.bag', ['/a'])
    assert len(calls) == 2  # the second is through_rosbag's own


def test_stream_through_rosbag_checks_the_chunks_first(tmp_path):
    base = 1699192800 * 10**9
    times = [('/a' if i % 2 else '/b', base + ((i * 7919) % 1000) * 10**6) for i in range(2000)]
    path = write_bag(tmp_path / 'shuffled.bag', times, compression='bz2')
    with rosbag.Bag(str(path)) as bag:
        header = bag._chunk_headers[bag._chunks[3].pos]
    with open(str(path), 'r+b') as bag_file:
        bag_file.seek(header.data_pos + 40)
        bag_file.write(b'\xff' * 32)
    with pytest.raises(Lab3Error, match=r'shuffled\.bag is damaged: the bz2 chunk at byte %d '
                                        r'(does not decompress|decompresses to)'
                                        % bag._chunks[3].pos):
        streamed(path, ['/a'])


def test_stream_accepts_topics_without_the_leading_slash(tmp_path):
    path = write_bag(tmp_path / 'ties.bag', with_ties(200))
    assert streamed(path, ['a']) == through_rosbag(path, ['/a'])


def test_stream_reports_progress_up_to_one(tmp_path):
    path = write_bag(tmp_path / 'ties.bag', with_ties())
    fractions = []
    with bagio.open_bag_streaming(str(path)) as bag:
        list(bagio.stream_raw_messages(bag, bagio.bag_connections(bag, ['/a']),
                                       fractions.append))
    assert fractions == sorted(fractions) and fractions[-1] == 1.0 and len(fractions) > 20


def test_count_messages_uses_the_chunk_infos(tmp_path):
    path = write_bag(tmp_path / 'ties.bag', with_ties(1000))
    with bagio.open_bag_streaming(str(path)) as bag:
        assert bagio.count_messages(bag, bagio.bag_connections(bag, ['/a'])) == 400
        assert bagio.count_messages(bag, bagio.bag_connections(bag, ['/nothing'])) == 0


@pytest.mark.skipif(not os.path.exists(REAL_BAG), reason='the real recording %s is absent '
                    '(only in the development tree)' % REAL_BAG)
def test_stream_order_on_a_real_recording_by_rosbag_record():
    topics = ['/turtle1/pose', '/turtle2/pose', '/tf', '/rosout']
    expected = through_rosbag(REAL_BAG, topics)
    assert len(expected) == 1344 * 2 + 2688 + 10
    assert streamed(REAL_BAG, topics) == expected


def _field(name, value):
    text = name + b'=' + value
    return struct.pack('<I', len(text)) + text


def _record(fields, data):
    header = b''.join(_field(name, value) for name, value in fields)
    return struct.pack('<I', len(header)) + header + struct.pack('<I', len(data)) + data


def test_chunk_records_in_every_header_layout_and_connections_skipped():
    time = struct.pack('<II', 1700000000, 5)
    conn = struct.pack('<I', 3)
    chunk = b''.join([
        _record([(b'op', b'\x07'), (b'conn', conn), (b'topic', b'/a')], b'connection data'),
        _record([(b'op', b'\x02'), (b'conn', conn), (b'time', time)], b'python'),
        _record([(b'conn', conn), (b'op', b'\x02'), (b'time', time)], b'c++'),
        _record([(b'time', time), (b'conn', conn), (b'op', b'\x02')], b'other'),
        _record([(b'op', b'\x02'), (b'conn', conn), (b'time', time), (b'x', b'')], b'extra'),
    ])
    info = bagchunk.Chunk(4117, 4170, len(chunk), len(chunk), 'none', 0, 2 * 10**18, {3: 4})
    contents = bagchunk.parse_chunk(chunk, 'x.bag', info, {3: None}, {3: 0}, {})
    assert [entry[2:] for entry in contents.entries] == [
        (3, 1700000000, 5, data) for data in (b'python', b'c++', b'other', b'extra')]
    assert contents[1:] == ({3: 4}, 0, 1700000000 * 10**9 + 5, 1700000000 * 10**9 + 5,
                            len(chunk))


def test_trimmed_writer_writes_a_complete_indexed_bag(tmp_path):
    path = str(tmp_path / 'trimmed.bag')
    with rosbag.Bag(path, 'w', chunk_threshold=4096) as bag:
        for index in range(5000):
            bag.write('/p' if index % 2 else '/q', Point(x=index), genpy.Time(100, index))
            bagwrite.trim_write_index(bag, every=500)
            assert sum(len(entries) for entries in bag._connection_indexes.values()) < 500
    with rosbag.Bag(path) as bag:
        assert bag.get_message_count() == 5000
        assert [msg.x for _, msg, _ in bag.read_messages()] == list(range(5000))


def test_open_bag_streaming_errors(tmp_path, monkeypatch):
    with pytest.raises(Lab3Error, match='no such file'):
        bagio.open_bag_streaming(str(tmp_path / 'missing.bag'))
    with pytest.raises(Lab3Error, match='is a directory'):
        bagio.open_bag_streaming(str(tmp_path))
    empty = tmp_path / 'empty.bag'
    empty.write_bytes(b'')
    with pytest.raises(Lab3Error, match='empty'):
        bagio.open_bag_streaming(str(empty))
    text = tmp_path / 'notes.bag'
    text.write_text('not a bag\n' * 100)
    with pytest.raises(Lab3Error, match=r'notes\.bag is not a bag file'):
        bagio.open_bag_streaming(str(text))
    good = write_bag(tmp_path / 'good.bag', with_ties(100))
    monkeypatch.setattr(os, 'access', lambda path, mode: False)
    with pytest.raises(Lab3Error, match='permission denied'):
        bagio.open_bag_streaming(str(good))


def test_a_bag_left_by_a_killed_writer_is_read_with_a_warning(tmp_path):
    source = str(tmp_path / 'recording.bag')
    copy = str(tmp_path / 'killed.bag')
    bag = rosbag.Bag(source, 'w', chunk_threshold=1024)
    for index in range(200):
        bag.write('/a', Point(x=index), genpy.Time(100, index))
    bag.flush()
    shutil.copyfile(source, copy)  # what a killed writer leaves: complete chunks, no index
    bag.close()
    warnings = []
    with bagio.open_bag_streaming(copy, warnings.append) as reader:
        got = [m.data for m in bagio.stream_raw_messages(reader, reader.connections)]
    assert got == [raw[1] for _, raw, _ in through_rosbag_raw(source)]
    assert len(warnings) == 1 and 'killed.bag has no index' in warnings[0]
    assert re.search(r'read 200 messages in \d+ chunks', warnings[0])


def through_rosbag_raw(path):
    with rosbag.Bag(str(path)) as bag:
        return list(bag.read_messages(raw=True))


def test_damaged_chunk_is_a_clear_error(tmp_path):
    path = write_bag(tmp_path / 'damaged.bag', with_ties(2000), 'bz2', chunk_threshold=64 * 1024)
    with rosbag.Bag(str(path)) as bag:
        chunk_pos = bag._chunks[0].pos
        header = bag._chunk_headers[chunk_pos]
    with open(str(path), 'r+b') as bag_file:
        bag_file.seek(header.data_pos + header.compressed_size // 2)
        bag_file.write(b'\x00' * 64)
    with pytest.raises(Lab3Error, match=r'damaged\.bag is damaged: the bz2 chunk at byte %d '
                                        r'(does not decompress|decompresses to)' % chunk_pos):
        streamed(path, ['/a'])


def test_encrypted_bags_are_refused_with_how_to_decrypt(tmp_path):
    path = str(write_bag(tmp_path / 'ties.bag', with_ties(50)))
    with open(path, 'r+b') as bag_file:
        data = bytearray(bag_file.read())
        # The field rosbag's AES encryptor adds to the file header, in place of padding.
        header_length = struct.unpack_from('<I', data, 13)[0]
        extra = _field(b'encryptor', b'rosbag/AesCbcEncryptor')
        padding_length = struct.unpack_from('<I', data, 17 + header_length)[0]
        new = (struct.pack('<I', header_length + len(extra)) + data[17:17 + header_length]
               + extra + struct.pack('<I', padding_length - len(extra))
               + b' ' * (padding_length - len(extra)))
        data[13:17 + header_length + 4 + padding_length] = new
        bag_file.seek(0)
        bag_file.write(data)
    with pytest.raises(Lab3Error, match=r'ties\.bag is encrypted \(rosbag/AesCbcEncryptor\); '
                                        r'decrypt it first: rosbag decrypt .*ties\.bag'):
        bagio.open_bag(path)


def test_the_writer_index_trim_leaves_rosbag_alone_when_its_internals_differ(tmp_path):
    """trim_write_index touches rosbag's _connection_indexes only when it is a dict of lists."""
    path = str(tmp_path / 'other.bag')
    with rosbag.Bag(path, 'w', chunk_threshold=4096) as bag:
        bag._connection_indexes = _NotADict(bag._connection_indexes)
        for index in range(3000):
            bag.write('/p', Point(x=index), genpy.Time(100, index))
            bagwrite.trim_write_index(bag, every=500)
        assert sum(len(entries) for entries in bag._connection_indexes.values()) == 3000
    with bagio.open_bag(path) as bag:
        assert [m.x for _, m, _ in bag.read_messages()] == list(range(3000))


class _NotADict:
    """A mapping that is not a dict: what a changed rosbag might keep."""

    def __init__(self, items):
        self._items = dict(items)

    def __contains__(self, key):
        return key in self._items

    def __getitem__(self, key):
        return self._items[key]

    def __setitem__(self, key, value):
        self._items[key] = value

    def values(self):
        return self._items.values()

    def items(self):
        return self._items.items()
