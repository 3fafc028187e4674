"""The screenshot tool end to end: a short Stage run captured from the real RViz, and a
capture that does not look like a map set aside."""
import glob
import os
import re
import subprocess
import sys

import pytest

from lab3_0036465831.reporting import rviz_image
from lab3_testing.paths import TOOLS

TOOL = os.path.join(TOOLS, 'screenshot.py')


def test_a_short_stage_run_gives_a_map_frame_and_a_two_topic_bag(tmp_path):
    import rosbag
    out = tmp_path / 'map_stage.png'
    prefix = tmp_path / 'bags' / 'stage_exploration'
    prefix.parent.mkdir()
    old = tmp_path / 'bags' / 'stage_exploration_2000-01-01-00-00-00.bag'
    old.write_bytes(b'an older recording')
    done = subprocess.run(
        [sys.executable, TOOL, 'stage', '--out', str(out),
         '--duration', '12', '--speedup', '4', '--record', str(prefix)],
        capture_output=True, text=True, timeout=240, stdin=subprocess.DEVNULL)
    assert done.returncode == 0, done.stderr[-2000:]
    assert 'Wrote' in done.stdout and 'map points' in done.stdout
    assert rviz_image.map_frame_problems(rviz_image.load_png(str(out))) == []
    bags = glob.glob(str(prefix) + '_*.bag')
    assert len(bags) == 1 and not old.exists(), 'the new recording replaces the old one'
    with rosbag.Bag(bags[0]) as bag:
        info = bag.get_type_and_topic_info()
    assert set(info.topics) == {'/tf', '/base_scan'}
    assert info.topics['/base_scan'].message_count > 50
    assert not glob.glob(str(tmp_path / '.*.new.png'))


@pytest.mark.parametrize('what, option, missing, reason', [
    ('fer', '--bag', 'missing.bag', 'no bag'),
    ('stage', '--world', 'missing.world', 'no world file'),
])
def test_a_failed_run_leaves_the_old_screenshot_and_says_why(
        tmp_path, what, option, missing, reason):
    out = tmp_path / ('map_%s.png' % what)
    out.write_bytes(b'the old screenshot')
    done = subprocess.run(
        [sys.executable, TOOL, what, '--out', str(out),
         option, str(tmp_path / missing)],
        capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL)
    assert done.returncode == 1
    assert reason in done.stderr and 'Traceback' not in done.stderr
    assert out.read_bytes() == b'the old screenshot'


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
