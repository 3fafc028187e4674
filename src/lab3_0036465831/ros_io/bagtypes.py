"""The message types of a bag's connections, built from the definitions the bag holds.

A bag carries each connection's full message definition, so its messages can be read
without the message packages installed: genpy builds the classes from the text, and
:mod:`~lab3_0036465831.ros_io.msgcheck` the check of their serialized bytes. Each is built
once per (type, md5sum, definition). A definition that does not parse, or that does not
give the md5sum the connection states, is a ``Lab3Error`` naming the bag and connection.
"""
from typing import Dict

import genpy.dynamic

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io import msgcheck

_CLASSES: Dict[tuple, tuple] = {}


def _classes(connection) -> tuple:
    """Return (the class, every class its definition makes, its checker), built once."""
    key = (connection.datatype, connection.md5sum, connection.msg_def)
    found = _CLASSES.get(key)
    if found is not None:
        return found
    cannot = '%s: cannot decode the type %s of topic %s from its definition in the bag ' \
        '(connection %d): ' % (connection.bag, connection.datatype, connection.topic,
                               connection.id)
    try:
        classes = genpy.dynamic.generate_dynamic(connection.datatype, connection.msg_def)
        msg_class = classes[connection.datatype]
    # genpy compiles the definition into Python: a damaged one can fail in many ways.
    except Exception as err:  # noqa: B902
        text = str(err).splitlines()[0] if str(err).strip() else type(err).__name__
        raise Lab3Error(cannot + text) from err
    if connection.md5sum != '*' and msg_class._md5sum != connection.md5sum:
        raise Lab3Error('%s: the definition of %s in the bag does not give its md5sum '
                        '(connection %d on %s): it gives %s, the connection says %s (a damaged '
                        'connection record, or a bag older than its message definitions)'
                        % (connection.bag, connection.datatype, connection.id,
                           connection.topic, msg_class._md5sum, connection.md5sum))
    try:
        checker = msgcheck.message_checker(connection.datatype, classes)
    except Lab3Error as err:
        raise Lab3Error(cannot + str(err)) from err
    found = _CLASSES[key] = (msg_class, classes, checker)
    return found


def message_class(connection) -> type:
    """Return the genpy class of a connection's type, built from the bag's definition.

    Raises:
        Lab3Error: the definition does not parse, or does not give the connection's md5sum.
    """
    return _classes(connection)[0]


def message_checker(connection) -> msgcheck.Checker:
    """Return the checker of a connection's serialized messages (see ``msgcheck``)."""
    return _classes(connection)[2]
