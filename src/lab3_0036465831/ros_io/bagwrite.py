"""Writing bags whole or not at all: a temporary name beside the bag, then a rename.

The stand-ins and converters (the FER and chase recordings, the CARMEN import) write
their bags through :func:`atomic_bag_writer`::

    with atomic_bag_writer(path) as bag:          # a rosbag.Bag in write mode
        bag.write(topic, message, t)
"""
import contextlib

import rosbag

from lab3_0036465831.output_file import atomic_output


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
