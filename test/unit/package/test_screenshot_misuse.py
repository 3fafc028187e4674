"""The screenshot tool misused: numbers that divide by zero or never end (refused before
anything starts; a rejected capture, which needs RViz, is among the integration tests)."""
import os
import subprocess
import sys

import pytest

from lab3_testing.paths import TOOLS

TOOL = os.path.join(TOOLS, 'screenshot.py')


@pytest.mark.parametrize('what, option, value', [
    ('fer', '--rate', '0'), ('fer', '--rate', '-3'), ('fer', '--rate', 'nan'),
    ('stage', '--speedup', '0'), ('stage', '--duration', '-1'), ('stage', '--duration', 'inf'),
])
def test_a_rate_or_duration_of_zero_negative_or_endless_is_refused(
        tmp_path, what, option, value):
    """--rate 0 and --speedup 0 ended in a ZeroDivisionError after starting RViz."""
    out = tmp_path / 'map.png'
    done = subprocess.run([sys.executable, TOOL, what, '--out', str(out), option, value],
                          capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL)
    assert done.returncode == 2
    assert 'argument %s: must be a positive number (finite, above 0)' % option in done.stderr
    assert 'Traceback' not in done.stderr
    assert os.listdir(str(tmp_path)) == []
