"""Records of the ROS bag format 2.0: header fields, typed values, connection records.

A record is a header (a uint32 length, then fields ``uint32 length, name=value``) and data
(a uint32 length, then bytes); its ``op`` field says what it is. Each reader here checks
every length against where the record must end, and every field for its presence and size,
so a damaged record gives a ``Lab3Error`` that says what is wrong and where (``what``, as
the caller names the record), never a traceback or a huge allocation.
"""
import struct
from typing import NamedTuple, Optional, Tuple

from lab3_0036465831.errors import Lab3Error

OP_MSG_DATA = 2
OP_FILE_HEADER = 3
OP_INDEX_DATA = 4
OP_CHUNK = 5
OP_CHUNK_INFO = 6
OP_CONNECTION = 7

U32 = struct.Struct('<I')
_U64 = struct.Struct('<Q')
_TIME = struct.Struct('<II')
NSEC = 1000000000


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


def damaged(path: str, text: str) -> Lab3Error:
    """Return the error for a damaged bag: its name, what is wrong and where."""
    return Lab3Error('%s is damaged: %s' % (path, text))


class Incomplete(Exception):
    """A record runs past the end of the file: where a cut-off recording ends."""


def parse_fields(buf: bytes, start: int, end: int, path: str, what: str) -> dict:
    """Parse ``name=value`` fields in buf[start:end]; names to values (both bytes)."""
    fields = {}
    position = start
    while position < end:
        if position + 4 > end:
            raise damaged(path, '%s: a field length at byte %d runs past the end of the header'
                          % (what, position - start))
        (length,) = U32.unpack_from(buf, position)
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


def field_bytes(fields: dict, name: bytes, size: Optional[int], path: str, what: str) -> bytes:
    value = fields.get(name)
    if value is None:
        raise damaged(path, '%s has no %s field' % (what, name.decode()))
    if size is not None and len(value) != size:
        raise damaged(path, '%s: its %s field is %d bytes, not %d'
                      % (what, name.decode(), len(value), size))
    return value


def field_u8(fields: dict, name: bytes, path: str, what: str) -> int:
    return field_bytes(fields, name, 1, path, what)[0]


def field_u32(fields: dict, name: bytes, path: str, what: str) -> int:
    return U32.unpack(field_bytes(fields, name, 4, path, what))[0]


def field_u64(fields: dict, name: bytes, path: str, what: str) -> int:
    return _U64.unpack(field_bytes(fields, name, 8, path, what))[0]


def field_time_ns(fields: dict, name: bytes, path: str, what: str) -> int:
    secs, nsecs = _TIME.unpack(field_bytes(fields, name, 8, path, what))
    if nsecs >= NSEC:
        raise damaged(path, '%s: its %s field has %d nanoseconds (at most 999999999)'
                      % (what, name.decode(), nsecs))
    return secs * NSEC + nsecs


def field_text(fields: dict, name: bytes, path: str, what: str) -> str:
    value = field_bytes(fields, name, None, path, what)
    try:
        return value.decode('utf-8')
    except UnicodeDecodeError as err:
        raise damaged(path, '%s: its %s field is not UTF-8 text (%s)'
                      % (what, name.decode(), err.reason)) from err


def read_record_header(f, pos: int, limit: int, path: str, what: str
                       ) -> Tuple[dict, int, int]:
    """Read the header of the record at ``pos``, which must end by ``limit``.

    Returns:
        (its fields, the offset of its data, the data's length).

    Raises:
        Incomplete: the record runs past ``limit`` (the caller says why that is wrong).
        Lab3Error: a malformed header.
    """
    f.seek(pos)
    head = f.read(4)
    if pos + 4 > limit or len(head) < 4:
        raise Incomplete()
    (header_length,) = U32.unpack(head)
    if pos + 8 + header_length > limit:
        raise Incomplete()
    buf = f.read(header_length + 4)
    if len(buf) < header_length + 4:
        raise Incomplete()
    fields = parse_fields(buf, 0, header_length, path, what)
    (data_length,) = U32.unpack_from(buf, header_length)
    data_pos = pos + 8 + header_length
    if data_pos + data_length > limit:
        raise Incomplete()
    return fields, data_pos, data_length


def record_header(f, pos: int, limit: int, path: str, what: str, past: str
                  ) -> Tuple[dict, int, int]:
    """``read_record_header`` with a record past ``limit`` reported as ``past`` says."""
    try:
        return read_record_header(f, pos, limit, path, what)
    except Incomplete:
        raise damaged(path, '%s runs past %s' % (what, past)) from None


def expect_record(f, pos: int, limit: int, path: str, what: str, past: str, op: int,
                  name: str) -> Tuple[dict, int, int]:
    """``record_header`` for a record that must be of ``op`` (a ``name``)."""
    fields, data_pos, data_length = record_header(f, pos, limit, path, what, past)
    found = field_u8(fields, b'op', path, what)
    if found != op:
        raise damaged(path, '%s is a record of op %d, not a %s (op %d)'
                      % (what, found, name, op))
    return fields, data_pos, data_length


def connection_record(path: str, what: str, fields: dict, data: bytes) -> Connection:
    """Build a connection from a connection record's header fields and data."""
    conn_id = field_u32(fields, b'conn', path, what)
    topic = field_text(fields, b'topic', path, what)
    header_fields = parse_fields(data, 0, len(data), path, what + "'s connection header")
    header = {}
    for name, value in header_fields.items():
        try:
            header[name.decode('utf-8')] = value
        except UnicodeDecodeError as err:
            raise damaged(path, "%s's connection header has a field name that is not UTF-8 "
                          'text' % what) from err
    inner = what + "'s connection header"
    return Connection(conn_id, topic, field_text(header_fields, b'type', path, inner),
                      field_text(header_fields, b'md5sum', path, inner),
                      field_text(header_fields, b'message_definition', path, inner), header, path)
