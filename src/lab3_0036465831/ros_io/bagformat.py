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

Every length, position, field and count is checked before it is used, so a damaged file
gives a ``Lab3Error`` that says what is wrong and at which byte, never a traceback, a hang
or a huge allocation. A bag whose index was never written (its recorder was killed) is
read from its chunks instead; ``BagIndex.recovery`` then says how much was readable.
"""
import bz2
import re
import struct
from typing import Dict, List, NamedTuple, Optional, Tuple

from lab3_0036465831.errors import Lab3Error

VERSION_LINE = b'#ROSBAG V2.0\n'
OP_MSG_DATA = 2
OP_FILE_HEADER = 3
OP_INDEX_DATA = 4
OP_CHUNK = 5
OP_CHUNK_INFO = 6
OP_CONNECTION = 7
COMPRESSIONS = ('none', 'bz2', 'lz4')
#: The one encryption rosbag knows; any other ``encryptor`` value means none, as in rosbag.
AES_ENCRYPTOR = 'rosbag/AesCbcEncryptor'

_U32 = struct.Struct('<I')
_U64 = struct.Struct('<Q')
_TIME = struct.Struct('<II')
_NSEC = 1000000000
_VERSION_PATTERN = re.compile(rb'#ROS(BAG|RECORD) V(\d+)\.(\d+)\r?\n')
# Message data record headers as rosbag's Python writer lays them out (op, conn, time) and
# as its C++ recorder does (std::map order: conn, op, time): read without a field loop.
_PY_MSG_HEADER = struct.Struct('<I3scI5sII5sII')
_PY_MSG_HEADER_FIELDS = (4, b'op=', b'\x02', 9, b'conn=', 13, b'time=')
_CPP_MSG_HEADER = struct.Struct('<I5sII3scI5sII')
_CPP_MSG_HEADER_FIELDS = (9, b'conn=', 4, b'op=', b'\x02', 13, b'time=')
_MSG_HEADER_LENGTH = 38
_RECOVERY_FEED = 1 << 16


class Connection(NamedTuple):
    """A connection record: one topic with one message type, in the bag ``bag``.

    ``header`` is the whole connection header as rosbag gives it (names to bytes).
    """

    id: int
    topic: str
    datatype: str
    md5sum: str
    msg_def: str
    header: dict
    bag: str


class Chunk(NamedTuple):
    """Where a chunk is and what it holds.

    Attributes:
        pos: the file offset of its chunk record.
        data_pos: the offset of its (compressed) data; ``data_size`` its length.
        size: its uncompressed size; None for the chunk a killed recorder left open.
        compression: 'none', 'bz2' or 'lz4'.
        start_ns, end_ns: the earliest and latest record time in it (ns).
        counts: messages per connection id.
    """

    pos: int
    data_pos: int
    data_size: int
    size: Optional[int]
    compression: str
    start_ns: int
    end_ns: int
    counts: Dict[int, int]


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


def damaged(path: str, text: str) -> Lab3Error:
    """Return the error for a damaged bag: its name, what is wrong and where."""
    return Lab3Error('%s is damaged: %s' % (path, text))


def chunk_place(chunk: Chunk, offset: int) -> str:
    """Say where byte ``offset`` of a chunk's (uncompressed) data is."""
    if chunk.compression == 'none':
        return 'at byte %d (in the chunk at byte %d)' % (chunk.data_pos + offset, chunk.pos)
    return 'at byte %d of the %s chunk at byte %d, decompressed' % (offset, chunk.compression,
                                                                    chunk.pos)


# Record headers -------------------------------------------------------------------------

class _Incomplete(Exception):
    """A record runs past the end of the file: where a cut-off recording ends."""


def _parse_fields(buf: bytes, start: int, end: int, path: str, what: str) -> dict:
    """Parse ``name=value`` fields in buf[start:end]; names to values (both bytes)."""
    fields = {}
    position = start
    while position < end:
        if position + 4 > end:
            raise damaged(path, '%s: a field length at byte %d runs past the end of the header'
                          % (what, position - start))
        (length,) = _U32.unpack_from(buf, position)
        field_end = position + 4 + length
        if field_end > end:
            raise damaged(path, '%s: a field of %d bytes at byte %d runs past the end of the '
                          'header (%d bytes)' % (what, length, position - start, end - start))
        name, equals, value = buf[position + 4:field_end].partition(b'=')
        if not equals:
            raise damaged(path, '%s: the header field at byte %d has no "="'
                          % (what, position - start))
        fields[name] = value
        position = field_end
    return fields


def _field(fields: dict, name: bytes, size: Optional[int], path: str, what: str) -> bytes:
    value = fields.get(name)
    if value is None:
        raise damaged(path, '%s has no %s field' % (what, name.decode()))
    if size is not None and len(value) != size:
        raise damaged(path, '%s: its %s field is %d bytes, not %d'
                      % (what, name.decode(), len(value), size))
    return value


def _u8(fields: dict, name: bytes, path: str, what: str) -> int:
    return _field(fields, name, 1, path, what)[0]


def _u32(fields: dict, name: bytes, path: str, what: str) -> int:
    return _U32.unpack(_field(fields, name, 4, path, what))[0]


def _u64(fields: dict, name: bytes, path: str, what: str) -> int:
    return _U64.unpack(_field(fields, name, 8, path, what))[0]


def _time_ns(fields: dict, name: bytes, path: str, what: str) -> int:
    secs, nsecs = _TIME.unpack(_field(fields, name, 8, path, what))
    if nsecs >= _NSEC:
        raise damaged(path, '%s: its %s field has %d nanoseconds (at most 999999999)'
                      % (what, name.decode(), nsecs))
    return secs * _NSEC + nsecs


def _text(fields: dict, name: bytes, path: str, what: str) -> str:
    value = _field(fields, name, None, path, what)
    try:
        return value.decode('utf-8')
    except UnicodeDecodeError as err:
        raise damaged(path, '%s: its %s field is not UTF-8 text (%s)'
                      % (what, name.decode(), err.reason)) from err


def _read_record_header(f, pos: int, limit: int, path: str, what: str
                        ) -> Tuple[dict, int, int]:
    """Read the header of the record at ``pos``, which must end by ``limit``.

    Returns:
        (its fields, the offset of its data, the data's length).

    Raises:
        _Incomplete: the record runs past ``limit`` (the caller says why that is wrong).
        Lab3Error: a malformed header.
    """
    f.seek(pos)
    head = f.read(4)
    if pos + 4 > limit or len(head) < 4:
        raise _Incomplete()
    (header_length,) = _U32.unpack(head)
    if pos + 8 + header_length > limit:
        raise _Incomplete()
    buf = f.read(header_length + 4)
    if len(buf) < header_length + 4:
        raise _Incomplete()
    fields = _parse_fields(buf, 0, header_length, path, what)
    (data_length,) = _U32.unpack_from(buf, header_length)
    data_pos = pos + 8 + header_length
    if data_pos + data_length > limit:
        raise _Incomplete()
    return fields, data_pos, data_length


def _record_header(f, pos: int, limit: int, path: str, what: str, past: str
                   ) -> Tuple[dict, int, int]:
    """``_read_record_header`` with a record past ``limit`` reported as ``past`` says."""
    try:
        return _read_record_header(f, pos, limit, path, what)
    except _Incomplete:
        raise damaged(path, '%s runs past %s' % (what, past)) from None


def _expect_record(f, pos: int, limit: int, path: str, what: str, past: str, op: int,
                   name: str) -> Tuple[dict, int, int]:
    """``_record_header`` for a record that must be of ``op`` (a ``name``)."""
    fields, data_pos, data_length = _record_header(f, pos, limit, path, what, past)
    found = _u8(fields, b'op', path, what)
    if found != op:
        raise damaged(path, '%s is a record of op %d, not a %s (op %d)'
                      % (what, found, name, op))
    return fields, data_pos, data_length


def _connection(path: str, what: str, fields: dict, data: bytes) -> Connection:
    """Build a connection from a connection record's header fields and data."""
    conn_id = _u32(fields, b'conn', path, what)
    topic = _text(fields, b'topic', path, what)
    header_fields = _parse_fields(data, 0, len(data), path, what + "'s connection header")
    header = {}
    for name, value in header_fields.items():
        try:
            header[name.decode('utf-8')] = value
        except UnicodeDecodeError as err:
            raise damaged(path, "%s's connection header has a field name that is not UTF-8 "
                          'text' % what) from err
    inner = what + "'s connection header"
    return Connection(conn_id, topic, _text(header_fields, b'type', path, inner),
                      _text(header_fields, b'md5sum', path, inner),
                      _text(header_fields, b'message_definition', path, inner), header, path)


# The file: version, file header, index ---------------------------------------------------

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
    fields, data_pos, data_length = _expect_record(
        f, header_pos, size, path, what, 'the end of the file (%d bytes)' % size,
        OP_FILE_HEADER, 'file header')
    index_pos = _u64(fields, b'index_pos', path, what)
    connection_count = _u32(fields, b'conn_count', path, what)
    chunk_count = _u32(fields, b'chunk_count', path, what)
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
        fields, data_pos, data_length = _expect_record(
            f, position, size, path, what, 'the end of the file (%d bytes)' % size,
            OP_CONNECTION, 'connection record')
        connection = _connection(path, what, fields, f.read(data_length))
        connections[connection.id] = connection
        position = data_pos + data_length
    return connections, position


def _read_chunks(f, path: str, size: int, position: int, count: int, first_record: int,
                 index_pos: int, connections: dict) -> List[Chunk]:
    chunks = []
    for number in range(count):
        what = 'chunk info %d of %d (at byte %d)' % (number + 1, count, position)
        fields, data_pos, data_length = _expect_record(
            f, position, size, path, what, 'the end of the file (%d bytes)' % size,
            OP_CHUNK_INFO, 'chunk info')
        version = _u32(fields, b'ver', path, what)
        if version != 1:
            raise damaged(path, '%s has version %d; version 1 is the only one' % (what, version))
        chunk_pos = _u64(fields, b'chunk_pos', path, what)
        start_ns = _time_ns(fields, b'start_time', path, what)
        end_ns = _time_ns(fields, b'end_time', path, what)
        pairs = _u32(fields, b'count', path, what)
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
    fields, data_pos, data_length = _record_header(
        f, pos, limit, path, '%s (named by %s)' % (what, info),
        'the start of the index at byte %d' % limit)
    op = _u8(fields, b'op', path, what)
    if op != OP_CHUNK:
        raise damaged(path, '%s points to byte %d, where a record of op %d is, not a chunk (op 5)'
                      % (info, pos, op))
    compression = _text(fields, b'compression', path, what)
    if compression not in COMPRESSIONS:
        raise damaged(path, '%s has the unknown compression %r' % (what, compression[:20]))
    size = _u32(fields, b'size', path, what)
    if compression == 'none' and size != data_length:
        raise damaged(path, '%s is uncompressed and %d bytes long, but its size field says %d'
                      % (what, data_length, size))
    return Chunk(pos, data_pos, data_length, size, compression, start_ns, end_ns, counts)


# Chunks ---------------------------------------------------------------------------------

def read_chunk(f, path: str, chunk: Chunk) -> bytes:
    """Read a chunk's data and decompress it; check it has the size its header says."""
    f.seek(chunk.data_pos)
    raw = f.read(chunk.data_size)
    if len(raw) != chunk.data_size:
        raise damaged(path, 'the chunk at byte %d runs past the end of the file' % chunk.pos)
    if chunk.size is None:
        return _decompress_readable(raw, chunk.compression)
    if chunk.compression == 'none':
        return raw
    what = 'the %s chunk at byte %d' % (chunk.compression, chunk.pos)
    if chunk.compression == 'bz2':
        decompressor = bz2.BZ2Decompressor()
        try:
            data = decompressor.decompress(raw, max_length=chunk.size + 1)
        except (OSError, ValueError, EOFError) as err:
            raise damaged(path, '%s does not decompress: %s' % (what, err)) from err
        if len(data) == chunk.size and not decompressor.eof:
            raise damaged(path, '%s ends before its bz2 stream does' % what)
    else:
        import roslz4
        try:
            data = roslz4.decompress(raw)
        except (OSError, ValueError, EOFError) as err:
            raise damaged(path, '%s does not decompress: %s' % (what, err)) from err
    if len(data) != chunk.size:
        raise damaged(path, '%s decompresses to %s bytes, but its header says %d' % (
            what, '%d' % len(data) if len(data) <= chunk.size else 'more than %d' % chunk.size,
            chunk.size))
    return data


def _decompress_readable(raw: bytes, compression: str) -> bytes:
    """Decompress as much of a chunk left open by a killed recorder as there is."""
    if compression == 'none':
        return raw
    if compression == 'bz2':
        decompressor = bz2.BZ2Decompressor()
    else:
        import roslz4
        decompressor = roslz4.LZ4Decompressor()
    pieces = []
    for start in range(0, len(raw), _RECOVERY_FEED):
        try:
            pieces.append(decompressor.decompress(raw[start:start + _RECOVERY_FEED]))
        except (OSError, ValueError, EOFError):
            break
    return b''.join(pieces)


class ChunkContents(NamedTuple):
    """What ``parse_chunk`` found in a chunk.

    Attributes:
        entries: (time ns, rank, connection id, secs, nsecs, message bytes) of each message
            on a wanted connection, in file order.
        counts: messages per connection id, for the wanted connections (for every
            connection when reading a bag without an index).
        others: messages on the other connections.
        earliest, latest: the earliest and latest time (ns) of the counted messages.
        end: the end of the last complete record (the data's length unless cut).
    """

    entries: list
    counts: Dict[int, int]
    others: int
    earliest: int
    latest: int
    end: int


def parse_chunk(data: bytes, path: str, chunk: Chunk, known: dict, wanted: dict,
                checkers: dict, connections_out: Optional[dict] = None,
                tolerate_cut: bool = False) -> ChunkContents:
    """Check every record of a chunk's data; return the messages on ``wanted`` connections.

    Every record's lengths and header are checked; messages on wanted connections also
    for their time and against their type (``checkers``). Messages on other connections
    are only counted, which keeps a chunk of messages nobody asked for cheap to pass.

    Args:
        data: the chunk's uncompressed data.
        path: the bag's name, for the messages.
        chunk: where the chunk is (for the messages).
        known: the connection ids the bag declares.
        wanted: connection id -> rank (its place in the bag's connection order).
        checkers: connection id -> ``msgcheck.Checker``, for wanted connections.
        connections_out: when given (reading a bag without an index), connection records
            found in the chunk are added to it, their ids count as known, and every
            connection's messages are counted and timed.
        tolerate_cut: a record cut off by the end of the data (or zeros where one should
            start) ends the chunk instead of being an error: the chunk a killed recorder
            left open.
    """
    entries = []
    append = entries.append
    counts: Dict[int, int] = {}
    others = 0
    earliest = 1 << 64
    latest = -1
    position = 0
    end = len(data)
    unpack_u32 = _U32.unpack_from
    every = connections_out is not None
    try:
        while position < end:
            if position + 4 > end:
                raise _Cut(position, 'starts in the last %d bytes of the chunk, too few for a '
                           'record' % (end - position))
            (header_length,) = unpack_u32(data, position)
            header_start = position + 4
            data_start = header_start + header_length + 4
            if data_start > end:
                raise _Cut(position, 'has a header of %d bytes, which runs past the end of the '
                           'chunk' % header_length)
            (data_length,) = unpack_u32(data, data_start - 4)
            record_end = data_start + data_length
            if record_end > end:
                raise _Cut(position, 'has %d bytes of data, which run past the end of the '
                           'chunk' % data_length)
            conn_id = None
            if header_length == _MSG_HEADER_LENGTH:
                fields = _PY_MSG_HEADER.unpack_from(data, header_start)
                if fields[:5] + fields[6:8] == _PY_MSG_HEADER_FIELDS:
                    conn_id, secs, nsecs = fields[5], fields[8], fields[9]
                else:
                    fields = _CPP_MSG_HEADER.unpack_from(data, header_start)
                    if fields[:2] + fields[3:8] == _CPP_MSG_HEADER_FIELDS:
                        conn_id, secs, nsecs = fields[2], fields[8], fields[9]
            if conn_id is None:
                if header_length == 0 and data_length == 0:
                    raise _Cut(position, 'is empty (zeros)')
                what = 'the record ' + chunk_place(chunk, position)
                header = _parse_fields(data, header_start, header_start + header_length,
                                       path, what)
                op = _u8(header, b'op', path, what)
                if op == OP_CONNECTION:
                    if every:
                        connection = _connection(path, what, header,
                                                 data[data_start:record_end])
                        connections_out.setdefault(connection.id, connection)
                    position = record_end
                    continue
                if op != OP_MSG_DATA:
                    raise damaged(path, '%s is of op %d, which a chunk cannot hold (only '
                                  'messages, op 2, and connections, op 7)' % (what, op))
                conn_id = _u32(header, b'conn', path, what)
                secs, nsecs = divmod(_time_ns(header, b'time', path, what), _NSEC)
            rank = wanted.get(conn_id)
            if rank is None:
                if conn_id not in known and not (every and conn_id in connections_out):
                    raise damaged(path, 'the message %s names connection %d, which the bag '
                                  'does not declare' % (chunk_place(chunk, position), conn_id))
                if not every:
                    others += 1
                    position = record_end
                    continue
            if nsecs >= _NSEC:
                raise damaged(path, 'the message %s has a time of %d nanoseconds (at most '
                              '999999999)' % (chunk_place(chunk, position), nsecs))
            time_ns = secs * _NSEC + nsecs
            if time_ns < earliest:
                earliest = time_ns
            if time_ns > latest:
                latest = time_ns
            counts[conn_id] = counts.get(conn_id, 0) + 1
            if rank is not None:
                checker = checkers.get(conn_id)
                if checker is not None:
                    if checker.__class__ is int:
                        if data_length != checker:
                            raise damaged(path, 'the message %s is %d bytes, but a message of '
                                          'its type (connection %d) is %d bytes'
                                          % (chunk_place(chunk, position), data_length,
                                             conn_id, checker))
                    else:
                        problem = checker(data, data_start, record_end)
                        if problem is not None:
                            raise damaged(path, 'the message %s (connection %d) does not fit '
                                          'its type: %s' % (chunk_place(chunk, position),
                                                            conn_id, problem))
                append((time_ns, rank, conn_id, secs, nsecs, data[data_start:record_end]))
            position = record_end
    except _Cut as cut:
        if not tolerate_cut:
            raise damaged(path, 'the record %s %s' % (chunk_place(chunk, cut.position),
                                                      cut.text)) from None
    return ChunkContents(entries, counts, others, earliest, latest, position)


class _Cut(Exception):
    """A record cut off by the end of a chunk's data."""

    def __init__(self, position: int, text: str) -> None:
        super().__init__(text)
        self.position = position
        self.text = text


def check_chunk_summary(path: str, chunk: Chunk, contents: ChunkContents, wanted: dict,
                        connections: dict) -> None:
    """Check that a chunk's messages agree with its chunk info (counts, time range)."""
    for conn_id in sorted(set(wanted) & (set(chunk.counts) | set(contents.counts))):
        found, said = contents.counts.get(conn_id, 0), chunk.counts.get(conn_id, 0)
        if found != said:
            topic = connections[conn_id].topic if conn_id in connections else '?'
            raise damaged(path, 'the chunk at byte %d holds %d messages on connection %d '
                          '(%s), but its chunk info says %d'
                          % (chunk.pos, found, conn_id, topic, said))
    found = sum(contents.counts.values()) + contents.others
    said = sum(chunk.counts.values())
    if found != said:
        raise damaged(path, 'the chunk at byte %d holds %d messages, but its chunk info counts %d'
                      % (chunk.pos, found, said))
    if contents.counts and (contents.earliest < chunk.start_ns
                            or contents.latest > chunk.end_ns):
        raise damaged(path, 'the chunk at byte %d holds messages from %.9f s to %.9f s, outside '
                      'the %.9f s to %.9f s its chunk info says'
                      % (chunk.pos, contents.earliest / 1e9, contents.latest / 1e9,
                         chunk.start_ns / 1e9, chunk.end_ns / 1e9))


# A bag without an index ----------------------------------------------------------------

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
            fields, data_pos, data_length = _read_record_header(f, position, size, path, what)
        except _Incomplete:
            break
        if not fields and data_length == 0:
            break  # zeros where the file system had not written the data yet
        op = _u8(fields, b'op', path, what)
        if op == OP_CHUNK:
            what = 'the chunk at byte %d' % position
            compression = _text(fields, b'compression', path, what)
            if compression not in COMPRESSIONS:
                raise damaged(path, '%s has the unknown compression %r'
                              % (what, compression[:20]))
            chunk_size = _u32(fields, b'size', path, what)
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
            connection = _connection(path, what, fields, f.read(data_length))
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
