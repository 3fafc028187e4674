"""Fixtures of the package tests: generated chase recordings."""
import pytest

from lab3_0036465831.standins import chase_recording

from lab3_testing.chase_runs import SESSION_SECONDS
from lab3_testing.in_process import generate_chase


@pytest.fixture(scope='module')
def sessions(tmp_path_factory):
    """One generated recording of each kind, in its own directory (tools/make_chase_bags.py's
    main called in the test's process)."""
    return {kind: generate_chase(tmp_path_factory.mktemp(kind), kind, 5, SESSION_SECONDS)
            for kind in chase_recording.SESSION_KINDS}
