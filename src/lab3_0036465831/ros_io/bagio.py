"""Reading and writing bags safely: clear errors for bad input, never a half-written file."""
import bisect
import bz2
import collections
import contextlib
import os
import struct
import tempfile
from typing import Callable, Iterator, Optional, Sequence

import genpy
import rosbag

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io.frames import canonical_topic


def open_bag(path: str, skip_index: bool = False) -> rosbag.Bag:
    """Open a bag for reading, turning every way it can be unusable into a Lab3Error.

    Args:
        path: the bag file.
        skip_index: do not load the per-message index (see ``open_bag_streaming``).

    Returns:
        The open bag (use it in a ``with`` block).

    Raises:
        Lab3Error: missing, a directory, unreadable, empty, not a bag, or unindexed.
    """
    if not os.path.exists(path):
        raise Lab3Error('no such file: %s' % path)
    if os.path.isdir(path):
        raise Lab3Error('%s is a directory, not a bag file' % path)
    if not os.access(path, os.R_OK):
        raise Lab3Error('cannot read %s: permission denied' % path)
    if os.path.getsize(path) == 0:
        raise Lab3Error('%s is empty (0 bytes), not a bag file' % path)
    try:
        return rosbag.Bag(path, 'r', skip_index=skip_index)
    except rosbag.ROSBagUnindexedException as err:
        raise Lab3Error('%s is not indexed (was the recorder killed?); repair it with: '
                        'rosbag reindex %s' % (path, path)) from err
    except rosbag.ROSBagException as err:
        raise Lab3Error('%s is not a readable bag file: %s' % (path, err)) from err
    except (OSError, ValueError) as err:
        raise Lab3Error('cannot open bag %s: %s' % (path, err)) from err


@contextlib.contextmanager
def atomic_bag_writer(path: str, compression: str = rosbag.Compression.NONE):
    """Write a bag under a temporary name beside ``path``; rename it there when complete.

    If the block raises, the temporary file is removed and ``path`` is left as it was.

    Args:
        path: the bag to create or replace.
        compression: rosbag compression ('none', 'bz2' or 'lz4').

    Yields:
        The open ``rosbag.Bag`` in write mode.
    """
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise Lab3Error('output directory does not exist: %s' % directory)
    try:
        fd, tmp_path = tempfile.mkstemp(prefix='.%s.' % os.path.basename(path),
                                        suffix='.tmp', dir=directory)
    except OSError as err:
        raise Lab3Error('cannot write in %s: %s' % (directory, err.strerror)) from err
    os.close(fd)
    try:
        bag = rosbag.Bag(tmp_path, 'w', compression=compression)
        try:
            yield bag
        finally:
            bag.close()
        os.chmod(tmp_path, 0o644)
        try:
            os.replace(tmp_path, path)
        except OSError as err:
            raise Lab3Error('cannot write %s: %s' % (path, err.strerror)) from err
    except BaseException:
        with contextlib.suppress(OSError):
            os.remove(tmp_path)
        raise


# Streaming access. rosbag.Bag loads an index entry for every message in the bag when it
# opens one, and its writer keeps one for every message written, so both grow with the bag.
# The functions below read a bag one chunk at a time and let a writer drop its index.

_U32 = struct.Struct('<I')
# Message data record headers as rosbag's Python writer lays them out (op, conn, time) and
# as its C++ recorder does (std::map order: conn, op, time).
_PY_MSG_HEADER = struct.Struct('<I3scI5sII5sII')
_PY_MSG_HEADER_FIELDS = (4, b'op=', b'\x02', 9, b'conn=', 13, b'time=')
_CPP_MSG_HEADER = struct.Struct('<I5sII3scI5sII')
_CPP_MSG_HEADER_FIELDS = (9, b'conn=', 4, b'op=', b'\x02', 13, b'time=')
_MSG_HEADER_LENGTH = 38
_OP_MESSAGE_DATA = 2
_TRIM_EVERY = 20000


class RawMessage(collections.namedtuple('RawMessage', 'topic datatype md5sum time data')):
    """One serialized message as a bag holds it.

    Attributes:
        topic: the topic of its connection.
        datatype: the message type, e.g. 'turtlesim/Pose'.
        md5sum: the type's md5sum.
        time: its record time (genpy.Time).
        data: the serialized message (bytes).
    """

    __slots__ = ()


def open_bag_streaming(path: str) -> rosbag.Bag:
    """Open a bag like ``open_bag``, without loading its per-message index.

    Read it with ``stream_raw_messages``: memory then stays flat however long the bag is.

    Args:
        path: the bag file.

    Returns:
        The open bag (use it in a ``with`` block).

    Raises:
        Lab3Error: missing, a directory, unreadable, empty, not a bag, or unindexed.
    """
    return open_bag(path, skip_index=True)


def bag_connections(bag: rosbag.Bag, topics: Sequence[str]) -> list:
    """Return the bag's connections on ``topics`` (leading slash optional), in bag order."""
    wanted = {canonical_topic(topic) for topic in topics}
    return [connection for connection in bag._connections.values()
            if canonical_topic(connection.topic) in wanted]


def bag_topics(bag: rosbag.Bag) -> list:
    """Return the sorted topic names of a bag's connections (without reading its index)."""
    return sorted({connection.topic for connection in bag._connections.values()})


def count_messages(bag: rosbag.Bag, connections: Sequence) -> int:
    """Count the messages on ``connections`` from the chunk infos, without the index."""
    ids = {connection.id for connection in connections}
    return sum(count for chunk in bag._chunks
               for conn_id, count in chunk.connection_counts.items() if conn_id in ids)


def _chunks_in_time_order(chunks: Sequence) -> bool:
    latest_end = None
    for chunk in chunks:
        if latest_end is not None and chunk.start_time < latest_end:
            return False
        if latest_end is None or chunk.end_time > latest_end:
            latest_end = chunk.end_time
    return True


def _decompress(compression: str, data: bytes) -> bytes:
    if compression == rosbag.Compression.NONE:
        return data
    if compression == rosbag.Compression.BZ2:
        return bz2.decompress(data)
    if compression == rosbag.Compression.LZ4:
        import roslz4
        return roslz4.decompress(data)
    raise Lab3Error('unsupported chunk compression: %s' % compression)


def _message_records(chunk: bytes):
    """Yield (conn_id, secs, nsecs, data) for each message data record of a chunk."""
    position = 0
    end = len(chunk)
    while position < end:
        (header_length,) = _U32.unpack_from(chunk, position)
        header_start = position + 4
        data_start = header_start + header_length + 4
        (data_length,) = _U32.unpack_from(chunk, data_start - 4)
        position = data_start + data_length
        if header_length == _MSG_HEADER_LENGTH:
            fields = _PY_MSG_HEADER.unpack_from(chunk, header_start)
            if fields[:5] + fields[6:8] == _PY_MSG_HEADER_FIELDS:
                yield fields[5], fields[8], fields[9], chunk[data_start:position]
                continue
            fields = _CPP_MSG_HEADER.unpack_from(chunk, header_start)
            if fields[:2] + fields[3:8] == _CPP_MSG_HEADER_FIELDS:
                yield fields[2], fields[8], fields[9], chunk[data_start:position]
                continue
        header = _header_fields(chunk[header_start:header_start + header_length])
        if header.get(b'op') == bytes((_OP_MESSAGE_DATA,)):
            (conn_id,) = _U32.unpack(header[b'conn'])
            secs, nsecs = struct.unpack('<II', header[b'time'])
            yield conn_id, secs, nsecs, chunk[data_start:position]


def _header_fields(header: bytes) -> dict:
    fields = {}
    position = 0
    while position < len(header):
        (length,) = _U32.unpack_from(header, position)
        name, _, value = header[position + 4:position + 4 + length].partition(b'=')
        fields[name] = value
        position += 4 + length
    return fields


def stream_raw_messages(bag: rosbag.Bag, connections: Sequence,
                        progress: Optional[Callable[[float], None]] = None
                        ) -> Iterator[RawMessage]:
    """Yield the messages on ``connections`` serialized, in rosbag's read order.

    The order is exactly ``bag.read_messages``': by record time, ties by connection order,
    then by position in the file. Only one chunk is held at a time; a bag whose chunks
    overlap in time (rare), an encrypted or a version 1.2 bag is read through rosbag's
    index instead.

    Args:
        bag: a bag from ``open_bag_streaming`` (or ``open_bag``).
        connections: connections from ``bag_connections``.
        progress: called with the fraction of the bag read so far, after each chunk.

    Raises:
        Lab3Error: a damaged chunk.
    """
    rank = {connection.id: index for index, connection in enumerate(bag._connections.values())
            if connection in connections}
    by_id = {connection.id: connection for connection in connections}
    chunks = bag._chunks
    encrypted = not isinstance(bag._encryptor, rosbag.bag._ROSBagNoEncryptor)
    if bag.version != 200 or encrypted or not _chunks_in_time_order(chunks):
        yield from _stream_through_index(bag, connections)
        return
    pending = []
    try:
        for index, chunk_info in enumerate(chunks):
            if any(conn_id in rank for conn_id in chunk_info.connection_counts):
                header = bag._chunk_headers[chunk_info.pos]
                bag._file.seek(header.data_pos)
                chunk = _decompress(header.compression, bag._file.read(header.compressed_size))
                for conn_id, secs, nsecs, data in _message_records(chunk):
                    if conn_id in rank:
                        pending.append((secs * 1000000000 + nsecs, rank[conn_id], conn_id,
                                        secs, nsecs, data))
                pending.sort(key=_order_key)
            if index + 1 < len(chunks):
                next_start = chunks[index + 1].start_time.to_nsec()
                ready = bisect.bisect_left([entry[0] for entry in pending], next_start)
            else:
                ready = len(pending)
            for entry in pending[:ready]:
                connection = by_id[entry[2]]
                yield RawMessage(connection.topic, connection.datatype, connection.md5sum,
                                 genpy.Time(entry[3], entry[4]), entry[5])
            del pending[:ready]
            if progress is not None:
                progress((index + 1) / len(chunks))
    except (struct.error, OSError, ValueError, EOFError) as err:
        raise Lab3Error('%s has a damaged chunk: %s' % (bag.filename, err)) from err


def _order_key(entry: tuple) -> tuple:
    return entry[0], entry[1]


def _stream_through_index(bag: rosbag.Bag, connections: Sequence) -> Iterator[RawMessage]:
    topics = sorted({connection.topic for connection in connections})
    for topic, raw, t in bag.read_messages(topics=topics, raw=True):
        yield RawMessage(topic, raw[0], raw[2], t, raw[1])


def trim_write_index(bag: rosbag.Bag, every: int = _TRIM_EVERY) -> None:
    """Let a bag being written forget its in-memory index, so memory stays flat.

    rosbag's writer keeps an index entry for each message written only to answer queries on
    the open bag (it writes the file's index from per-chunk indexes). Call this after each
    write; it clears the index every ``every`` messages.
    """
    indexes = bag._connection_indexes
    if sum(len(index) for index in indexes.values()) >= every:
        for index in indexes.values():
            del index[:]
