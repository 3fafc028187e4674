"""Ways a bag's records can be malformed, each damage made at its known offset.

Test plumbing for the damaged-bag tests (test/unit/ros_io/test_bag_damage.py): ``Bag``
writes a valid chase bag with rosbag and finds its records (with bagsurgery's own record
walker); each damage maker changes exactly one thing in ``bag.buf``. ``CASES`` lists them
with what rosbag, the package's bag reader, must make of each:

- ``READ``: the messages cannot be read (a message record without a field it needs, a
  chunk that does not decompress): one line saying rosbag cannot read the bag, and why.
- ``INDEX``: the index cannot be read (damage to the file header, the connection or chunk
  info records, a file cut short): one line pointing to bag_recover.py.
- ``EITHER``: damage to what rosbag does not need (a redundant size or count): either
  refused in one line, or processed into a whole processed bag.
"""
import os
import re
import struct

from lab3_0036465831.standins import chase_recording

from lab3_testing import bagsurgery as surgery

CHASER = b'/turtle1/pose'
READ = r'cannot read bag %s: \S'
INDEX = r'%s has no index that rosbag can read .*: bag_recover\.py '
EITHER = None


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


# A record header without a field it needs ------------------------------------------------

def message_without(name):
    def damage(bag):
        chunk, record = bag.chaser_message()
        surgery.rename_field(bag.buf, record, name, b'x' * len(name))
    return damage


def chunk_header_without(name):
    def damage(bag):
        chunk = bag.layout.chunks[0]
        surgery.rename_field(bag.buf, chunk, name, b'x' * len(name))
    return damage


def file_header_without(name):
    def damage(bag):
        surgery.rename_field(bag.buf, bag.layout.file_header, name, b'x' * len(name))
    return damage


def chunk_info_without(name):
    def damage(bag):
        info = bag.layout.chunk_infos[1]
        surgery.rename_field(bag.buf, info, name, b'x' * len(name))
    return damage


def connection_record_without(name):
    def damage(bag):
        record = bag.connection()
        surgery.rename_field(bag.buf, record, name, b'x' * len(name))
    return damage


def connection_header_without(name):
    def damage(bag):
        record = bag.connection()
        inner = surgery.data_fields(bag.buf, record)
        field = next(f for f in inner if f.name == name)
        bag.buf[field.pos + 4:field.pos + 4 + len(name)] = b'x' * len(name)
    return damage


# A value of the wrong size ---------------------------------------------------------------

def message_field_sized(name, size):
    def damage(bag):
        chunk, record = bag.chaser_message()
        fields = [(n, (v * 3)[:size] if n == name else v) for n, v in surgery.fields_of(record)]
        surgery.reshape_message_header(bag.buf, record, fields)
    return damage


def chunk_size_field_of(size):
    def damage(bag):
        chunk = bag.layout.chunks[0]
        fields = [(n, v[:size] if n == b'size' else v) for n, v in surgery.fields_of(chunk)]
        data = bytes(bag.buf[chunk.data_pos:chunk.end]) + b'\0' * (4 - size)
        surgery.rewrite_record(bag.buf, chunk, fields, data)
    return damage


def file_header_index_pos_of(size):
    def damage(bag):
        record = bag.layout.file_header
        fields = [(n, v[:size] if n == b'index_pos' else v)
                  for n, v in surgery.fields_of(record)]
        data = b' ' * (record.data_length + 8 - size)
        surgery.rewrite_record(bag.buf, record, fields, data)
    return damage


def chunk_info_time_of(size):
    def damage(bag):
        info = bag.layout.chunk_infos[0]
        fields = [(n, (v + v)[:size] if n == b'start_time' else v)
                  for n, v in surgery.fields_of(info)]
        data = bytes(bag.buf[info.data_pos:info.end])
        surgery.rewrite_record(bag.buf, info, fields, data, keep_size=False)
    return damage


def connection_conn_of(size):
    def damage(bag):
        record = bag.connection()
        fields = [(n, (v + v)[:size] if n == b'conn' else v)
                  for n, v in surgery.fields_of(record)]
        data = bytes(bag.buf[record.data_pos:record.end])
        surgery.rewrite_record(bag.buf, record, fields, data, keep_size=False)
    return damage


# A length that runs past its chunk or the file -------------------------------------------

def message_data_length_past_chunk(bag):
    chunk, record = bag.chaser_message()
    surgery.put_u32(bag.buf, record.data_pos - 4, chunk.end - record.data_pos + 1)


def message_header_length_past_chunk(bag):
    chunk, record = bag.chaser_message()
    surgery.put_u32(bag.buf, record.pos, chunk.end - record.pos)


def field_length_past_header(bag):
    chunk, record = bag.chaser_message()
    field = record.field(b'conn')
    surgery.put_u32(bag.buf, field.pos, 200)


def chunk_data_past_index(bag):
    chunk = bag.layout.chunks[-1]
    surgery.put_u32(bag.buf, chunk.data_pos - 4, len(bag.buf))


def connection_data_past_file(bag):
    record = bag.layout.connections[-1]
    surgery.put_u32(bag.buf, record.data_pos - 4, len(bag.buf))


def file_header_length_past_file(bag):
    surgery.put_u32(bag.buf, 13, len(bag.buf))


# Chunk data that does not decompress, or to the wrong size -------------------------------

def chunk_data_overwritten(bag):
    chunk = bag.layout.chunks[0]
    middle = chunk.data_pos + chunk.data_length // 2
    bag.buf[middle:middle + 64] = bytes(range(64))


def chunk_size_off_by(delta):
    def damage(bag):
        chunk = bag.layout.chunks[0]
        field = chunk.field(b'size')
        size = struct.unpack('<I', field.value)[0]
        surgery.put_u32(bag.buf, field.value_pos, size + delta)
    return damage


def chunk_unknown_compression(bag):
    chunk = bag.layout.chunks[0]
    field = chunk.field(b'compression')
    bag.buf[field.value_pos:field.value_pos + 1] = b'Z'


# Connection records ----------------------------------------------------------------------

def definition_not_parsing(bag):
    record = bag.connection()
    text = bytes(bag.buf[record.data_pos:record.end])
    start = record.data_pos + text.index(b'float32 x')
    bag.buf[start:start + 9] = b'flxat32 x'


def md5sum_not_matching(bag):
    record = bag.connection()
    text = bytes(bag.buf[record.data_pos:record.end])
    start = record.data_pos + text.index(chase_recording.POSE_MD5SUM.encode())
    bag.buf[start:start + 4] = b'0000'


# Pointers past the file, into the wrong place, and chunk infos that disagree -------------

def index_pos_past_file(bag):
    field = bag.layout.file_header.field(b'index_pos')
    surgery.put_u64(bag.buf, field.value_pos, len(bag.buf) + 10)


def index_pos_in_file_header(bag):
    surgery.put_u64(bag.buf, bag.layout.file_header.field(b'index_pos').value_pos, 100)


def index_pos_into_a_chunk(bag):
    chunk, record = bag.chaser_message()
    surgery.put_u64(bag.buf, bag.layout.file_header.field(b'index_pos').value_pos, record.pos)


def chunk_pos_past_file(bag):
    info = bag.layout.chunk_infos[2]
    surgery.put_u64(bag.buf, info.field(b'chunk_pos').value_pos, len(bag.buf) + 1)


def chunk_pos_at_an_index_record(bag):
    info = bag.layout.chunk_infos[0]
    chunk = bag.layout.chunks[0]
    surgery.put_u64(bag.buf, info.field(b'chunk_pos').value_pos, chunk.end)


def file_cut_in_the_chunks(bag):
    del bag.buf[bag.layout.chunks[3].pos + 100:]


def chunk_info_count_off(bag):
    info = bag.layout.chunk_infos[0]
    data = bytes(bag.buf[info.data_pos:info.end])
    pairs = list(struct.iter_unpack('<II', data))
    index = next(i for i, (conn, _) in enumerate(pairs) if conn == bag.conn_id())
    surgery.put_u32(bag.buf, info.data_pos + 8 * index + 4, pairs[index][1] + 1)


def chunk_info_end_time_early(bag):
    info = next(info for info in bag.layout.chunk_infos
                if bag.conn_id() in dict(struct.iter_unpack(
                    '<II', bytes(bag.buf[info.data_pos:info.end]))))
    value_pos = info.field(b'end_time').value_pos
    bag.buf[value_pos:value_pos + 8] = info.field(b'start_time').value


def chunk_info_counts_unknown_connection(bag):
    info = bag.layout.chunk_infos[0]
    surgery.put_u32(bag.buf, info.data_pos, 77)


def message_of_an_unknown_connection(bag):
    chunk, record = bag.chaser_message()
    surgery.put_u32(bag.buf, record.field(b'conn').value_pos, 77)


def message_of_an_unknown_op(bag):
    chunk, record = bag.chaser_message()
    bag.buf[record.field(b'op').value_pos] = 9


def message_nanoseconds(bag):
    chunk, record = bag.chaser_message()
    surgery.put_u32(bag.buf, record.field(b'time').value_pos + 4, 1500000000)


# The version line ------------------------------------------------------------------------

def version(line):
    def damage(bag):
        bag.buf[:13] = line
    return damage


CASES = [
    # (kind of damage, what rosbag must make of it, compressions, damage)
    ('message record without conn', READ, ['none'], message_without(b'conn')),
    ('message record without time', READ, ['none'], message_without(b'time')),
    ('message record without op', READ, ['none'], message_without(b'op')),
    ('chunk record without compression', INDEX, ['none', 'bz2'],
     chunk_header_without(b'compression')),
    ('chunk record without size', INDEX, ['none', 'lz4'], chunk_header_without(b'size')),
    ('file header without index_pos', INDEX, ['none'], file_header_without(b'index_pos')),
    ('file header without conn_count', INDEX, ['bz2'], file_header_without(b'conn_count')),
    ('file header without chunk_count', INDEX, ['lz4'], file_header_without(b'chunk_count')),
    ('chunk info without chunk_pos', INDEX, ['none'], chunk_info_without(b'chunk_pos')),
    ('chunk info without end_time', INDEX, ['lz4'], chunk_info_without(b'end_time')),
    ('chunk info without count', INDEX, ['bz2'], chunk_info_without(b'count')),
    ('chunk info without ver', INDEX, ['none'], chunk_info_without(b'ver')),
    ('connection record without conn', INDEX, ['none'], connection_record_without(b'conn')),
    ('message conn of 3 bytes', READ, ['none'], message_field_sized(b'conn', 3)),
    ('message conn of 5 bytes', READ, ['none'], message_field_sized(b'conn', 5)),
    ('message time of 7 bytes', READ, ['none'], message_field_sized(b'time', 7)),
    ('message op of 2 bytes', READ, ['none'], message_field_sized(b'op', 2)),
    ('chunk size of 3 bytes', INDEX, ['none', 'bz2'], chunk_size_field_of(3)),
    ('file header index_pos of 4 bytes', INDEX, ['none', 'lz4'], file_header_index_pos_of(4)),
    ('chunk info start_time of 9 bytes', INDEX, ['none'], chunk_info_time_of(9)),
    ('connection conn of 5 bytes', INDEX, ['bz2'], connection_conn_of(5)),
    ('message data length past its chunk', READ, ['none'], message_data_length_past_chunk),
    ('message header length past its chunk', READ, ['none'], message_header_length_past_chunk),
    ('header field length past its header', READ, ['none'], field_length_past_header),
    ('chunk data length past the index', INDEX, ['none', 'bz2', 'lz4'], chunk_data_past_index),
    ('connection data length past the file', INDEX, ['none'], connection_data_past_file),
    ('file header length past the file', INDEX, ['lz4'], file_header_length_past_file),
    ('chunk data that does not decompress', READ, ['bz2', 'lz4'], chunk_data_overwritten),
    ('chunk size one too many', EITHER, ['none', 'bz2', 'lz4'], chunk_size_off_by(1)),
    ('chunk size one too few', EITHER, ['bz2', 'lz4'], chunk_size_off_by(-1)),
    ('chunk of an unknown compression', READ, ['bz2'], chunk_unknown_compression),
    ('connection without topic', INDEX, ['none', 'lz4'], connection_record_without(b'topic')),
    ('connection without type', INDEX, ['none'], connection_header_without(b'type')),
    ('connection without md5sum', INDEX, ['bz2'], connection_header_without(b'md5sum')),
    ('connection without message_definition', INDEX, ['none'],
     connection_header_without(b'message_definition')),
    ('definition that does not parse', EITHER, ['none', 'bz2'], definition_not_parsing),
    ('md5sum that does not match the definition', EITHER, ['lz4'], md5sum_not_matching),
    ('index_pos past the file', INDEX, ['none', 'bz2'], index_pos_past_file),
    ('index_pos inside the file header', INDEX, ['none'], index_pos_in_file_header),
    ('index_pos into a chunk', INDEX, ['none'], index_pos_into_a_chunk),
    ('chunk info past the file', INDEX, ['none', 'lz4'], chunk_pos_past_file),
    ('chunk info at an index data record', INDEX, ['none'], chunk_pos_at_an_index_record),
    ('file cut in the chunks', INDEX, ['none', 'bz2', 'lz4'], file_cut_in_the_chunks),
    ('chunk info count off by one', EITHER, ['none', 'lz4'], chunk_info_count_off),
    ('chunk info end time too early', EITHER, ['none', 'bz2'], chunk_info_end_time_early),
    ('chunk info of an unknown connection', EITHER, ['none'],
     chunk_info_counts_unknown_connection),
    ('message of an unknown connection', READ, ['none'], message_of_an_unknown_connection),
    ('record of an unknown op in a chunk', READ, ['none'], message_of_an_unknown_op),
    ('message time with 1.5e9 nanoseconds', EITHER, ['none'], message_nanoseconds),
    ('bag version 1.2', INDEX, ['none'], version(b'#ROSBAG V1.2\n')),
    ('bag version 3.0', READ, ['lz4'], version(b'#ROSBAG V3.0\n')),
    ('not a version line', EITHER, ['none'], version(b'#ROSBAX V2.0\n')),
]


def assert_refused(run, bag_path, pattern):
    """Exit status 1, one line naming the bag that matches pattern, no output left behind.

    ``pattern`` has a ``%s`` for the bag's path.
    """
    assert run.traceback is None, run.traceback
    assert not run.timed_out
    assert run.status == 1, (run.status, run.stderr)
    lines = run.stderr.splitlines()
    assert len(lines) == 1, run.stderr
    assert lines[0].startswith('process_turtle_chase.py: error: '), lines[0]
    assert re.search(pattern % re.escape(bag_path), lines[0]), (pattern, lines[0])
    assert run.stdout == ''
    directory = os.path.dirname(bag_path)
    assert sorted(os.listdir(directory)) == [os.path.basename(bag_path)]
