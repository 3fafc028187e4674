"""Damage bags on purpose: build a valid bag with rosbag, find its records, change one field.

Test plumbing for the damaged-bag tests and the fuzz driver (test/bagfuzz.py). The record
walker here is written from the bag format 2.0 spec on its own (it shares no code with the
package's reader), and positions of chunks and the index come from rosbag itself.
"""
import os
import signal
import struct
import traceback
from typing import List, NamedTuple, Optional

import genpy
import rosbag

from lab3_0036465831.standins import chase_recording
from lab3_testing import in_process
from lab3_testing.paths import REPO

TOP = REPO
SCRIPT = os.path.join(TOP, 'scripts', 'process_turtle_chase.py')
TARGET_TOPIC = '/turtle2/pose'


# Building bags ---------------------------------------------------------------------------

def write_chase_bag(path: str, compression: str = 'none', seconds: float = 6.0,
                    chunk_threshold: int = 8192, seed: int = 3) -> str:
    """Write a Lab 2 style chase (turtle1 chasing turtle2) with small chunks; return path."""
    headers = {}
    with rosbag.Bag(path, 'w', compression=compression, chunk_threshold=chunk_threshold) as bag:
        for record in chase_recording.simulate_chase('second_turtle', seed, seconds):
            header = headers.setdefault(record.topic, {
                'topic': record.topic, 'type': record.datatype, 'md5sum': record.md5sum,
                'message_definition': record.pytype._full_text, 'callerid': '/recorder',
                'latching': '0'})
            bag.write(record.topic, (record.datatype, record.data, record.md5sum, record.pytype),
                      genpy.Time(*divmod(record.time_ns, 10**9)), raw=True,
                      connection_header=header)
    return path


# Finding records ---------------------------------------------------------------------------

class Field(NamedTuple):
    """A header field: its name, value, and the offsets of its length and of its value."""

    name: bytes
    value: bytes
    pos: int
    value_pos: int


class Record(NamedTuple):
    """A record: where it starts, its header fields, where its data is and how long."""

    pos: int
    header_length: int
    fields: List[Field]
    data_pos: int
    data_length: int

    @property
    def end(self) -> int:
        return self.data_pos + self.data_length

    def field(self, name: bytes) -> Field:
        return next(field for field in self.fields if field.name == name)

    @property
    def op(self) -> int:
        return self.field(b'op').value[0]


def read_fields(buf, start: int, end: int) -> List[Field]:
    """Read the ``name=value`` fields of a header in buf[start:end]."""
    fields = []
    position = start
    while position < end:
        (length,) = struct.unpack_from('<I', buf, position)
        text = bytes(buf[position + 4:position + 4 + length])
        name, _, value = text.partition(b'=')
        fields.append(Field(name, value, position, position + 4 + len(name) + 1))
        position += 4 + length
    return fields


def read_record(buf, pos: int) -> Record:
    """Read the record at ``pos`` of ``buf`` (a valid one)."""
    (header_length,) = struct.unpack_from('<I', buf, pos)
    fields = read_fields(buf, pos + 4, pos + 4 + header_length)
    data_pos = pos + 8 + header_length
    (data_length,) = struct.unpack_from('<I', buf, data_pos - 4)
    return Record(pos, header_length, fields, data_pos, data_length)


def data_fields(buf, record: Record) -> List[Field]:
    """The fields of a connection record's data (its connection header)."""
    return read_fields(buf, record.data_pos, record.end)


def complete_records(buf, start: int):
    """Yield the records from ``start`` on, up to the first one the end of buf cuts off."""
    while start + 8 <= len(buf):
        try:
            record = read_record(buf, start)
        except struct.error:
            return
        if record.end > len(buf):
            return
        yield record
        start = record.end


def records(buf, start: int, end: int) -> List[Record]:
    """Read the records that tile buf[start:end]."""
    found = []
    while start < end:
        record = read_record(buf, start)
        found.append(record)
        start = record.end
    return found


class Layout(NamedTuple):
    """Where a bag's parts are, as rosbag reads them."""

    file_header: Record
    index_pos: int
    chunks: List[Record]
    connections: List[Record]
    chunk_infos: List[Record]


def layout(path: str) -> Layout:
    """Find a valid bag's file header, chunks, index connection records and chunk infos."""
    with rosbag.Bag(path) as bag:
        index_pos = bag._index_data_pos
        chunk_positions = [chunk.pos for chunk in bag._chunks]
        connection_count = len(bag._connections)
    with open(path, 'rb') as f:
        buf = f.read()
    file_header = read_record(buf, len(b'#ROSBAG V2.0\n'))
    tail = records(buf, index_pos, len(buf))
    return Layout(file_header, index_pos, [read_record(buf, pos) for pos in chunk_positions],
                  tail[:connection_count], tail[connection_count:])


def chunk_records(buf, chunk: Record) -> List[Record]:
    """The records inside an uncompressed chunk, with file offsets."""
    return records(buf, chunk.data_pos, chunk.end)


def message_records(buf, chunk: Record) -> List[Record]:
    return [record for record in chunk_records(buf, chunk) if record.op == 2]


# Changing them -----------------------------------------------------------------------------

def put_u32(buf: bytearray, pos: int, value: int) -> None:
    struct.pack_into('<I', buf, pos, value)


def put_u64(buf: bytearray, pos: int, value: int) -> None:
    struct.pack_into('<Q', buf, pos, value)


def rename_field(buf: bytearray, record: Record, name: bytes, new_name: bytes) -> None:
    """Give a header field another name of the same length: the record lacks ``name``."""
    assert len(new_name) == len(name)
    field = record.field(name)
    buf[field.pos + 4:field.pos + 4 + len(name)] = new_name


def encode_fields(fields) -> bytes:
    return b''.join(struct.pack('<I', len(name) + 1 + len(value)) + name + b'=' + value
                    for name, value in fields)


def encode_record(fields, data: bytes) -> bytes:
    """A whole record: its header of ``fields`` (name, value) and its data."""
    header = encode_fields(fields)
    return struct.pack('<I', len(header)) + header + struct.pack('<I', len(data)) + data


def rewrite_record(buf: bytearray, record: Record, fields, data: bytes,
                   keep_size: bool = True) -> None:
    """Replace a record with one of the given header fields and data.

    With ``keep_size`` the new record must take the same bytes as the old one, so that
    nothing after it moves (what points into the file stays right).
    """
    new = encode_record(fields, data)
    if keep_size:
        assert len(new) == record.end - record.pos, (len(new), record.end - record.pos)
    buf[record.pos:record.end] = new


def reshape_message_header(buf: bytearray, record: Record, fields) -> None:
    """Give a message record other header fields; its data absorbs the change in size."""
    header = encode_fields(fields)
    data = bytes(buf[record.data_pos:record.end])
    grow = len(header) - record.header_length
    data = data[:len(data) - grow] if grow > 0 else data + b'\0' * -grow
    rewrite_record(buf, record, fields, data)


def fields_of(record: Record) -> list:
    return [(field.name, field.value) for field in record.fields]


def drop_index(buf: bytearray, bag_layout: Layout) -> bytearray:
    """What a killed Python recorder leaves: the chunks, no index, index_pos 0."""
    cut = bytearray(buf[:bag_layout.index_pos])
    put_u64(cut, bag_layout.file_header.field(b'index_pos').value_pos, 0)
    return cut


def leave_last_chunk_open(buf: bytearray, bag_layout: Layout) -> bytearray:
    """What a killed ``rosbag record`` leaves: its last (uncompressed) chunk still open.

    The C++ recorder writes a chunk's header with size 0 and its records after it as they
    come; it writes the sizes, the chunk's index and the bag's index only when it closes them.
    """
    chunk = bag_layout.chunks[-1]
    cut = drop_index(buf, bag_layout)[:chunk.end]
    put_u32(cut, chunk.field(b'size').value_pos, 0)
    put_u32(cut, chunk.data_pos - 4, 0)
    return cut


# Running process_turtle_chase.py in this process -------------------------------------------

#: What rosbag itself prints on stderr while it reads (a definition that does not match its
#: md5sum or does not parse): the library's own warnings, allowed beside a command's lines.
ROSBAG_WARNINGS = ('WARNING: For type [', '  Try: "rosrun rosbag fix_msg_defs.py')


def command_lines(stderr: str) -> List[str]:
    """The lines of ``stderr`` that are not rosbag's own warnings."""
    return [line for line in stderr.splitlines() if not line.startswith(ROSBAG_WARNINGS)]


class Run(NamedTuple):
    """What one run of a command's main() did."""

    status: Optional[int]
    stdout: str
    stderr: str
    traceback: Optional[str]
    timed_out: bool


class _Timeout(BaseException):
    pass


def _on_alarm(signum, frame):
    raise _Timeout()


def run_main(main, argv, timeout: float = 30.0) -> Run:
    """Call ``main(argv)`` as in_process.run_main does (stdout and stderr captured, argparse's
    exit the status), with a deadline (SIGALRM) and any exception kept as its traceback."""
    trace, timed_out = None, False

    def guarded(args):
        nonlocal trace, timed_out
        try:
            return main(args)
        except _Timeout:
            timed_out = True
        except SystemExit:
            raise
        except BaseException:  # what the fuzz test counts: anything that escapes main()
            trace = traceback.format_exc()
        return None

    previous = signal.signal(signal.SIGALRM, _on_alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        done = in_process.run_main(guarded, argv)
    except _Timeout:  # the deadline, past main() itself
        done, timed_out = None, True
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    if done is None:
        return Run(None, '', '', trace, timed_out)
    status = None if trace is not None or timed_out else done.returncode
    return Run(status, done.stdout, done.stderr, trace, timed_out)
