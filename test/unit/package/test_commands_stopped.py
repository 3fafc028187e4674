"""Commands stopped or misused as users do: kill, timeout, a closed terminal, bad numbers.

A command stopped while it writes must leave no file behind, not even its temporary one,
and end with one line, no traceback (the command runs as its own process, which the test
signals); an argument that would make it run forever is refused (the tool's main() called
in this process: argparse refuses it before any work).
"""
import math
import os
import signal

import genpy
import pytest
import rosbag

import make_chase_bags
from lab3_0036465831.standins.turtlesim_model import pose_class
from lab3_testing.in_process import run_main
from lab3_testing.processes import signal_while_writing
from lab3_testing.paths import SCRIPTS

CHASE_SCRIPT = os.path.join(SCRIPTS, 'process_turtle_chase.py')
# A long chase: seconds of writing (about 5 s of CPU on Python 3.11 here), in which the
# test, freezing the command at each look, finds it writing.
POSES = 40000


@pytest.fixture(scope='module')
def long_chase(tmp_path_factory):
    """A bz2 chase bag of POSES chaser poses (and a target every 10th)."""
    path = str(tmp_path_factory.mktemp('long') / 'long_chase.bag')
    pose = pose_class()
    with rosbag.Bag(path, 'w', compression='bz2') as bag:
        for index in range(POSES):
            stamp = genpy.Time.from_sec(10.0 + 0.016 * index)
            bag.write('/turtle1/pose', pose(x=5.0 + math.cos(0.001 * index),
                                            y=5.0 + math.sin(0.001 * index)), stamp)
            if index % 10 == 0:
                bag.write('/turtle2/pose', pose(x=5.0, y=5.0), stamp)
    return path


@pytest.mark.parametrize('signum', [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_a_chase_stopped_mid_write_leaves_nothing(tmp_path, long_chase, signum):
    """kill, timeout (SIGTERM) or a closed terminal (SIGHUP) end it as Ctrl-C does."""
    bag = str(tmp_path / 'chase.bag')
    os.link(long_chase, bag)
    # Sent while the processed bag is being written under its temporary name.
    process, stdout, stderr = signal_while_writing([CHASE_SCRIPT, bag, '/turtle2/pose'],
                                                   tmp_path, signum)
    assert process.returncode == 128 + signum, stderr
    assert stdout == ''
    assert stderr.splitlines() == [
        'process_turtle_chase.py: interrupted; no output bag written'], stderr
    assert sorted(os.listdir(str(tmp_path))) == ['chase.bag']


@pytest.mark.parametrize('duration', ['inf', 'nan', '0', '-5', 'soon'])
def test_a_chase_recording_of_no_or_endless_length_is_refused(tmp_path, duration):
    """--duration inf ran until the disk was full; 0 and -5 wrote an empty recording."""
    result = run_main(make_chase_bags.main, ['--kind', 'mouse', '--duration', duration,
                                             '--out-dir', tmp_path])
    assert result.returncode == 2
    assert 'argument --duration: ' in result.stderr.splitlines()[-1]
    assert 'Traceback' not in result.stderr
    assert os.listdir(str(tmp_path)) == []
