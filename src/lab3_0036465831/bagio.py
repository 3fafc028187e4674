"""Reading and writing bags safely: clear errors for bad input, never a half-written file."""
import contextlib
import os
import tempfile

import rosbag

from lab3_0036465831.errors import Lab3Error


def open_bag(path: str) -> rosbag.Bag:
    """Open a bag for reading, turning every way it can be unusable into a Lab3Error.

    Args:
        path: the bag file.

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
        return rosbag.Bag(path, 'r')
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
        os.replace(tmp_path, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.remove(tmp_path)
        raise
