"""Reading bags safely: one clear error for a bad bag, never a traceback.

Every bag reader of the package (process_turtle_chase.py, make_answers.py and the answer
sheet, bag_to_map.py, the benches) opens bags here and nowhere else::

    from lab3_0036465831.ros_io import bagio

    with bagio.open_bag(path) as bag:                  # a BagReader
        for topic, message, t in bag.read_messages(topics=['/tf', '/scan']):
            ...

The API:

- ``open_bag(path, warn=None) -> BagReader`` (``open_bag_streaming`` is the same).
  ``BagReader`` reads like ``rosbag.Bag`` does: ``read_messages(topics=None,
  start_time=None, end_time=None, raw=False, return_connection_header=False)`` (same
  order, same tuples; ``raw=True`` gives ``(datatype, data, md5sum, pytype)``),
  ``get_type_and_topic_info(topic_filters=None)`` (``frequency`` is None),
  ``get_message_count(topic_filters=None)``, ``get_start_time()``, ``get_end_time()``,
  ``filename``, ``size``, ``close()``, and a ``with`` block. It also has ``connections``
  (``bagrecord.Connection``: id, topic, datatype, md5sum, msg_def, header, bag),
  ``connections_on(topics)``, ``check_every_chunk()`` (read it all, raise any damage) and
  ``recovery`` (None, or what was read of a bag without an index).
- ``bag_connections(bag, topics)``, ``bag_topics(bag)``, ``count_messages(bag,
  connections)``: what is in it, from the index alone.
- ``stream_raw_messages(bag, connections, progress=None)``: ``RawMessage``s (topic,
  datatype, md5sum, time, data, connection; checked against their type), in
  ``read_messages``' order.

The genpy class of a connection's type and the check of its bytes come from ``bagtypes``;
bags are written through ``bagwrite``.

Errors: every problem with a bag is a ``Lab3Error`` whose text names the bag, what is wrong
and where (a byte offset, a chunk, a connection), for the caller to print as one line:
missing, unreadable or not a bag; a version other than 2.0; encrypted; cut short; a record
header without a field it needs or with one of the wrong size; a length that runs past its
chunk or the file; a chunk that does not decompress or decompresses to the wrong size;
chunk infos that disagree with their chunks; a connection without topic, type, md5sum or
message_definition, or whose definition does not parse or does not give its md5sum; a
message whose bytes do not fit its type. Messages are checked on the connections read.

A bag without an index (its recorder was killed: ``rosbag record`` leaves ``NAME.bag.active``)
is read as far as its records are complete; ``warn`` (default: a line on stderr) is called
once with what was read. ``rosbag reindex`` is no better: it drops the chunk the recorder
left open, which for a short recording is all of it.

The bag is read with the package's own reader of the bag format (``bagformat``), one chunk
at a time, so memory stays flat however long the bag is, and without rosbag's private
attributes. Bags whose chunks overlap in time (rare: written out of time order) are read
through ``rosbag.Bag.read_messages`` instead, the public API, so that the order is
rosbag's exactly.
"""
import bisect
import collections
import contextlib
import os
import struct
import sys
from typing import Callable, Iterator, Optional, Sequence

import genpy
import rosbag

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io import bagchunk, bagformat, bagrecord
from lab3_0036465831.ros_io.bagtypes import message_checker, message_class
from lab3_0036465831.ros_io.frames import canonical_topic

BagMessage = collections.namedtuple('BagMessage', 'topic message timestamp')
BagMessageWithConnectionHeader = collections.namedtuple(
    'BagMessageWithConnectionHeader', 'topic message timestamp connection_header')
TopicTuple = collections.namedtuple('TopicTuple', 'msg_type message_count connections frequency')
TypesAndTopicsTuple = collections.namedtuple('TypesAndTopicsTuple', 'msg_types topics')


_RAW_FIELDS = 'topic datatype md5sum time data connection'


class RawMessage(collections.namedtuple('RawMessage', _RAW_FIELDS)):
    """One serialized message as a bag holds it.

    Attributes:
        topic: the topic of its connection.
        datatype: the message type, e.g. 'turtlesim/Pose'.
        md5sum: the type's md5sum.
        time: its record time (genpy.Time).
        data: the serialized message (bytes).
        connection: its connection (``bagrecord.Connection``).
    """

    __slots__ = ()


def _warn_on_stderr(text: str) -> None:
    print('%s: warning: %s' % (os.path.basename(sys.argv[0]), text), file=sys.stderr)


def open_bag(path: str, warn: Optional[Callable[[str], None]] = None) -> 'BagReader':
    """Open a bag for reading, turning every way it can be unusable into a Lab3Error.

    Args:
        path: the bag file.
        warn: called with a one-line warning (a bag without an index); default: stderr.

    Returns:
        The open bag (use it in a ``with`` block).

    Raises:
        Lab3Error: missing, a directory, unreadable, empty, not a version 2.0 bag,
            encrypted, cut short or damaged.
    """
    if not os.path.exists(path):
        raise Lab3Error('no such file: %s' % path)
    if os.path.isdir(path):
        raise Lab3Error('%s is a directory, not a bag file' % path)
    if not os.access(path, os.R_OK):
        raise Lab3Error('cannot read %s: permission denied' % path)
    if os.path.getsize(path) == 0:
        raise Lab3Error('%s is empty (0 bytes), not a bag file' % path)
    return BagReader(path, _warn_on_stderr if warn is None else warn)


#: The name bagio's first callers know; every BagReader streams.
open_bag_streaming = open_bag


class BagReader:
    """A bag open for reading, checked as it is read (see the module's docstring)."""

    version = 200

    def __init__(self, path: str, warn: Callable[[str], None]) -> None:
        self.filename = path
        try:
            self._file = open(path, 'rb')
        except OSError as err:
            raise Lab3Error('cannot open bag %s: %s' % (path, err.strerror or err)) from err
        try:
            with _read_errors(path):
                self._index = bagformat.read_index(self._file, path)
        except BaseException:
            self._file.close()
            raise
        self.size = self._index.size
        self.recovery = self._index.recovery
        self.connections = list(self._index.connections.values())
        self._rank = {connection.id: rank for rank, connection in enumerate(self.connections)}
        if self.recovery is not None:
            warn(self.recovery.describe(path))

    def __enter__(self) -> 'BagReader':
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def close(self) -> None:
        """Close the file."""
        self._file.close()

    # What is in the bag, from its index.

    def connections_on(self, topics=None) -> list:
        """Return the connections on ``topics`` (a name or a list; leading '/' optional)."""
        if not topics:
            return list(self.connections)
        if isinstance(topics, str):
            topics = [topics]
        wanted = {canonical_topic(topic) for topic in topics}
        return [connection for connection in self.connections
                if canonical_topic(connection.topic) in wanted]

    def _count(self, connections: Sequence) -> int:
        ids = {connection.id for connection in connections}
        return sum(count for chunk in self._index.chunks
                   for conn_id, count in chunk.counts.items() if conn_id in ids)

    def get_message_count(self, topic_filters=None) -> int:
        """Return the number of messages (on ``topic_filters``, a name or a list)."""
        return self._count(self.connections_on(topic_filters))

    def get_type_and_topic_info(self, topic_filters=None) -> TypesAndTopicsTuple:
        """Return the types (name -> md5sum) and topics (name -> TopicTuple), as rosbag does."""
        types = {}
        for connection in self.connections:
            types.setdefault(connection.datatype, connection.md5sum)
        if topic_filters is None:
            names = sorted({connection.topic for connection in self.connections})
        else:
            names = sorted(set([topic_filters] if isinstance(topic_filters, str)
                               else topic_filters))
        topics = {}
        for name in names:
            connections = self.connections_on(name)
            if connections:
                topics[name] = TopicTuple(connections[0].datatype, self._count(connections),
                                          len(connections), None)
        return TypesAndTopicsTuple(dict(sorted(types.items())), topics)

    def get_start_time(self) -> float:
        """Return the earliest record time in seconds."""
        return self._time_range()[0] / 1e9

    def get_end_time(self) -> float:
        """Return the latest record time in seconds."""
        return self._time_range()[1] / 1e9

    def _time_range(self):
        chunks = self._index.chunks
        if not chunks:
            raise Lab3Error('%s holds no message' % self.filename)
        return min(chunk.start_ns for chunk in chunks), max(chunk.end_ns for chunk in chunks)

    # Reading messages.

    def read_messages(self, topics=None, start_time=None, end_time=None, raw=False,
                      return_connection_header=False) -> Iterator[tuple]:
        """Yield (topic, message, time) in rosbag's order; see the module's docstring.

        Raises:
            Lab3Error: a damaged part of the bag, or a message that does not deserialize.
        """
        for message in self.stream(self.connections_on(topics)):
            if start_time is not None and message.time < start_time:
                continue
            if end_time is not None and message.time > end_time:
                return
            connection = message.connection
            msg_class = message_class(connection)
            if raw:
                value = (message.datatype, message.data, message.md5sum, msg_class)
            else:
                value = _deserialize(self.filename, connection, msg_class, message)
            if return_connection_header:
                yield BagMessageWithConnectionHeader(message.topic, value, message.time,
                                                     connection.header)
            else:
                yield BagMessage(message.topic, value, message.time)

    def stream(self, connections: Sequence,
               progress: Optional[Callable[[float], None]] = None) -> Iterator[RawMessage]:
        """Yield the messages on ``connections`` serialized (see ``stream_raw_messages``)."""
        connections = [connection for connection in connections
                       if connection.id in self._rank]
        checkers = {connection.id: message_checker(connection) for connection in connections}
        chunks = self._index.chunks
        if not _chunks_in_time_order(chunks):
            stream = (self._through_rosbag(connections) if self.recovery is None
                      else self._sorted_in_memory(connections, checkers))
        else:
            stream = self._stream_chunks(connections, checkers, progress)
        with _read_errors(self.filename):
            yield from stream

    def _read_chunk(self, chunk, wanted: dict, checkers: dict) -> list:
        data = bagchunk.read_chunk(self._file, self.filename, chunk)
        contents = bagchunk.parse_chunk(data, self.filename, chunk, self._index.connections,
                                        wanted, checkers, tolerate_cut=chunk.size is None)
        if self.recovery is None:
            bagchunk.check_chunk_summary(self.filename, chunk, contents, wanted,
                                         self._index.connections)
        return contents.entries

    def _stream_chunks(self, connections: Sequence, checkers: dict,
                       progress: Optional[Callable[[float], None]]) -> Iterator[RawMessage]:
        """Read one chunk at a time; yield each message once no later chunk can precede it.

        A message is ready when its time is before the next chunk's start (chunks in time
        order); ties go by the bag's connection order, then by place in the file, which is
        the order of rosbag's index.
        """
        wanted = {connection.id: self._rank[connection.id] for connection in connections}
        by_id = {connection.id: connection for connection in connections}
        chunks = self._index.chunks
        pending = []
        for index, chunk in enumerate(chunks):
            if any(conn_id in wanted for conn_id in chunk.counts):
                pending.extend(self._read_chunk(chunk, wanted, checkers))
                pending.sort(key=_order_key)
            if index + 1 < len(chunks):
                # pending is sorted, and (t,) sorts before every entry (t, ...).
                ready = bisect.bisect_left(pending, (chunks[index + 1].start_ns,))
            else:
                ready = len(pending)
            for entry in pending[:ready]:
                connection = by_id[entry[2]]
                yield RawMessage(connection.topic, connection.datatype, connection.md5sum,
                                 genpy.Time(entry[3], entry[4]), entry[5], connection)
            del pending[:ready]
            if progress is not None:
                progress((index + 1) / len(chunks))

    def _sorted_in_memory(self, connections: Sequence, checkers: dict
                          ) -> Iterator[RawMessage]:
        """An unindexed bag whose chunks overlap in time: every wanted message, sorted."""
        wanted = {connection.id: self._rank[connection.id] for connection in connections}
        by_id = {connection.id: connection for connection in connections}
        entries = []
        for chunk in self._index.chunks:
            if any(conn_id in wanted for conn_id in chunk.counts):
                entries.extend(self._read_chunk(chunk, wanted, checkers))
        entries.sort(key=_order_key)
        for entry in entries:
            connection = by_id[entry[2]]
            yield RawMessage(connection.topic, connection.datatype, connection.md5sum,
                             genpy.Time(entry[3], entry[4]), entry[5], connection)

    def _through_rosbag(self, connections: Sequence) -> Iterator[RawMessage]:
        """Read through rosbag's public API (its order on chunks that overlap in time).

        Every chunk, and every message in it against its type, is checked here first, so
        that damage is reported as on the fast path (the messages need no second check).
        """
        self.check_every_chunk(connections)
        by_key = {(connection.topic, connection.md5sum): connection
                  for connection in reversed(connections)}
        topics = sorted({connection.topic for connection in connections})
        try:
            with rosbag.Bag(self.filename) as bag:
                for topic, raw, t in bag.read_messages(topics=topics, raw=True):
                    connection = by_key.get((topic, raw[2]))
                    if connection is None:
                        continue
                    yield RawMessage(topic, connection.datatype, connection.md5sum,
                                     genpy.Time(t.secs, t.nsecs), raw[1], connection)
        except (rosbag.ROSBagException, struct.error, KeyError, ValueError, EOFError,
                IndexError, OSError) as err:
            # The chunks are sound, so what rosbag trips on is its per-chunk index.
            raise Lab3Error('%s cannot be read through rosbag, which finds it damaged: %s'
                            % (self.filename, _error_text(err))) from err

    def check_every_chunk(self, connections: Optional[Sequence] = None) -> None:
        """Read every chunk and check it whole; raise the damage found, if any.

        Messages are checked against their types on ``connections`` (default: all).
        """
        connections = self.connections if connections is None else connections
        wanted = {connection.id: self._rank[connection.id] for connection in connections}
        checkers = {connection.id: message_checker(connection) for connection in connections}
        with _read_errors(self.filename):
            for chunk in self._index.chunks:
                self._read_chunk(chunk, wanted, checkers)


def _error_text(err: BaseException) -> str:
    try:
        text = str(err)  # rosbag's exceptions may hold None, which str() refuses
    except TypeError:
        text = ''
    return text or type(err).__name__


@contextlib.contextmanager
def _read_errors(path: str):
    """Turn a failing read of the file (an I/O error) into a Lab3Error."""
    try:
        yield
    except OSError as err:
        raise Lab3Error('cannot read %s: %s' % (path, err.strerror or err)) from err
    except MemoryError as err:
        raise Lab3Error('cannot read %s: out of memory' % path) from err


def _deserialize(path: str, connection, msg_class: type, message: RawMessage):
    try:
        return msg_class().deserialize(message.data)
    except (genpy.DeserializationError, struct.error, ValueError, TypeError,
            UnicodeDecodeError) as err:
        raise bagrecord.damaged(path, 'a %s message on %s at %.9f s does not deserialize: %s'
                                % (connection.datatype, connection.topic,
                                   message.time.to_sec(), err)) from err


def _order_key(entry: tuple) -> tuple:
    return entry[0], entry[1]


def _chunks_in_time_order(chunks: Sequence) -> bool:
    latest_end = None
    for chunk in chunks:
        if latest_end is not None and chunk.start_ns < latest_end:
            return False
        if latest_end is None or chunk.end_ns > latest_end:
            latest_end = chunk.end_ns
    return True


# The functions bagio's callers use.

def bag_connections(bag: BagReader, topics: Sequence[str]) -> list:
    """Return the bag's connections on ``topics`` (leading slash optional), in bag order."""
    return bag.connections_on(list(topics)) if topics else []


def bag_topics(bag: BagReader) -> list:
    """Return the sorted topic names of a bag's connections (from its index)."""
    return sorted({connection.topic for connection in bag.connections})


def count_messages(bag: BagReader, connections: Sequence) -> int:
    """Count the messages on ``connections`` from the chunk infos."""
    return bag._count(connections)


def stream_raw_messages(bag: BagReader, connections: Sequence,
                        progress: Optional[Callable[[float], None]] = None
                        ) -> Iterator[RawMessage]:
    """Yield the messages on ``connections`` serialized, in rosbag's read order.

    The order is exactly ``rosbag.Bag.read_messages``': by record time, ties by connection
    order, then by position in the file. Only one chunk is held at a time. Every message
    is checked against its connection's type before it is yielded.

    Args:
        bag: a bag from ``open_bag``.
        connections: connections from ``bag_connections``.
        progress: called with the fraction of the bag read so far, after each chunk.

    Raises:
        Lab3Error: a damaged chunk or message, or a definition that does not parse.
    """
    return bag.stream(connections, progress)
