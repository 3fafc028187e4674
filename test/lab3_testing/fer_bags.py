"""The FER stand-in bag for the unit tests: generated once a session, and make data's.

Generating the whole bag takes a while (ray casting ten thousand scans); the tests that read
it share one generation (a session fixture in test/unit/conftest.py), and the check that
the tool is deterministic compares a generation with the one `make data` wrote when that
one is newer than every source it could depend on.
"""
import os
import sys

from lab3_testing import paths

NAME = 'fer-bc-ground-floor.bag'   # the course's name: the answer sheet reads it
MAKE_DATA_PYTHON = '/usr/bin/python3'  # what make data runs the tool with (tools/rosenv)
# Everything the tool may read: the package's library and the tool itself.
_SOURCES = (os.path.join(paths.REPO, 'src'), os.path.join(paths.TOOLS, 'make_fer_bag.py'))


def generate(folder):
    """Write the FER bag (with its floor plan files) into ``folder``; return its path."""
    import make_fer_bag   # tools/ is on the path (test/conftest.py)
    path = os.path.join(str(folder), NAME)
    if make_fer_bag.main(['--output', path]) != 0:
        raise AssertionError('make_fer_bag.py failed to write %s' % path)
    return path


def _newest_source():
    newest = 0.0
    for source in _SOURCES:
        if os.path.isfile(source):
            newest = max(newest, os.path.getmtime(source))
        for folder, _, files in os.walk(source):
            for name in files:
                if name.endswith('.py'):
                    newest = max(newest, os.path.getmtime(os.path.join(folder, name)))
    return newest


def made_by_make_data():
    """Return data/'s FER bag when it is newer than every source and this is the Python
    make data runs (the machine's), else None.

    On another Python (the Noetic lane's 3.8 and its numpy) the last bits of some poses
    differ: the bag is the same tool's output, not the same bytes.
    """
    if os.path.realpath(sys.executable) != os.path.realpath(MAKE_DATA_PYTHON):
        return None
    if os.path.isfile(paths.FER_BAG) and os.path.getmtime(paths.FER_BAG) > _newest_source():
        return paths.FER_BAG
    return None
