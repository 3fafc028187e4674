"""Reading bags with rosbag, and one clear line for a bag that rosbag cannot read.

Every command of the package reads bags with rosbag, the field's library, through its
public API (``rosbag.Bag``, ``read_messages``, ``get_type_and_topic_info``,
``get_message_count``, ``get_start_time``). What rosbag raises on a bad bag (not a bag,
no index, a damaged chunk, a message that does not deserialize) is turned here into one
:class:`~lab3_0036465831.errors.Lab3Error` naming the bag and the reason, which a command
prints as its one line before it exits with status 1::

    with bagio.open_bag(path) as bag:              # a rosbag.Bag
        for topic, message, t in bag.read_messages(topics=[...]):
            ...

A script that opens ``rosbag.Bag`` itself reads under ``with bagio.reading_errors(path):``.
"""
import contextlib
import os
import traceback
from typing import Iterator, List

import genpy
import rosbag

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io.frames import canonical_topic

#: Where the errors of a bad bag come from: rosbag, the message classes it makes, the
#: decompressors it calls.
_READING_MODULES = ('rosbag', 'genpy', 'genmsg', 'roslz4', 'bz2')

UNINDEXED = ('%s has no index that rosbag can read (its recorder was stopped before it closed '
             'the bag, the file is cut short, or its index is damaged): bag_recover.py %s '
             'writes the complete messages it holds to a new bag (rosbag reindex keeps only '
             'the chunks the recorder closed)')


@contextlib.contextmanager
def reading_errors(path: str) -> Iterator[None]:
    """Turn what rosbag raises while it reads the bag ``path`` into one Lab3Error.

    Errors of the block's own code pass unchanged, and so do those of a bag being written
    in it (a full disk is the output's error, not the input's).

    Raises:
        Lab3Error: ``path`` is missing, a directory or unreadable, or rosbag cannot read it.
    """
    if not os.path.exists(path):
        raise Lab3Error('no such file: %s' % path)
    if os.path.isdir(path):
        raise Lab3Error('%s is a directory, not a bag file' % path)
    if not os.access(path, os.R_OK):
        raise Lab3Error('cannot read %s: permission denied' % path)
    try:
        yield
    except rosbag.ROSBagUnindexedException as err:
        raise Lab3Error(UNINDEXED % (path, path)) from err
    except Exception as err:  # noqa: B902 - whatever rosbag raises, told apart below
        if isinstance(err, Lab3Error) or not _raised_reading(err):
            raise
        raise Lab3Error('cannot read bag %s: %s' % (path, _reason(err))) from err


@contextlib.contextmanager
def open_bag(path: str) -> Iterator[rosbag.Bag]:
    """Open a bag with rosbag for reading; rosbag's errors in the block become a Lab3Error."""
    with reading_errors(path), rosbag.Bag(path) as bag:
        yield bag


def _raised_reading(err: BaseException) -> bool:
    """Tell whether ``err`` was raised inside rosbag while it read (not while it wrote)."""
    inside = False
    for frame, _ in traceback.walk_tb(err.__traceback__):
        owner = frame.f_locals.get('self')
        if isinstance(owner, rosbag.Bag) and getattr(owner, 'mode', None) in ('w', 'a'):
            return False
        module = frame.f_globals.get('__name__') or ''
        inside = inside or module.split('.')[0] in _READING_MODULES
    return inside


def _reason(err: BaseException) -> str:
    """Say in a few words what rosbag found wrong."""
    try:
        text = str(err).strip()
    except TypeError:  # rosbag's exceptions may hold None, which str() refuses
        text = ''
    text = text.splitlines()[0] if text else ''
    if isinstance(err, genpy.DeserializationError):
        return 'a message does not deserialize: %s' % text
    if isinstance(err, rosbag.ROSBagException) and text:
        return text
    return '%s: %s' % (type(err).__name__, text) if text else type(err).__name__


def bag_topics(bag: rosbag.Bag) -> List[str]:
    """Return the sorted names of the topics in a bag."""
    return sorted(bag.get_type_and_topic_info().topics)


def topic_names(bag: rosbag.Bag, topic: str) -> List[str]:
    """Return the bag's spellings of ``topic`` ('scan' and '/scan' name one topic)."""
    wanted = canonical_topic(topic)
    return [name for name in bag_topics(bag) if canonical_topic(name) == wanted]


def topics_text(bag: rosbag.Bag) -> str:
    """List a bag's topics for an error message ('none' for a bag without any)."""
    return ', '.join(bag_topics(bag)) or 'none'
