"""The Noetic lane's versions, as test/noetic/requirements.txt states them (once)."""
import os
import re

from lab3_testing.paths import REPO

REQUIREMENTS = os.path.join(REPO, 'test', 'noetic', 'requirements.txt')
# The libraries the package itself uses, whose versions README.md names.
LIBRARIES = ('numpy', 'matplotlib', 'Pillow', 'PyYAML')


def python_version() -> str:
    """Return the lane's Python, 'X.Y', from the file's first line ('# Python X.Y')."""
    with open(REQUIREMENTS) as stream:
        match = re.fullmatch(r'# Python (\d+\.\d+)\n', stream.readline())
    assert match, '%s must start with "# Python X.Y"' % REQUIREMENTS
    return match.group(1)


def pins() -> dict:
    """Return name -> version of every requirement (each pinned with ==)."""
    with open(REQUIREMENTS) as stream:
        lines = [line.split('#')[0].strip() for line in stream]
    pinned = dict(line.split('==') for line in lines if line)
    assert all(re.fullmatch(r'[A-Za-z0-9_.-]+', name) for name in pinned), pinned
    return pinned
