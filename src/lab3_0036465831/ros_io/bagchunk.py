"""Chunks of the ROS bag format 2.0: reading, decompressing and checking their records.

A chunk record (op 5) holds message data records (op 2: ``conn``, ``time``, the serialized
message) and connection records (op 7), uncompressed, bz2 or lz4. ``read_chunk``
decompresses one and checks its size; ``parse_chunk`` checks every record in it and picks
the messages asked for; ``check_chunk_summary`` compares them with the chunk's info record
in the index. A chunk left open by a killed recorder is read as far as it is complete.
"""
import bz2
import struct
from typing import Dict, NamedTuple, Optional

from lab3_0036465831.ros_io.bagrecord import (NSEC, OP_CONNECTION, OP_MSG_DATA, U32,
                                              connection_record, damaged, field_time_ns,
                                              field_u8, field_u32, parse_fields)

COMPRESSIONS = ('none', 'bz2', 'lz4')
# Message data record headers as rosbag's Python writer lays them out (op, conn, time) and
# as its C++ recorder does (std::map order: conn, op, time): read without a field loop.
_PY_MSG_HEADER = struct.Struct('<I3scI5sII5sII')
_PY_MSG_HEADER_FIELDS = (4, b'op=', b'\x02', 9, b'conn=', 13, b'time=')
_CPP_MSG_HEADER = struct.Struct('<I5sII3scI5sII')
_CPP_MSG_HEADER_FIELDS = (9, b'conn=', 4, b'op=', b'\x02', 13, b'time=')
_MSG_HEADER_LENGTH = 38
_RECOVERY_FEED = 1 << 16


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


def chunk_place(chunk: Chunk, offset: int) -> str:
    """Say where byte ``offset`` of a chunk's (uncompressed) data is."""
    if chunk.compression == 'none':
        return 'at byte %d (in the chunk at byte %d)' % (chunk.data_pos + offset, chunk.pos)
    return 'at byte %d of the %s chunk at byte %d, decompressed' % (offset, chunk.compression,
                                                                    chunk.pos)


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
    unpack_u32 = U32.unpack_from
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
                header = parse_fields(data, header_start, header_start + header_length,
                                      path, what)
                op = field_u8(header, b'op', path, what)
                if op == OP_CONNECTION:
                    if every:
                        connection = connection_record(path, what, header,
                                                       data[data_start:record_end])
                        connections_out.setdefault(connection.id, connection)
                    position = record_end
                    continue
                if op != OP_MSG_DATA:
                    raise damaged(path, '%s is of op %d, which a chunk cannot hold (only '
                                  'messages, op 2, and connections, op 7)' % (what, op))
                conn_id = field_u32(header, b'conn', path, what)
                secs, nsecs = divmod(field_time_ns(header, b'time', path, what), NSEC)
            rank = wanted.get(conn_id)
            if rank is None:
                if conn_id not in known and not (every and conn_id in connections_out):
                    raise damaged(path, 'the message %s names connection %d, which the bag '
                                  'does not declare' % (chunk_place(chunk, position), conn_id))
                if not every:
                    others += 1
                    position = record_end
                    continue
            if nsecs >= NSEC:
                raise damaged(path, 'the message %s has a time of %d nanoseconds (at most '
                              '999999999)' % (chunk_place(chunk, position), nsecs))
            time_ns = secs * NSEC + nsecs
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
