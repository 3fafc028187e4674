"""The screenshot tool misused: numbers that divide by zero or never end, a rejected capture."""
import glob
import os
import re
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


def test_a_rejected_capture_is_set_aside_not_left_beside_the_screenshot(tmp_path):
    """A capture that does not look like a map (here: RViz showing nothing) is refused; the
    old screenshot stays and no hidden .map_stage.new.png is left in its folder."""
    config = tmp_path / 'empty.rviz'
    config.write_text('Visualization Manager:\n  Class: ""\n  Displays: []\n'
                      '  Global Options:\n    Fixed Frame: odom\n')
    media = tmp_path / 'media'
    media.mkdir()
    out = media / 'map_stage.png'
    out.write_bytes(b'the old screenshot')
    logs = tmp_path / 'logs'
    done = subprocess.run([sys.executable, TOOL, 'stage', '--out', str(out), '--duration', '0.5',
                           '--config', str(config), '--log-dir', str(logs)],
                          capture_output=True, text=True, timeout=240, stdin=subprocess.DEVNULL)
    assert done.returncode == 1, done.stderr[-2000:]
    assert 'does not look like a map' in done.stderr
    assert 'Traceback' not in done.stderr
    assert sorted(os.listdir(str(media))) == ['map_stage.png']
    assert out.read_bytes() == b'the old screenshot'
    kept = re.search(r'the rejected capture is (\S+)', done.stderr).group(1)
    assert os.path.dirname(kept) == str(logs) and os.path.getsize(kept) > 0
    assert not glob.glob(str(tmp_path / '**' / '.*.new.png'), recursive=True)
