"""Pieces of the ROS 1 wire format, written exactly as genpy's generated serialize writes them.

Used by the message classes that keep a large array field as one numpy block
(``markers.ArrayMarker``, ``point_cloud.XYZCloud``) and write it in one call instead of
genpy's one call per element. Everything is little-endian, as ROS 1 serialises it.
"""
import struct

import numpy as np
from genpy.message import SerializationError, check_type

HEADER = struct.Struct('<3I')  # std_msgs/Header: seq, stamp.secs, stamp.nsecs
LENGTH = struct.Struct('<I')  # the length of a string or of a variable-length array
BOOL = struct.Struct('<B')


def write_header(buff, header) -> None:
    """Write a std_msgs/Header: seq, stamp, frame_id."""
    buff.write(HEADER.pack(header.seq, header.stamp.secs, header.stamp.nsecs))
    write_string(buff, header.frame_id)


def write_string(buff, text: str) -> None:
    """Write a string field: the length of its UTF-8 bytes, then the bytes."""
    data = text.encode('utf-8')
    buff.write(LENGTH.pack(len(data)))
    buff.write(data)


def write_block(buff, array: np.ndarray, count: int) -> None:
    """Write a variable-length array field: ``count`` elements, then the array's bytes.

    Args:
        buff: the buffer (BytesIO or a binary file).
        array: a C-contiguous array whose bytes are the elements in wire format (the
            caller picks a little-endian dtype).
        count: the number of elements the array field holds (points, not floats).
    """
    buff.write(LENGTH.pack(count))
    buff.write(array.reshape(-1).view(np.uint8))


def check_fields(message, exc, plain_values) -> None:
    """Diagnose a serialisation error as genpy's ``_check_types`` does, field by field.

    Args:
        message: the message that failed to serialise.
        exc: the underlying error, raised as a SerializationError when no field explains it.
        plain_values: {field name: the value as genpy holds it} for the fields the message
            keeps as numpy blocks (genpy's check wants a list or bytes there).

    Raises:
        genpy.SerializationError: naming the bad field, or wrapping ``exc``.
    """
    for name, field_type in zip(message.__slots__, message._slot_types):
        check_type(name, field_type,
                   plain_values[name] if name in plain_values else getattr(message, name))
    if exc:
        raise SerializationError(str(exc))
