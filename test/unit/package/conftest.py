"""Fixtures of the package tests: generated chase recordings."""
import pytest

from lab3_0036465831.standins import chase_recording

from lab3_testing.chase_runs import generate


@pytest.fixture(scope='module')
def sessions(tmp_path_factory):
    """One generated recording of each kind, in its own directory."""
    made = {}
    for kind in chase_recording.SESSION_KINDS:
        directory = tmp_path_factory.mktemp(kind)
        made[kind] = generate(directory, kind)
    return made
