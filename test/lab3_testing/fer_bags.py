"""The FER stand-in bag for the unit tests: generated once a session, and make data's.

Generating the whole bag takes a while (ray casting ten thousand scans); the tests that read
it share one generation (a session fixture in test/unit/conftest.py), and the check that
the tool is deterministic compares a generation with another run's, kept while no source
it could depend on is newer: `make data`'s, or one kept in the workspace for another
Python.
"""
import hashlib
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


def another_generation(scratch):
    """Return the path of a FER bag that another run of the tool wrote.

    On the Python make data runs the tool with (the machine's), that is data/'s bag when it
    is newer than every source. On another Python (the Noetic lane's 3.8 and its numpy,
    whose last bits of some poses differ: the bag is the same tool's output, not the same
    bytes) it is a generation kept in the workspace for that interpreter, made again when a
    source is newer. Otherwise the tool runs again into ``scratch``.
    """
    if os.path.realpath(sys.executable) == os.path.realpath(MAKE_DATA_PYTHON):
        if _fresh(paths.FER_BAG):
            return paths.FER_BAG
        return generate(scratch)
    workspace = os.environ.get('LAB3_WS')
    if not workspace:
        return generate(scratch)
    folder = os.path.join(workspace, 'fer_bags', 'python%d.%d-%s' % (
        sys.version_info[0], sys.version_info[1],
        hashlib.sha1(os.path.realpath(sys.executable).encode()).hexdigest()[:10]))
    kept = os.path.join(folder, NAME)
    if not _fresh(kept):
        os.makedirs(folder, exist_ok=True)
        generate(folder)
    return kept


def _fresh(path):
    return os.path.isfile(path) and os.path.getmtime(path) > _newest_source()
