"""Every way a bag's records can be malformed, each damage made at its known offset.

Test plumbing for the damaged-bag tests (test/unit/ros_io/test_bag_damage.py): ``Bag``
writes a valid chase bag with rosbag and finds its records (with bagsurgery's own record
walker); each damage maker changes exactly one thing in ``bag.buf`` and returns the regular
expression the one error line must match. ``CASES`` lists them with the chunk compressions
each runs with; ``assert_refused`` is how a refused bag must end.
"""
import os
import re
import struct

from lab3_0036465831.standins import chase_recording

from lab3_testing import bagsurgery as surgery

CHASER = b'/turtle1/pose'


class Bag:
    """A chase bag being damaged: its bytes, its layout, and helpers to find records."""

    def __init__(self, path, compression):
        self.path = surgery.write_chase_bag(path, compression)
        self.layout = surgery.layout(self.path)
        with open(self.path, 'rb') as f:
            self.buf = bytearray(f.read())

    def conn_id(self, topic=CHASER):
        record = next(r for r in self.layout.connections if r.field(b'topic').value == topic)
        return struct.unpack('<I', record.field(b'conn').value)[0]

    def connection(self, topic=CHASER):
        return next(r for r in self.layout.connections if r.field(b'topic').value == topic)

    def chaser_message(self, index=0):
        """(the chunk, the index-th /turtle1/pose message record in it) of the first chunk."""
        conn = struct.pack('<I', self.conn_id())
        for chunk in self.layout.chunks:
            found = [r for r in surgery.message_records(self.buf, chunk)
                     if r.field(b'conn').value == conn]
            if len(found) > index:
                return chunk, found[index]
        raise AssertionError('no chaser message')

    def save(self):
        with open(self.path, 'wb') as f:
            f.write(self.buf)


def at(chunk, record):
    """How the error names a record in an uncompressed chunk."""
    return r'at byte %d \(in the chunk at byte %d\)' % (record.pos, chunk.pos)


# A record header without a field it needs ------------------------------------------------

def message_without(name):
    def damage(bag):
        chunk, record = bag.chaser_message()
        surgery.rename_field(bag.buf, record, name, b'x' * len(name))
        return r'the record %s has no %s field' % (at(chunk, record), name.decode())
    return damage


def chunk_header_without(name):
    def damage(bag):
        chunk = bag.layout.chunks[0]
        surgery.rename_field(bag.buf, chunk, name, b'x' * len(name))
        return r'the chunk at byte %d has no %s field' % (chunk.pos, name.decode())
    return damage


def file_header_without(name):
    def damage(bag):
        surgery.rename_field(bag.buf, bag.layout.file_header, name, b'x' * len(name))
        return r'the file header at byte 13 has no %s field' % name.decode()
    return damage


def chunk_info_without(name):
    def damage(bag):
        info = bag.layout.chunk_infos[1]
        surgery.rename_field(bag.buf, info, name, b'x' * len(name))
        return r'chunk info 2 of %d \(at byte %d\) has no %s field' % (
            len(bag.layout.chunk_infos), info.pos, name.decode())
    return damage


def connection_record_without(name):
    def damage(bag):
        record = bag.connection()
        surgery.rename_field(bag.buf, record, name, b'x' * len(name))
        number = bag.layout.connections.index(record) + 1
        return r'connection record %d of %d \(at byte %d\) has no %s field' % (
            number, len(bag.layout.connections), record.pos, name.decode())
    return damage


def connection_header_without(name):
    def damage(bag):
        record = bag.connection()
        inner = surgery.data_fields(bag.buf, record)
        field = next(f for f in inner if f.name == name)
        bag.buf[field.pos + 4:field.pos + 4 + len(name)] = b'x' * len(name)
        return r"connection record \d+ of \d+ \(at byte %d\)'s connection header has no %s " \
               r'field' % (record.pos, name.decode())
    return damage


# A value of the wrong size ---------------------------------------------------------------

def message_field_sized(name, size):
    def damage(bag):
        chunk, record = bag.chaser_message()
        fields = [(n, (v * 3)[:size] if n == name else v) for n, v in surgery.fields_of(record)]
        surgery.reshape_message_header(bag.buf, record, fields)
        return r'the record %s: its %s field is %d bytes, not %d' % (
            at(chunk, record), name.decode(), size, len(record.field(name).value))
    return damage


def chunk_size_field_of(size):
    def damage(bag):
        chunk = bag.layout.chunks[0]
        fields = [(n, v[:size] if n == b'size' else v) for n, v in surgery.fields_of(chunk)]
        data = bytes(bag.buf[chunk.data_pos:chunk.end]) + b'\0' * (4 - size)
        surgery.rewrite_record(bag.buf, chunk, fields, data)
        return r'the chunk at byte %d: its size field is %d bytes, not 4' % (chunk.pos, size)
    return damage


def file_header_index_pos_of(size):
    def damage(bag):
        record = bag.layout.file_header
        fields = [(n, v[:size] if n == b'index_pos' else v)
                  for n, v in surgery.fields_of(record)]
        data = b' ' * (record.data_length + 8 - size)
        surgery.rewrite_record(bag.buf, record, fields, data)
        return r'the file header at byte 13: its index_pos field is %d bytes, not 8' % size
    return damage


def chunk_info_time_of(size):
    def damage(bag):
        info = bag.layout.chunk_infos[0]
        fields = [(n, (v + v)[:size] if n == b'start_time' else v)
                  for n, v in surgery.fields_of(info)]
        data = bytes(bag.buf[info.data_pos:info.end])
        surgery.rewrite_record(bag.buf, info, fields, data, keep_size=False)
        return r'chunk info 1 of \d+ \(at byte %d\): its start_time field is %d bytes, not 8' \
            % (info.pos, size)
    return damage


def connection_conn_of(size):
    def damage(bag):
        record = bag.connection()
        fields = [(n, (v + v)[:size] if n == b'conn' else v)
                  for n, v in surgery.fields_of(record)]
        data = bytes(bag.buf[record.data_pos:record.end])
        surgery.rewrite_record(bag.buf, record, fields, data, keep_size=False)
        return r'connection record \d+ of \d+ \(at byte %d\): its conn field is %d bytes, ' \
               r'not 4' % (record.pos, size)
    return damage


# A length that runs past its chunk or the file -------------------------------------------

def message_data_length_past_chunk(bag):
    chunk, record = bag.chaser_message()
    surgery.put_u32(bag.buf, record.data_pos - 4, chunk.end - record.data_pos + 1)
    return r'the record %s has %d bytes of data, which run past the end of the chunk' % (
        at(chunk, record), chunk.end - record.data_pos + 1)


def message_header_length_past_chunk(bag):
    chunk, record = bag.chaser_message()
    surgery.put_u32(bag.buf, record.pos, chunk.end - record.pos)
    return r'the record %s has a header of %d bytes, which runs past the end of the chunk' % (
        at(chunk, record), chunk.end - record.pos)


def field_length_past_header(bag):
    chunk, record = bag.chaser_message()
    field = record.field(b'conn')
    surgery.put_u32(bag.buf, field.pos, 200)
    return r'the record %s: a field of 200 bytes at byte %d runs past the end of the header ' \
           r'\(38 bytes\)' % (at(chunk, record), field.pos - record.pos - 4)


def chunk_data_past_index(bag):
    chunk = bag.layout.chunks[-1]
    surgery.put_u32(bag.buf, chunk.data_pos - 4, len(bag.buf))
    return r'the chunk at byte %d \(named by chunk info %d of %d \(at byte \d+\)\) runs past ' \
           r'the start of the index at byte %d' % (chunk.pos, len(bag.layout.chunks),
                                                   len(bag.layout.chunks), bag.layout.index_pos)


def connection_data_past_file(bag):
    record = bag.layout.connections[-1]
    surgery.put_u32(bag.buf, record.data_pos - 4, len(bag.buf))
    return r'connection record %d of %d \(at byte %d\) runs past the end of the file ' \
           r'\(%d bytes\)' % (len(bag.layout.connections), len(bag.layout.connections),
                              record.pos, len(bag.buf))


def file_header_length_past_file(bag):
    surgery.put_u32(bag.buf, 13, len(bag.buf))
    return r'the file header at byte 13 runs past the end of the file'


# Chunk data that does not decompress, or to the wrong size -------------------------------

def chunk_data_overwritten(bag):
    chunk = bag.layout.chunks[0]
    middle = chunk.data_pos + chunk.data_length // 2
    bag.buf[middle:middle + 64] = bytes(range(64))
    return r'the %s chunk at byte %d (does not decompress|decompresses to)' % (
        bag.compression, chunk.pos)


def chunk_size_off_by(delta):
    def damage(bag):
        chunk = bag.layout.chunks[0]
        field = chunk.field(b'size')
        size = struct.unpack('<I', field.value)[0]
        surgery.put_u32(bag.buf, field.value_pos, size + delta)
        if bag.compression == 'none':
            return r'the chunk at byte %d is uncompressed and %d bytes long, but its size ' \
                   r'field says %d' % (chunk.pos, size, size + delta)
        return r'the %s chunk at byte %d decompresses to (more than )?%d bytes, but its ' \
               r'header says %d' % (bag.compression, chunk.pos, min(size, size + delta),
                                    size + delta)
    return damage


def chunk_unknown_compression(bag):
    chunk = bag.layout.chunks[0]
    field = chunk.field(b'compression')
    bag.buf[field.value_pos:field.value_pos + 1] = b'Z'
    return r'the chunk at byte %d has the unknown compression' % chunk.pos


# Connection records ----------------------------------------------------------------------

def definition_not_parsing(bag):
    record = bag.connection()
    text = bytes(bag.buf[record.data_pos:record.end])
    start = record.data_pos + text.index(b'float32 x')
    bag.buf[start:start + 9] = b'flxat32 x'
    return r'cannot decode the type turtlesim/Pose of topic /turtle1/pose from its definition ' \
           r'in the bag \(connection %d\): .*flxat32' % bag.conn_id()


def md5sum_not_matching(bag):
    record = bag.connection()
    text = bytes(bag.buf[record.data_pos:record.end])
    start = record.data_pos + text.index(chase_recording.POSE_MD5SUM.encode())
    bag.buf[start:start + 4] = b'0000'
    return r'the definition of turtlesim/Pose in the bag does not give its md5sum ' \
           r'\(connection %d on /turtle1/pose\): it gives %s, the connection says 0000' % (
               bag.conn_id(), chase_recording.POSE_MD5SUM)


# Pointers past the file, into the wrong place, and chunk infos that disagree -------------

def index_pos_past_file(bag):
    field = bag.layout.file_header.field(b'index_pos')
    surgery.put_u64(bag.buf, field.value_pos, len(bag.buf) + 10)
    return r'is cut short: its index should start at byte %d, but the file ends at byte %d' % (
        len(bag.buf) + 10, len(bag.buf))


def index_pos_in_file_header(bag):
    surgery.put_u64(bag.buf, bag.layout.file_header.field(b'index_pos').value_pos, 100)
    return r'the file header at byte 13: its index_pos \(100\) points inside the file header'


def index_pos_into_a_chunk(bag):
    chunk, record = bag.chaser_message()
    surgery.put_u64(bag.buf, bag.layout.file_header.field(b'index_pos').value_pos, record.pos)
    return r'connection record 1 of \d+ \(at byte %d\) is a record of op 2, not a ' \
           r'connection record' % record.pos


def chunk_pos_past_file(bag):
    info = bag.layout.chunk_infos[2]
    surgery.put_u64(bag.buf, info.field(b'chunk_pos').value_pos, len(bag.buf) + 1)
    return r'chunk info 3 of \d+ \(at byte %d\) points to byte %d, outside the chunks' % (
        info.pos, len(bag.buf) + 1)


def chunk_pos_at_an_index_record(bag):
    info = bag.layout.chunk_infos[0]
    chunk = bag.layout.chunks[0]
    surgery.put_u64(bag.buf, info.field(b'chunk_pos').value_pos, chunk.end)
    return r'chunk info 1 of \d+ \(at byte %d\) points to byte %d, where a record of op 4 is, ' \
           r'not a chunk' % (info.pos, chunk.end)


def file_cut_in_the_chunks(bag):
    del bag.buf[bag.layout.chunks[3].pos + 100:]
    return r'is cut short: its index should start at byte %d, but the file ends at byte %d' % (
        bag.layout.index_pos, bag.layout.chunks[3].pos + 100)


def chunk_info_count_off(bag):
    info = bag.layout.chunk_infos[0]
    data = bytes(bag.buf[info.data_pos:info.end])
    pairs = list(struct.iter_unpack('<II', data))
    index = next(i for i, (conn, _) in enumerate(pairs) if conn == bag.conn_id())
    surgery.put_u32(bag.buf, info.data_pos + 8 * index + 4, pairs[index][1] + 1)
    return r'the chunk at byte %d holds %d messages on connection %d \(/turtle1/pose\), but ' \
           r'its chunk info says %d' % (bag.layout.chunks[0].pos, pairs[index][1],
                                        bag.conn_id(), pairs[index][1] + 1)


def chunk_info_end_time_early(bag):
    number, info = next((n, info) for n, info in enumerate(bag.layout.chunk_infos)
                        if bag.conn_id() in dict(struct.iter_unpack(
                            '<II', bytes(bag.buf[info.data_pos:info.end]))))
    chunk = bag.layout.chunks[number]
    value_pos = info.field(b'end_time').value_pos
    bag.buf[value_pos:value_pos + 8] = info.field(b'start_time').value
    return r'the chunk at byte %d holds messages from [\d.]+ s to [\d.]+ s, outside the ' \
           r'[\d.]+ s to [\d.]+ s its chunk info says' % chunk.pos


def chunk_info_counts_unknown_connection(bag):
    info = bag.layout.chunk_infos[0]
    surgery.put_u32(bag.buf, info.data_pos, 77)
    return r'chunk info 1 of \d+ \(at byte %d\) counts messages on connection 77, which the ' \
           r'index does not declare' % info.pos


def message_of_an_unknown_connection(bag):
    chunk, record = bag.chaser_message()
    surgery.put_u32(bag.buf, record.field(b'conn').value_pos, 77)
    return r'the message %s names connection 77, which the bag does not declare' % (
        at(chunk, record))


def message_of_an_unknown_op(bag):
    chunk, record = bag.chaser_message()
    bag.buf[record.field(b'op').value_pos] = 9
    return r'the record %s is of op 9, which a chunk cannot hold' % at(chunk, record)


def message_nanoseconds(bag):
    chunk, record = bag.chaser_message()
    surgery.put_u32(bag.buf, record.field(b'time').value_pos + 4, 1500000000)
    return r'the message %s has a time of 1500000000 nanoseconds' % at(chunk, record)


# The version line ------------------------------------------------------------------------

def version(line):
    def damage(bag):
        bag.buf[:13] = line
        if line.startswith(b'#ROSBAG V'):
            return r'is a version %s bag; this package reads version 2\.0 bags' % re.escape(
                line[9:12].decode())
        return r'is not a bag file: it does not start with the line "#ROSBAG V2\.0"'
    return damage


CASES = [
    # (kind of damage, compressions, damage)
    ('message record without conn', ['none'], message_without(b'conn')),
    ('message record without time', ['none'], message_without(b'time')),
    ('message record without op', ['none'], message_without(b'op')),
    ('chunk record without compression', ['none', 'bz2'], chunk_header_without(b'compression')),
    ('chunk record without size', ['none', 'lz4'], chunk_header_without(b'size')),
    ('file header without index_pos', ['none'], file_header_without(b'index_pos')),
    ('file header without conn_count', ['bz2'], file_header_without(b'conn_count')),
    ('file header without chunk_count', ['lz4'], file_header_without(b'chunk_count')),
    ('chunk info without chunk_pos', ['none'], chunk_info_without(b'chunk_pos')),
    ('chunk info without end_time', ['lz4'], chunk_info_without(b'end_time')),
    ('chunk info without count', ['bz2'], chunk_info_without(b'count')),
    ('chunk info without ver', ['none'], chunk_info_without(b'ver')),
    ('connection record without conn', ['none'], connection_record_without(b'conn')),
    ('message conn of 3 bytes', ['none'], message_field_sized(b'conn', 3)),
    ('message conn of 5 bytes', ['none'], message_field_sized(b'conn', 5)),
    ('message time of 7 bytes', ['none'], message_field_sized(b'time', 7)),
    ('message op of 2 bytes', ['none'], message_field_sized(b'op', 2)),
    ('chunk size of 3 bytes', ['none', 'bz2'], chunk_size_field_of(3)),
    ('file header index_pos of 4 bytes', ['none', 'lz4'], file_header_index_pos_of(4)),
    ('chunk info start_time of 9 bytes', ['none'], chunk_info_time_of(9)),
    ('connection conn of 5 bytes', ['bz2'], connection_conn_of(5)),
    ('message data length past its chunk', ['none'], message_data_length_past_chunk),
    ('message header length past its chunk', ['none'], message_header_length_past_chunk),
    ('header field length past its header', ['none'], field_length_past_header),
    ('chunk data length past the index', ['none', 'bz2', 'lz4'], chunk_data_past_index),
    ('connection data length past the file', ['none'], connection_data_past_file),
    ('file header length past the file', ['lz4'], file_header_length_past_file),
    ('chunk data that does not decompress', ['bz2', 'lz4'], chunk_data_overwritten),
    ('chunk size one too many', ['none', 'bz2', 'lz4'], chunk_size_off_by(1)),
    ('chunk size one too few', ['bz2', 'lz4'], chunk_size_off_by(-1)),
    ('chunk of an unknown compression', ['bz2'], chunk_unknown_compression),
    ('connection without topic', ['none', 'lz4'], connection_record_without(b'topic')),
    ('connection without type', ['none'], connection_header_without(b'type')),
    ('connection without md5sum', ['bz2'], connection_header_without(b'md5sum')),
    ('connection without message_definition', ['none'],
     connection_header_without(b'message_definition')),
    ('definition that does not parse', ['none', 'bz2'], definition_not_parsing),
    ('md5sum that does not match the definition', ['lz4'], md5sum_not_matching),
    ('index_pos past the file', ['none', 'bz2'], index_pos_past_file),
    ('index_pos inside the file header', ['none'], index_pos_in_file_header),
    ('index_pos into a chunk', ['none'], index_pos_into_a_chunk),
    ('chunk info past the file', ['none', 'lz4'], chunk_pos_past_file),
    ('chunk info at an index data record', ['none'], chunk_pos_at_an_index_record),
    ('file cut in the chunks', ['none', 'bz2', 'lz4'], file_cut_in_the_chunks),
    ('chunk info count off by one', ['none', 'lz4'], chunk_info_count_off),
    ('chunk info end time too early', ['none', 'bz2'], chunk_info_end_time_early),
    ('chunk info of an unknown connection', ['none'], chunk_info_counts_unknown_connection),
    ('message of an unknown connection', ['none'], message_of_an_unknown_connection),
    ('record of an unknown op in a chunk', ['none'], message_of_an_unknown_op),
    ('message time with 1.5e9 nanoseconds', ['none'], message_nanoseconds),
    ('bag version 1.2', ['none'], version(b'#ROSBAG V1.2\n')),
    ('bag version 3.0', ['lz4'], version(b'#ROSBAG V3.0\n')),
    ('not a version line', ['none'], version(b'#ROSBAX V2.0\n')),
]


def assert_refused(run, bag_path, pattern):
    """Exit status 1, one line naming the bag that matches pattern, no output left behind."""
    assert run.traceback is None, run.traceback
    assert not run.timed_out
    assert run.status == 1, (run.status, run.stderr)
    lines = run.stderr.splitlines()
    assert len(lines) == 1, run.stderr
    assert lines[0].startswith('process_turtle_chase.py: error: %s' % bag_path), lines[0]
    assert re.search(pattern, lines[0]), (pattern, lines[0])
    assert run.stdout == ''
    directory = os.path.dirname(bag_path)
    assert sorted(os.listdir(directory)) == [os.path.basename(bag_path)]
