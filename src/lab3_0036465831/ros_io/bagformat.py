"""The ROS bag format 2.0, read with a check at every step (no rosbag, no rospy).

A bag is the line ``#ROSBAG V2.0`` and a sequence of records. A record is a header (a
uint32 length, then fields ``uint32 length, name=value``) and data (a uint32 length, then
bytes). The file header record (op 3) says where the index starts (``index_pos``) and how
many connection and chunk info records it holds. Chunk records (op 5) hold message data
records (op 2: ``conn``, ``time``, the serialized message) and connection records (op 7),
uncompressed, bz2 or lz4; each chunk is followed by index data records (op 4). The index
holds a connection record per connection (``conn``, ``topic``; its data another header
with ``type``, ``md5sum``, ``message_definition``) and a chunk info record (op 6) per
chunk (its position, start and end time, messages per connection).

This module reads the version line, the file header and the index, or, for a bag without
one, finds its chunks; records are read by :mod:`~lab3_0036465831.ros_io.bagrecord` and
chunks by :mod:`~lab3_0036465831.ros_io.bagchunk`. Every length, position, field and count
is checked before it is used, so a damaged file gives a ``Lab3Error`` that says what is
wrong and at which byte, never a traceback, a hang or a huge allocation. A bag whose index
was never written (its recorder was killed) is read from its chunks instead;
``BagIndex.recovery`` then says how much was readable.
"""
import re
import struct
from typing import Dict, List, NamedTuple, Optional, Tuple

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io.bagchunk import COMPRESSIONS, Chunk, parse_chunk, read_chunk
from lab3_0036465831.ros_io.bagrecord import (OP_CHUNK, OP_CHUNK_INFO, OP_CONNECTION,
                                              OP_FILE_HEADER, OP_INDEX_DATA, Connection,
                                              Incomplete, connection_record, damaged,
                                              expect_record, field_text, field_time_ns,
                                              field_u8, field_u32, field_u64,
                                              read_record_header, record_header)

VERSION_LINE = b'#ROSBAG V2.0\n'
#: The one encryption rosbag knows; any other ``encryptor`` value means none, as in rosbag.
AES_ENCRYPTOR = 'rosbag/AesCbcEncryptor'
_VERSION_PATTERN = re.compile(rb'#ROS(BAG|RECORD) V(\d+)\.(\d+)\r?\n')


class Recovery(NamedTuple):
    """What was read of a bag without an index.

    Attributes:
        messages: the messages read; ``chunks`` the chunks that held them.
        first_ns, last_ns: the earliest and latest record time read.
        tail_pos: where the unreadable end of the file starts (the file size if none);
            for a compressed chunk left open, where that chunk starts.
        size: the file's size.
        open_compression: the compression of the chunk the recorder left open, if it was
            compressed (its data is read as far as it decompresses); else None.
        open_messages: the messages read from that compressed chunk.
    """

    messages: int
    chunks: int
    first_ns: int
    last_ns: int
    tail_pos: int
    size: int
    open_compression: Optional[str]
    open_messages: int

    def describe(self, path: str) -> str:
        """Say, in one line, that the bag has no index and how much of it was read."""
        text = ('%s has no index (its recorder was stopped before it closed the bag): read '
                '%d messages in %d chunk%s, %.2f s of recording'
                % (path, self.messages, self.chunks, '' if self.chunks == 1 else 's',
                   (self.last_ns - self.first_ns) / 1e9))
        if self.open_compression is not None:
            return text + ('; the %s chunk it left open, at byte %d, gave %d of them, what '
                           'decompresses of it' % (self.open_compression, self.tail_pos,
                                                   self.open_messages))
        if self.tail_pos < self.size:
            return text + ('; the last %d bytes, from byte %d, hold no complete record and '
                           'were left out' % (self.size - self.tail_pos, self.tail_pos))
        return text + '; every record in it is complete'


class BagIndex(NamedTuple):
    """A bag's connections (id -> Connection, in file order) and chunks (in file order).

    ``recovery`` is None for an indexed bag; for one without an index, what was read.
    """

    size: int
    connections: Dict[int, Connection]
    chunks: List[Chunk]
    recovery: Optional[Recovery]


def _check_version(f, path: str) -> int:
    """Check the version line; return the offset after it."""
    head = f.read(64)
    if head.startswith(VERSION_LINE):
        return len(VERSION_LINE)
    match = _VERSION_PATTERN.match(head)
    if match is not None:
        raise Lab3Error('%s is a version %s.%s bag; this package reads version 2.0 bags, the '
                        'format rosbag writes' % (path, match.group(2).decode(),
                                                  match.group(3).decode()))
    raise Lab3Error('%s is not a bag file: it does not start with the line "#ROSBAG V2.0"'
                    % path)


def read_index(f, path: str) -> BagIndex:
    """Read and check a bag's file header, connections and chunk positions.

    Args:
        f: the bag file, open for binary reading.
        path: its name, for the messages.

    Raises:
        Lab3Error: not a version 2.0 bag, encrypted, cut short, or damaged (the message
            says what is wrong and at which byte).
    """
    f.seek(0, 2)
    size = f.tell()
    f.seek(0)
    if size == 0:
        raise Lab3Error('%s is empty (0 bytes), not a bag file' % path)
    header_pos = _check_version(f, path)
    what = 'the file header at byte %d' % header_pos
    fields, data_pos, data_length = expect_record(
        f, header_pos, size, path, what, 'the end of the file (%d bytes)' % size,
        OP_FILE_HEADER, 'file header')
    index_pos = field_u64(fields, b'index_pos', path, what)
    connection_count = field_u32(fields, b'conn_count', path, what)
    chunk_count = field_u32(fields, b'chunk_count', path, what)
    encryptor = fields.get(b'encryptor')
    if encryptor is not None and encryptor == AES_ENCRYPTOR.encode():
        raise Lab3Error('%s is encrypted (%s); decrypt it first: rosbag decrypt %s'
                        % (path, AES_ENCRYPTOR, path))
    first_record = data_pos + data_length
    if index_pos == 0:
        return _recover(f, path, size, first_record)
    if index_pos > size:
        raise Lab3Error('%s is cut short: its index should start at byte %d, but the file '
                        'ends at byte %d (an incomplete copy, or a full disk?)'
                        % (path, index_pos, size))
    if index_pos < first_record:
        raise damaged(path, "%s: its index_pos (%d) points inside the file header, which "
                      "ends at byte %d" % (what, index_pos, first_record))
    connections, position = _read_connections(f, path, size, index_pos, connection_count)
    chunks = _read_chunks(f, path, size, position, chunk_count, first_record, index_pos,
                          connections)
    used = {conn_id for chunk in chunks for conn_id in chunk.counts}
    # Connections without a message are left out, as rosbag's indexed reader does.
    connections = {conn_id: connection for conn_id, connection in connections.items()
                   if conn_id in used}
    return BagIndex(size, connections, chunks, None)


def _read_connections(f, path: str, size: int, position: int, count: int
                      ) -> Tuple[Dict[int, Connection], int]:
    connections = {}
    for number in range(count):
        what = 'connection record %d of %d (at byte %d)' % (number + 1, count, position)
        fields, data_pos, data_length = expect_record(
            f, position, size, path, what, 'the end of the file (%d bytes)' % size,
            OP_CONNECTION, 'connection record')
        connection = connection_record(path, what, fields, f.read(data_length))
        connections[connection.id] = connection
        position = data_pos + data_length
    return connections, position


def _read_chunks(f, path: str, size: int, position: int, count: int, first_record: int,
                 index_pos: int, connections: dict) -> List[Chunk]:
    chunks = []
    for number in range(count):
        what = 'chunk info %d of %d (at byte %d)' % (number + 1, count, position)
        fields, data_pos, data_length = expect_record(
            f, position, size, path, what, 'the end of the file (%d bytes)' % size,
            OP_CHUNK_INFO, 'chunk info')
        version = field_u32(fields, b'ver', path, what)
        if version != 1:
            raise damaged(path, '%s has version %d; version 1 is the only one' % (what, version))
        chunk_pos = field_u64(fields, b'chunk_pos', path, what)
        start_ns = field_time_ns(fields, b'start_time', path, what)
        end_ns = field_time_ns(fields, b'end_time', path, what)
        pairs = field_u32(fields, b'count', path, what)
        if data_length != 8 * pairs:
            raise damaged(path, '%s lists %d connections in %d bytes of data, not %d'
                          % (what, pairs, data_length, 8 * pairs))
        if start_ns > end_ns:
            raise damaged(path, '%s starts after it ends' % what)
        data = f.read(data_length)
        counts = {}
        for conn_id, messages in struct.iter_unpack('<II', data):
            if conn_id not in connections:
                raise damaged(path, '%s counts messages on connection %d, which the index does '
                              'not declare' % (what, conn_id))
            counts[conn_id] = messages
        if not first_record <= chunk_pos < index_pos:
            raise damaged(path, '%s points to byte %d, outside the chunks (bytes %d to %d)'
                          % (what, chunk_pos, first_record, index_pos))
        if chunks and chunk_pos < chunks[-1].data_pos + chunks[-1].data_size:
            raise damaged(path, '%s points to byte %d, inside the chunk at byte %d'
                          % (what, chunk_pos, chunks[-1].pos))
        chunks.append(_read_chunk_header(f, path, chunk_pos, index_pos, start_ns, end_ns,
                                         counts, what))
        position = data_pos + data_length
    return chunks


def _read_chunk_header(f, path: str, pos: int, limit: int, start_ns: int, end_ns: int,
                       counts: dict, info: str) -> Chunk:
    what = 'the chunk at byte %d' % pos
    fields, data_pos, data_length = record_header(
        f, pos, limit, path, '%s (named by %s)' % (what, info),
        'the start of the index at byte %d' % limit)
    op = field_u8(fields, b'op', path, what)
    if op != OP_CHUNK:
        raise damaged(path, '%s points to byte %d, where a record of op %d is, not a chunk (op 5)'
                      % (info, pos, op))
    compression = field_text(fields, b'compression', path, what)
    if compression not in COMPRESSIONS:
        raise damaged(path, '%s has the unknown compression %r' % (what, compression[:20]))
    size = field_u32(fields, b'size', path, what)
    if compression == 'none' and size != data_length:
        raise damaged(path, '%s is uncompressed and %d bytes long, but its size field says %d'
                      % (what, data_length, size))
    return Chunk(pos, data_pos, data_length, size, compression, start_ns, end_ns, counts)


def _recover(f, path: str, size: int, position: int) -> BagIndex:
    """Find the chunks and connections of a bag whose index was never written.

    What a killed recorder leaves: complete chunks (each followed by its index data
    records), then possibly one chunk the C++ recorder left open (its header says 0 bytes;
    its records run to the end of the file) or a record cut off by the end of the file.
    Reading stops there; a complete record that is wrong is damage, as in any bag.
    """
    connections: Dict[int, Connection] = {}
    chunks = []
    open_compression = None
    open_messages = 0
    while position < size:
        what = 'the record at byte %d' % position
        try:
            fields, data_pos, data_length = read_record_header(f, position, size, path, what)
        except Incomplete:
            break
        if not fields and data_length == 0:
            break  # zeros where the file system had not written the data yet
        op = field_u8(fields, b'op', path, what)
        if op == OP_CHUNK:
            what = 'the chunk at byte %d' % position
            compression = field_text(fields, b'compression', path, what)
            if compression not in COMPRESSIONS:
                raise damaged(path, '%s has the unknown compression %r'
                              % (what, compression[:20]))
            chunk_size = field_u32(fields, b'size', path, what)
            left_open = data_length == 0 and chunk_size == 0
            if left_open:
                data_length = size - data_pos
            chunk = Chunk(position, data_pos, data_length, None if left_open else chunk_size,
                          compression, 0, 0, {})
            data = read_chunk(f, path, chunk)
            # A chunk that is complete in the file must parse to its end, as in any bag.
            contents = parse_chunk(data, path, chunk, {}, {}, {}, connections_out=connections,
                                   tolerate_cut=left_open)
            counts, end = contents.counts, contents.end
            if counts:
                chunks.append(chunk._replace(start_ns=contents.earliest, end_ns=contents.latest,
                                             counts=counts))
            if left_open:
                if compression == 'none':
                    position = data_pos + end
                else:
                    open_compression, open_messages = compression, sum(counts.values())
                break
        elif op == OP_CONNECTION:
            connection = connection_record(path, what, fields, f.read(data_length))
            connections.setdefault(connection.id, connection)
        elif op not in (OP_INDEX_DATA, OP_CHUNK_INFO, OP_FILE_HEADER):
            raise damaged(path, '%s is of op %d, not one a bag holds' % (what, op))
        position = data_pos + data_length
    messages = sum(sum(chunk.counts.values()) for chunk in chunks)
    if messages == 0:
        raise Lab3Error('%s has no index (its recorder was stopped before it closed the bag) '
                        'and no complete message' % path)
    recovery = Recovery(messages, len(chunks), min(chunk.start_ns for chunk in chunks),
                        max(chunk.end_ns for chunk in chunks), min(position, size), size,
                        open_compression, open_messages)
    return BagIndex(size, connections, chunks, recovery)
