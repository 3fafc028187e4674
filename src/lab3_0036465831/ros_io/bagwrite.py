"""Writing bags: whole or not at all, with memory that stays flat however long they are.

Every bag the package writes (process_turtle_chase.py's output, the FER and chase
stand-ins, the CARMEN import) goes through :func:`atomic_bag_writer`::

    with atomic_bag_writer(path) as bag:          # a rosbag.Bag in write mode
        bag.write(topic, message, t)
        trim_write_index(bag)
"""
import contextlib

import rosbag

from lab3_0036465831.output_file import atomic_output

_TRIM_EVERY = 20000


@contextlib.contextmanager
def atomic_bag_writer(path: str, compression: str = rosbag.Compression.NONE):
    """Write a bag under a temporary name beside ``path``; rename it there when complete.

    If the block raises, the temporary file is removed and ``path`` is left as it was; an
    OSError (a full disk, a file size limit) becomes a Lab3Error naming ``path``. See
    :func:`~lab3_0036465831.output_file.atomic_output`.

    Args:
        path: the bag to create or replace.
        compression: rosbag compression ('none', 'bz2' or 'lz4').

    Yields:
        The open ``rosbag.Bag`` in write mode.
    """
    with atomic_output(path) as tmp_path:
        bag = rosbag.Bag(tmp_path, 'w', compression=compression)
        try:
            yield bag
        finally:
            bag.close()


def trim_write_index(bag: rosbag.Bag, every: int = _TRIM_EVERY) -> None:
    """Let a bag being written forget its in-memory index, so memory stays flat.

    rosbag's writer keeps an index entry for each message written only to answer queries on
    the open bag (it writes the file's index from per-chunk indexes). Call this after each
    write; it clears the index every ``every`` messages. This is the one place the package
    touches a private attribute of rosbag (``_connection_indexes``, a dict of lists): if
    it is not that, nothing is trimmed and the bag is written all the same.
    """
    indexes = getattr(bag, '_connection_indexes', None)
    if not isinstance(indexes, dict):
        return
    lists = list(indexes.values())
    if not all(isinstance(index, list) for index in lists):
        return
    if sum(len(index) for index in lists) >= every:
        for index in lists:
            del index[:]
