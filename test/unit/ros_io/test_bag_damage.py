"""Malformed bags through rosbag: one clear line naming the bag, or a whole processed bag.

Each case of lab3_testing.bag_damages takes a valid chase bag that rosbag wrote (one per
compression, written once: the chase is seeded, so rosbag writes the same bytes each time),
damages exactly one thing in its own copy at its known offset, then runs
process_turtle_chase.py's main() on it. Damage
to what the messages need ends in exit status 1 and one line saying rosbag cannot read
the bag; damage to the index, in one line pointing to bag_recover.py; both with no
traceback, no processed bag and no temporary file. Damage to what rosbag does not need may
also be read through; then the processed bag is whole.
"""
import copy
import subprocess

import pytest

from lab3_testing import bagsurgery as surgery
from lab3_testing.bag_damages import (CASES, EITHER, INDEX, READ, Bag, assert_refused,
                                      file_cut_in_the_chunks, message_without, version)

import bagfuzz
import process_turtle_chase


@pytest.fixture(scope='module')
def pristine(tmp_path_factory):
    """The valid chase bag of a compression, written by rosbag on first use; read only."""
    folder = tmp_path_factory.mktemp('pristine')
    bags = {}

    def of(compression):
        if compression not in bags:
            bags[compression] = Bag(str(folder / ('chase-%s.bag' % compression)), compression)
        return bags[compression]
    return of


def undamaged(pristine, path, compression):
    """A copy of the valid bag to damage: its bytes its own, to be saved at ``path``."""
    bag = copy.copy(pristine(compression))
    bag.path = path
    bag.buf = bytearray(bag.buf)
    return bag


def _params():
    for name, outcome, compressions, damage in CASES:
        for compression in compressions:
            yield pytest.param(compression, damage, outcome, id='%s-%s' % (name, compression))


@pytest.mark.parametrize('compression, damage, outcome', _params())
def test_damage_is_one_clear_line_or_a_whole_processed_bag(tmp_path, pristine, compression,
                                                           damage, outcome):
    bag = undamaged(pristine, str(tmp_path / 'chase.bag'), compression)
    bag.compression = compression
    damage(bag)
    bag.save()
    run = surgery.run_main(process_turtle_chase.main, [bag.path, surgery.TARGET_TOPIC])
    if outcome is EITHER:
        assert bagfuzz.classify(run, bag.path)[0] in ('processed', 'refused'), run
    else:
        assert_refused(run, bag.path, outcome)


def test_each_kind_of_outcome_is_in_the_catalogue():
    """The catalogue keeps cases of all three kinds (the test above can fail each way)."""
    assert {outcome for _, outcome, _, _ in CASES} == {READ, INDEX, EITHER}


def test_damage_through_the_real_executable(tmp_path, pristine):
    """A handful through the script as a user runs it (the cases above run in-process)."""
    for name, damage, outcome in (('cut', file_cut_in_the_chunks, INDEX),
                                  ('conn', message_without(b'conn'), READ),
                                  ('version', version(b'#ROSBAG V3.0\n'), READ)):
        directory = tmp_path / name
        directory.mkdir()
        bag = undamaged(pristine, str(directory / 'chase.bag'), 'none')
        bag.compression = 'none'
        damage(bag)
        bag.save()
        result = subprocess.run([surgery.SCRIPT, bag.path, surgery.TARGET_TOPIC],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                universal_newlines=True, timeout=120)
        assert_refused(surgery.Run(result.returncode, result.stdout, result.stderr, None,
                                   False), bag.path, outcome)
