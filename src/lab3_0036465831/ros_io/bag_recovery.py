"""Recover a recording whose recorder was stopped before it closed the bag (NAME.bag.active).

The package reads bags with rosbag everywhere else; this is the one place that reads the
record format itself, for the one thing rosbag cannot do: a recorder killed (``kill -9``, a
crash, a power loss) leaves ``NAME.bag.active`` without an index, and ``rosbag reindex``
drops the chunk the recorder had open, which for a recording shorter than one chunk (768 KB
by default) is all of it. Here the file is walked record by record and every complete
message is written, through rosbag, to an ordinary indexed bag.

What a stopped recorder leaves, after the line ``#ROSBAG V2.0`` and a file header whose
``index_pos`` is 0 (a record is a header, ``uint32 length`` then fields ``uint32 length,
name=value``, and data, ``uint32 length`` then bytes; its ``op`` field says what it is):
complete chunks (op 5; uncompressed, bz2 or lz4) of connection records (op 7) and message
records (op 2), each followed by index data records (op 4); then possibly the chunk it had
open, whose header says 0 bytes and whose records, or compressed stream, run to the end of
the file; or a record cut off by the end of the file; or zeros where the file system had
not written the data. A complete record that is wrong is damage: a ``Lab3Error`` says what
and where. Messages are written as they are read: memory holds one chunk at most.
"""
import bz2
import contextlib
import os
import struct
from typing import Callable, Dict, Iterable, Iterator, NamedTuple, Optional, Tuple, Union

import genpy
import rosbag

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io.bagwrite import atomic_bag_writer

VERSION_LINE = b'#ROSBAG V2.0\n'
OP_MSG_DATA, OP_FILE_HEADER, OP_INDEX_DATA, OP_CHUNK, OP_CHUNK_INFO, OP_CONNECTION = range(2, 8)
COMPRESSIONS = ('none', 'bz2', 'lz4')
_U32 = struct.Struct('<I')
_FEED = 1 << 20  # bytes read from the file, or fed to a decompressor, at a time
MOST_HEADER = 1 << 16  # no record's header is near this long (a message's: 38 bytes)


#: A connection record: id, topic, connection header (names to bytes), where it is.
Connection = NamedTuple('Connection', [('id', int), ('topic', str),
                                       ('header', Dict[str, bytes]), ('pos', str)])
#: A message data record: its connection, time, serialized message, where it is.
Message = NamedTuple('Message', [('conn', int), ('secs', int), ('nsecs', int),
                                 ('data', bytes), ('pos', str)])


#: What :func:`recover` wrote, and what of the file it left out, in words (or None).
Recovered = NamedTuple('Recovered', [('messages', int), ('topics', int), ('first_ns', int),
                                     ('last_ns', int), ('left_out', Optional[str])])


def damaged(path: str, text: str) -> Lab3Error:
    return Lab3Error('%s is damaged: %s' % (path, text))


def _fields(buf, start: int, end: int, path: str, what: str) -> Dict[bytes, bytes]:
    """Parse the ``name=value`` fields in buf[start:end]."""
    fields = {}
    position = start
    while position < end:
        length = _U32.unpack_from(buf, position)[0] if position + 4 <= end else end
        if position + 4 + length > end:
            raise damaged(path, '%s has a header field that runs past the end of its header'
                          % what)
        name, equals, value = bytes(buf[position + 4:position + 4 + length]).partition(b'=')
        if not equals:
            raise damaged(path, '%s has a header field without "="' % what)
        fields[name] = value
        position += 4 + length
    return fields


def _field(fields: dict, name: bytes, layout: str, path: str, what: str):
    """A header field's value: text (layout 'text') or the numbers of a struct layout."""
    value = fields.get(name)
    if value is None:
        raise damaged(path, '%s has no %s field' % (what, name.decode()))
    if layout == 'text':
        try:
            return value.decode('utf-8')
        except UnicodeDecodeError:
            raise damaged(path, '%s has a %s field that is not UTF-8 text'
                          % (what, name.decode())) from None
    if len(value) != struct.calcsize(layout):
        raise damaged(path, '%s has a %s field of %d bytes, not %d'
                      % (what, name.decode(), len(value), struct.calcsize(layout)))
    values = struct.unpack(layout, value)
    return values if len(values) > 1 else values[0]


def check_recoverable(path: str) -> Tuple[int, int]:
    """Check that ``path`` is a bag left without an index; return where its records start,
    and where its index does (0 for none: a damaged one is not read).

    Raises:
        Lab3Error: missing, a directory, unreadable, empty, not a version 2.0 bag, one
            whose index rosbag reads, encrypted, or a damaged file header.
    """
    if os.path.isdir(path):
        raise Lab3Error('%s is a directory, not a bag file' % path)
    try:
        with open(path, 'rb') as f:
            head = f.read(64 * 1024)
            size = os.fstat(f.fileno()).st_size
    except OSError as err:
        raise Lab3Error('cannot read %s: %s' % (path, err.strerror or err)) from err
    if size == 0:
        raise Lab3Error('%s is empty (0 bytes), not a bag file' % path)
    if not head.startswith(VERSION_LINE):
        raise Lab3Error('%s is not a bag file: it does not start with the line "#ROSBAG V2.0"'
                        % path)
    start = len(VERSION_LINE)
    what = 'the file header at byte %d' % start
    (length,) = _U32.unpack_from(head.ljust(start + 4, b'\0'), start)
    if start + 8 + length > size:
        raise Lab3Error('%s ends at byte %d, inside its file header' % (path, size))
    if start + 8 + length > len(head):
        raise damaged(path, '%s says it is %d bytes long, more than the file header can be'
                      % (what, length))
    fields = _fields(head, start + 4, start + 4 + length, path, what)
    if _field(fields, b'op', 'B', path, what) != OP_FILE_HEADER:
        raise damaged(path, '%s is not a file header (op 3)' % what)
    index_pos = _field(fields, b'index_pos', '<Q', path, what)
    if fields.get(b'encryptor') == b'rosbag/AesCbcEncryptor':
        raise Lab3Error('%s is encrypted (rosbag/AesCbcEncryptor): its chunks cannot be read '
                        'without the key' % path)
    if index_pos != 0 and _rosbag_reads(path):
        raise Lab3Error('%s has an index (from byte %d): rosbag reads it as it is'
                        % (path, index_pos))
    return start + 8 + length + _U32.unpack_from(head, start + 4 + length)[0], index_pos


def _rosbag_reads(path: str) -> bool:
    """Tell whether rosbag finds an index it can read (not if cut short or damaged)."""
    try:
        rosbag.Bag(path).close()
    except rosbag.ROSBagUnindexedException:
        return False
    return True


class _Records:
    """The records of a run of bytes that comes in pieces (a chunk's data, or what of it
    decompresses), as they complete. Afterwards ``end`` is where the last complete one ends
    and ``stop`` why the run ended: None (at a record's end), 'cut' or 'zeros'."""

    def __init__(self, pieces: Iterable[bytes], length: Optional[int], path: str,
                 where: Callable[[int], str]) -> None:
        self._pieces, self._length, self._path, self._where = pieces, length, path, where
        self.end, self.stop = 0, None

    def __iter__(self) -> Iterator[Union[Connection, Message]]:
        buf, start, base = bytearray(), 0, 0
        for piece in self._pieces:
            buf += piece
            while len(buf) - start >= 8:
                header_length, after = struct.unpack_from('<II', buf, start)
                if header_length == 0 and after == 0:
                    self.end, self.stop = base + start, 'zeros'
                    return
                if header_length > MOST_HEADER:
                    raise damaged(self._path, 'the record %s has a header length of %d bytes, '
                                  'more than any record has' % (self._where(base + start),
                                                                header_length))
                record_end = start + 8 + header_length
                if len(buf) >= record_end:
                    record_end += _U32.unpack_from(buf, record_end - 4)[0]
                if self._length is not None and base + record_end > self._length:
                    self.end, self.stop = base + start, 'cut'  # no piece to come can finish it
                    return
                if len(buf) < record_end:
                    break
                yield self._record(buf, start, header_length, record_end, base + start)
                start = record_end
            del buf[:start]
            base += start
            start = 0
        self.end = base
        self.stop = 'cut' if buf else None

    def _record(self, buf, start, header_length, end, offset):
        what = 'the record ' + self._where(offset)
        header_end = start + 4 + header_length
        fields = _fields(buf, start + 4, header_end, self._path, what)
        op = _field(fields, b'op', 'B', self._path, what)
        data = bytes(buf[header_end + 4:end])
        if op == OP_CONNECTION:
            return connection_record(fields, data, self._path, what)
        if op != OP_MSG_DATA:
            raise damaged(self._path, '%s is of op %d; a chunk holds only messages (op 2) and '
                          'connections (op 7)' % (what, op))
        secs, nsecs = _field(fields, b'time', '<II', self._path, what)
        if nsecs >= 1000000000:
            raise damaged(self._path, '%s has a time of %d nanoseconds (at most 999999999)'
                          % (what, nsecs))
        return Message(_field(fields, b'conn', '<I', self._path, what), secs, nsecs, data, what)


def connection_record(fields: dict, data: bytes, path: str, what: str) -> Connection:
    """Build a connection from a connection record's header fields and data, as rosbag
    needs it: a topic, and a connection header with type, md5sum and message_definition."""
    topic = _field(fields, b'topic', 'text', path, what)
    if not topic:
        raise damaged(path, '%s has an empty topic' % what)
    inner = what + "'s connection header"
    header_fields = _fields(data, 0, len(data), path, inner)
    for name in (b'type', b'md5sum', b'message_definition'):
        _field(header_fields, name, 'text', path, inner)
    try:
        header = {name.decode('utf-8'): value for name, value in header_fields.items()}
    except UnicodeDecodeError:
        raise damaged(path, '%s has a field name that is not UTF-8 text' % inner) from None
    return Connection(_field(fields, b'conn', '<I', path, what), topic, header, what)


def _decompressed(raw: Iterable[bytes], compression: str, report: list) -> Iterator[bytes]:
    """Decompress pieces of a chunk as far as they decompress; report[0] says how it ended:
    'end' (the stream ended), 'error', or None (the pieces ended first)."""
    if compression == 'bz2':
        decompressor = bz2.BZ2Decompressor()
    else:
        import roslz4  # rosbag's lz4, from the same Debian or ROS package
        decompressor = roslz4.LZ4Decompressor()
    for piece in raw:
        try:
            yield decompressor.decompress(piece)
        except (OSError, ValueError, EOFError):
            report[0] = 'error'
            return
        if getattr(decompressor, 'eof', False):
            report[0] = 'end'
            return


class Walk:
    """Read the connections and messages of a bag left without an index, in file order.

    Iterate it for :class:`Connection` and :class:`Message` items; afterwards ``left_out``
    says what of the file was not read (None: nothing), ``compression`` is its first chunk's.
    """

    def __init__(self, f, path: str, first: int, index_pos: int = 0) -> None:
        self._f, self._path, self._first, self._index_pos = f, path, first, index_pos
        self._size = os.fstat(f.fileno()).st_size
        self.left_out: Optional[str] = None
        self.compression: Optional[str] = None

    def _tail(self, pos: int, stop: Optional[str]) -> None:
        """Say what is left out: the file from ``pos`` on (``stop`` as ``_Records`` says)."""
        if stop is not None or pos < self._size:
            self.left_out = 'the last %d bytes, from byte %d, %s' % (
                self._size - pos, pos, 'which start with zeros where a record should be (data '
                'the file system never wrote)' if stop == 'zeros'
                else 'a record that the end of the file cuts off')

    def _file_pieces(self, start: int, end: int) -> Iterator[bytes]:
        for pos in range(start, end, _FEED):
            self._f.seek(pos)
            yield self._f.read(min(_FEED, end - pos))

    def _header(self, pos: int):
        """Read the header of the record at ``pos``: (fields, data_pos, data_length), or
        None where the file ends in a record cut off (but for a chunk's data) or in zeros
        (``left_out`` says so)."""
        self._f.seek(pos)
        head = self._f.read(8)
        if head == bytes(8):
            return self._tail(pos, 'zeros')
        header_length = _U32.unpack_from(head)[0] if len(head) == 8 else self._size
        if pos + 8 + header_length > self._size:
            return self._tail(pos, 'cut')
        what = 'the record at byte %d' % pos
        if header_length > MOST_HEADER:
            raise damaged(self._path, '%s has a header length of %d bytes, more than any '
                          'record has' % (what, header_length))
        header = head[4:] + self._f.read(header_length)
        (data_length,) = _U32.unpack_from(header, header_length)
        data_pos = pos + 8 + header_length
        fields = _fields(header, 0, header_length, self._path, what)
        # A chunk the end of the file cuts off (a copy cut short) is read as far as its
        # records are whole, like the one a recorder left open.
        if data_pos + data_length > self._size and fields.get(b'op') != bytes([OP_CHUNK]):
            return self._tail(pos, 'cut')
        return fields, data_pos, data_length

    def __iter__(self) -> Iterator[Union[Connection, Message]]:
        path, pos = self._path, self._first
        # Where the index starts, only the index follows: no chunk is read past it.
        while pos < self._size and pos != self._index_pos:
            record = self._header(pos)
            if record is None:
                return
            fields, data_pos, data_length = record
            what = 'the record at byte %d' % pos
            op = _field(fields, b'op', 'B', path, what)
            if op == OP_CHUNK:
                what = 'the chunk at byte %d' % pos
                compression = _field(fields, b'compression', 'text', path, what)
                if compression not in COMPRESSIONS:
                    raise damaged(path, '%s has the unknown compression %r'
                                  % (what, compression[:20]))
                self.compression = self.compression or compression
                chunk_size = _field(fields, b'size', '<I', path, what)
                if chunk_size == 0 and data_length == 0:
                    yield from self._open_chunk(pos, data_pos, compression, 'left open')
                    return
                if data_pos + data_length > self._size:
                    yield from self._open_chunk(pos, data_pos, compression,
                                                'that the end of the file cuts off')
                    return
                yield from self._closed_chunk(pos, data_pos, data_length, chunk_size,
                                              compression)
            elif op == OP_CONNECTION:
                self._f.seek(data_pos)
                yield connection_record(fields, self._f.read(data_length), path, what)
            elif op not in (OP_INDEX_DATA, OP_CHUNK_INFO):
                raise damaged(path, '%s is of op %d, not a record that follows the file header'
                              % (what, op))
            pos = data_pos + data_length
        if pos != self._index_pos:  # the index itself holds no message
            self._tail(pos, None)

    def _closed_chunk(self, pos, data_pos, data_length, chunk_size, compression):
        path = self._path
        what = 'the %s chunk at byte %d' % (compression, pos)
        if compression == 'none':
            if chunk_size != data_length:
                raise damaged(path, '%s is %d bytes long, but its size field says %d'
                              % (what, data_length, chunk_size))
            pieces = self._file_pieces(data_pos, data_pos + data_length)
        else:
            self._f.seek(data_pos)
            report = [None]
            data = b''.join(_decompressed([self._f.read(data_length)], compression, report))
            if report[0] == 'error' or len(data) != chunk_size:
                raise damaged(path, '%s does not decompress to the %d bytes its header says'
                              % (what, chunk_size))
            pieces = [data]
        where = _where(compression, pos, data_pos)
        records = _Records(pieces, chunk_size, path, where)
        yield from records
        if records.stop is not None:  # a chunk that was closed holds complete records only
            raise damaged(path, 'the record %s %s' % (where(records.end), (
                'is zeros' if records.stop == 'zeros' else 'runs past the end of its chunk')))

    def _open_chunk(self, pos, data_pos, compression, how):
        """A chunk ``how`` (left open by the recorder, or cut off by the end of the file):
        its records, or stream, run to the end of the file."""
        pieces, report = self._file_pieces(data_pos, self._size), [None]
        if compression != 'none':
            pieces = _decompressed(pieces, compression, report)
        records = _Records(pieces, self._size - data_pos if compression == 'none' else None,
                           self._path, _where(compression, pos, data_pos))
        messages = 0
        for item in records:
            messages += isinstance(item, Message)
            yield item
        if compression == 'none':
            self._tail(data_pos + records.end, records.stop)
        elif report[0] != 'end' or records.stop is not None:
            self.left_out = ('what did not decompress of the %s chunk %s at byte %d (its %d '
                             'bytes to the end of the file gave %d messages)'
                             % (compression, how, pos, self._size - data_pos, messages))


def _where(compression: str, pos: int, data_pos: int) -> Callable[[int], str]:
    """Say where byte ``offset`` of a chunk's (decompressed) data is."""
    if compression == 'none':
        return lambda offset: 'at byte %d (in the chunk at byte %d)' % (data_pos + offset, pos)
    return lambda offset: ('at byte %d of the %s chunk at byte %d, decompressed'
                           % (offset, compression, pos))


class _Writer:
    """Write messages raw through rosbag, each under its recorded connection's header.

    rosbag's writer keeps one connection per topic, where a recording has one per publisher
    (two static transform broadcasters: two latched connections on /tf_static, each
    re-latched by ``rosbag play``). So before each write the topic's entry in the writer's
    private ``_topic_connections`` is set to that connection's, or cleared for rosbag to add
    it. Were it not a dict in some rosbag, a topic's connections would merge (as ``rosbag
    filter`` merges them)."""

    def __init__(self, bag) -> None:
        self._bag = bag
        self._written: dict = {}  # recorded connection id -> rosbag's connection
        self._raw: dict = {}  # recorded connection id -> (type, md5sum, a stand-in class)
        self.messages, self.first_ns, self.last_ns = 0, 1 << 64, -1
        self.topics: set = set()

    def write(self, connection: Connection, message: Message) -> None:
        topics = getattr(self._bag, '_topic_connections', None)
        topics = topics if isinstance(topics, dict) else {}
        written = self._written.get(connection.id)
        if written is None:
            topics.pop(connection.topic, None)
        else:
            topics[connection.topic] = written
        raw = self._raw.get(connection.id)
        if raw is None:
            datatype, md5sum = (connection.header[name].decode() for name in ('type', 'md5sum'))
            # A raw write asks the message class for nothing but its md5sum.
            raw = self._raw[connection.id] = (datatype, md5sum, type('Recorded', (), {
                '_type': datatype, '_md5sum': md5sum}))
        self._bag.write(connection.topic, (raw[0], message.data, raw[1], raw[2]),
                        genpy.Time(message.secs, message.nsecs), raw=True,
                        connection_header=connection.header)
        if written is None and connection.topic in topics:
            self._written[connection.id] = topics[connection.topic]
        time_ns = message.secs * 1000000000 + message.nsecs
        self.first_ns, self.last_ns = min(self.first_ns, time_ns), max(self.last_ns, time_ns)
        self.messages += 1
        self.topics.add(connection.topic)


def recover(path: str, output: str) -> Recovered:
    """Write every complete message of the unindexed bag ``path`` to the bag ``output``,
    whole or not at all, compressed as the recording's first chunk.

    Raises:
        Lab3Error: what :func:`check_recoverable` refuses, a damaged complete record (what
            and where), no complete message, or ``output`` cannot be written.
    """
    first, index_pos = check_recoverable(path)
    connections: Dict[int, Connection] = {}
    with open(path, 'rb') as f, contextlib.ExitStack() as output_file:
        walk = Walk(f, path, first, index_pos)
        writer = None
        for item in walk:
            if isinstance(item, Connection):
                known = connections.setdefault(item.id, item)
                if (known.topic, known.header) != (item.topic, item.header):
                    raise damaged(path, '%s declares connection %d again, unlike %s'
                                  % (item.pos, item.id, known.pos))
                continue
            connection = connections.get(item.conn)
            if connection is None:
                raise damaged(path, '%s is a message on connection %d, which no connection '
                              'record before it declares' % (item.pos, item.conn))
            if writer is None:
                writer = _Writer(output_file.enter_context(
                    atomic_bag_writer(output, walk.compression)))
            writer.write(connection, item)
        if writer is None:
            raise Lab3Error('%s holds no complete message: nothing to recover' % path)
    return Recovered(writer.messages, len(writer.topics), writer.first_ns, writer.last_ns,
                     walk.left_out)
