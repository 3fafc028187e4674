"""Check that bytes are exactly one serialized message of a type, before deserializing them.

genpy's ``deserialize`` trusts the lengths inside the bytes: a string or array length that
runs past the end gives a short value, not an error, and bytes after the end are ignored.
The checker walks the lengths of the type's layout instead, so a message that does not fit
its connection's definition is found, with the reason.
"""
import struct
from typing import Callable, Dict, Optional, Union

from lab3_0036465831.errors import Lab3Error

_PRIMITIVE_SIZES = {'bool': 1, 'int8': 1, 'uint8': 1, 'byte': 1, 'char': 1, 'int16': 2,
                    'uint16': 2, 'int32': 4, 'uint32': 4, 'int64': 8, 'uint64': 8,
                    'float32': 4, 'float64': 8, 'time': 8, 'duration': 8}
_U32 = struct.Struct('<I').unpack_from
_STRING = 'string'

#: The size of every message of a fixed-size type, or a function of (buffer, start, end)
#: that says what is wrong with buffer[start:end] as one message (None if nothing).
Checker = Union[int, Callable[[bytes, int, int], Optional[str]]]


class _Overrun(Exception):
    pass


def message_checker(datatype: str, classes: Dict[str, type]) -> Checker:
    """Return the checker of serialized ``datatype`` messages.

    Args:
        datatype: the message type, e.g. 'sensor_msgs/LaserScan'.
        classes: the genpy classes of it and of every type it holds, by name (what
            ``genpy.dynamic.generate_dynamic`` returns).

    Raises:
        Lab3Error: the type holds a type that ``classes`` lacks, or holds itself.
    """
    steps = _layout(datatype, classes, ())
    if isinstance(steps, int):
        return steps

    def check(buf: bytes, start: int, end: int) -> Optional[str]:
        try:
            position = _skip(steps, buf, start, end)
        except _Overrun:
            return ('a length inside its %d bytes runs past their end (not one %s)'
                    % (end - start, datatype))
        if position != end:
            return ('%d bytes are left over after one %s of %d bytes'
                    % (end - position, datatype, position - start))
        return None
    return check


def _layout(datatype: str, classes: Dict[str, type], inside: tuple):
    """Return the byte size of a fixed-size type, else its list of steps for ``_skip``.

    A step is a fixed number of bytes, ``_STRING``, or (count or None, element layout).
    """
    if datatype in inside:
        raise Lab3Error('the type %s holds itself' % datatype)
    msg_class = classes.get(datatype)
    if msg_class is None:
        raise Lab3Error('the definition of %s is missing' % datatype)
    steps = []
    for slot_type in msg_class._slot_types:
        base, bracket, rest = slot_type.partition('[')
        element = _element_layout(base, classes, inside + (datatype,))
        if bracket:
            count = int(rest[:-1]) if rest[:-1] else None
            if count is not None and isinstance(element, int):
                _append(steps, count * element)
            else:
                steps.append((count, element))
        elif isinstance(element, int):
            _append(steps, element)
        elif element == _STRING:
            steps.append(_STRING)
        else:
            steps.extend(element)
    if all(isinstance(step, int) for step in steps):
        return sum(steps)
    return steps


def _element_layout(base: str, classes: Dict[str, type], inside: tuple):
    if base in _PRIMITIVE_SIZES:
        return _PRIMITIVE_SIZES[base]
    if base == _STRING:
        return _STRING
    return _layout(base, classes, inside)


def _append(steps: list, size: int) -> None:
    if steps and isinstance(steps[-1], int):
        steps[-1] += size
    else:
        steps.append(size)


def _skip(steps: list, buf: bytes, position: int, end: int) -> int:
    """Return where the message laid out by ``steps`` from ``position`` ends."""
    for step in steps:
        if step.__class__ is int:
            position += step
        elif step is _STRING:
            if position + 4 > end:
                raise _Overrun()
            position += 4 + _U32(buf, position)[0]
        else:
            count, element = step
            if count is None:
                if position + 4 > end:
                    raise _Overrun()
                count = _U32(buf, position)[0]
                position += 4
            if element.__class__ is int:
                position += count * element
            elif element is _STRING:
                for _ in range(count):
                    if position + 4 > end:
                        raise _Overrun()
                    position += 4 + _U32(buf, position)[0]
            else:
                # Each element holds a length field, so a damaged count ends in an overrun
                # after at most (end - position) / 4 turns.
                for _ in range(count):
                    position = _skip(element, buf, position, end)
        if position > end:
            raise _Overrun()
    return position
