"""Every way a bag can be malformed: one clear line naming the bag, the fault and its byte.

Each case of lab3_testing.bag_damages builds a valid chase bag with rosbag, damages exactly
one thing at its known offset, then runs process_turtle_chase.py's main() on it: exit status
1, one line on stderr that names the bag, what is wrong and where, no traceback, no
processed bag, no temporary file.
"""
import subprocess

import pytest

from lab3_testing import bagsurgery as surgery
from lab3_testing.bag_damages import (CASES, Bag, assert_refused, file_cut_in_the_chunks,
                                      message_without, version)

import process_turtle_chase


def _params():
    for name, compressions, damage in CASES:
        for compression in compressions:
            yield pytest.param(compression, damage, id='%s-%s' % (name, compression))


@pytest.mark.parametrize('compression, damage', _params())
def test_damage_is_one_clear_line(tmp_path, compression, damage):
    bag = Bag(str(tmp_path / 'chase.bag'), compression)
    bag.compression = compression
    pattern = damage(bag)
    bag.save()
    run = surgery.run_main(process_turtle_chase.main, [bag.path, surgery.TARGET_TOPIC])
    assert_refused(run, bag.path, pattern)


def test_damage_through_the_real_executable(tmp_path):
    """A handful through the script as a user runs it (the cases above run in-process)."""
    for name, damage in (('cut', file_cut_in_the_chunks), ('conn', message_without(b'conn')),
                         ('version', version(b'#ROSBAG V1.2\n'))):
        directory = tmp_path / name
        directory.mkdir()
        bag = Bag(str(directory / 'chase.bag'), 'none')
        bag.compression = 'none'
        pattern = damage(bag)
        bag.save()
        result = subprocess.run([surgery.SCRIPT, bag.path, surgery.TARGET_TOPIC],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                universal_newlines=True, timeout=120)
        assert_refused(surgery.Run(result.returncode, result.stdout, result.stderr, None,
                                   False), bag.path, pattern)
