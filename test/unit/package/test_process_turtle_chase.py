"""process_turtle_chase.py checked against an independent computation.

It runs as a user runs it (its executable) on both session kinds and for the first of two
runs that must write the same bag; the other checks call its main() in this process
(lab3_testing.in_process), which saves a start-up each. Bags are generated with
tools/make_chase_bags.py's main (both session kinds, several target types, compressed) or
written by hand in the test; the expected statistics and statuses are computed here with
rosbag's own reader and numpy.
"""
import os
import re

import pytest
import rosbag

from lab3_0036465831.standins import chase_recording
from lab3_testing.paths import REPO
from lab3_testing.chase_runs import (REAL_BAG, check_processed_bag, digest,
                                     expected_stdout, independent_expectation, run_chase,
                                     run_script)
from lab3_testing.in_process import generate_chase

# Where the length of the chase is not the point (a target type, a compression): a few
# seconds, 500 chaser poses (the target seen in most), in one chunk as the 20 s ones are.
SHORT_SECONDS = 8


@pytest.mark.parametrize('kind', chase_recording.SESSION_KINDS)
def test_both_session_kinds_print_and_write_exactly(sessions, kind):
    bag_path = sessions[kind]
    directory, name = os.path.split(bag_path)
    topic = chase_recording.TARGET_TOPICS[kind]
    before = digest(bag_path)
    result = run_script(name, topic, cwd=directory)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ''
    expected = independent_expectation(bag_path, topic)
    output = name[:-len('.bag')] + '_processed.bag'
    assert result.stdout.splitlines() == expected_stdout(name, topic, expected, output)
    travelled, to_target = check_processed_bag(os.path.join(directory, output), expected)
    assert '%.2f' % travelled[-1] == result.stdout.splitlines()[3].split()[2]
    assert to_target[0] == -1.0 and to_target[-1] >= 0.0  # the target comes later
    assert digest(bag_path) == before  # the input is never modified
    assert [f for f in os.listdir(directory) if '.tmp' in f] == []


def test_absolute_and_nested_paths_are_printed_as_given(sessions, tmp_path):
    bag_path = sessions['second_turtle']
    result = run_chase(bag_path, '/turtle2/pose', cwd=str(tmp_path))
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == 'Processing input bag: %s' % bag_path
    assert lines[-1].endswith(' messages to %s_processed.bag' % bag_path[:-4])


def test_a_second_run_replaces_the_processed_bag(sessions):
    bag_path = sessions['mouse']
    first = run_script(bag_path, '/mouse/pose')
    assert first.returncode == 0, first.stderr
    output = bag_path[:-4] + '_processed.bag'
    first_digest = digest(output)
    # The second run is main() in this process: one with another hash seed than the first.
    second = run_chase(bag_path, '/mouse/pose')
    assert second.returncode == 0 and second.stdout == first.stdout
    assert digest(output) == first_digest  # deterministic


@pytest.mark.parametrize('target_type', chase_recording.TARGET_TYPES[1:])
def test_any_target_type_with_a_position(tmp_path, target_type):
    bag_path = generate_chase(tmp_path, 'mouse', 6, SHORT_SECONDS, '--target-type',
                              target_type)
    result = run_chase(bag_path, '/mouse/pose')
    assert result.returncode == 0, result.stderr
    expected = independent_expectation(bag_path, '/mouse/pose')
    assert (expected['to_target'] >= 0.0).any()  # the target of this type is there
    output = bag_path[:-4] + '_processed.bag'
    assert result.stdout.splitlines() == expected_stdout(bag_path, '/mouse/pose', expected,
                                                         output)
    check_processed_bag(output, expected)


@pytest.mark.parametrize('compression', ['bz2', 'lz4'])
def test_compressed_input_gives_the_same_result(tmp_path, compression):
    plain = generate_chase(tmp_path / 'plain', 'second_turtle', 8, SHORT_SECONDS)
    packed = generate_chase(tmp_path / compression, 'second_turtle', 8, SHORT_SECONDS,
                            '--compression', compression)
    with rosbag.Bag(packed) as bag:
        assert bag.get_compression_info().compression == compression
    plain_result = run_chase(plain, '/turtle2/pose')
    packed_result = run_chase(packed, '/turtle2/pose')
    assert packed_result.returncode == 0, packed_result.stderr
    assert packed_result.stdout.splitlines()[1:-1] == plain_result.stdout.splitlines()[1:-1]
    check_processed_bag(packed[:-4] + '_processed.bag',
                        independent_expectation(packed, '/turtle2/pose'))


@pytest.mark.skipif(not os.path.exists(REAL_BAG), reason='the real recording %s is absent '
                    '(only in the development tree)' % REAL_BAG)
def test_real_turtlesim_recording(tmp_path):
    link = tmp_path / 'turtle_tf_chase_2014-03-31.bag'
    link.symlink_to(REAL_BAG)  # the output goes beside the input, not into shared data
    result = run_chase(link.name, '/turtle2/pose', cwd=str(tmp_path))
    assert result.returncode == 0, result.stderr
    expected = independent_expectation(REAL_BAG, '/turtle2/pose')
    assert len(expected['times']) == 1344
    assert result.stdout.splitlines() == expected_stdout(
        link.name, '/turtle2/pose', expected, 'turtle_tf_chase_2014-03-31_processed.bag')
    check_processed_bag(str(tmp_path / 'turtle_tf_chase_2014-03-31_processed.bag'), expected)


def test_committed_processed_bags_are_up_to_date(tmp_path):
    with open(os.path.join(REPO, 'mk', 'chase.mk')) as mk:
        text = mk.read()
    seed = re.search(r'^CHASE_SEED := (\d+)$', text, re.M).group(1)
    duration = re.search(r'^CHASE_DURATION := (\d+)$', text, re.M).group(1)
    for kind in chase_recording.SESSION_KINDS:
        raw = generate_chase(tmp_path, kind, seed, duration)
        assert run_chase(raw, chase_recording.TARGET_TOPICS[kind]).returncode == 0
        name = os.path.basename(raw)[:-4] + '_processed.bag'
        committed = os.path.join(REPO, 'bags', name)
        assert os.path.exists(committed), 'run make chase-bags'
        assert digest(committed) == digest(os.path.join(str(tmp_path), name)), \
            'bags/%s is stale: run make chase-bags' % name


def test_the_readme_shows_the_loop_as_the_script_has_it():
    """Task 1's snippet in the README is the script's own lines ('...' for lines left out)."""
    with open(os.path.join(REPO, 'README.md')) as readme:
        text = readme.read()
    block = text[text.index('```python', text.index('process_bag_example.py grown')):]
    shown = block[len('```python\n'):block.index('```', 3)].splitlines()
    with open(os.path.join(REPO, 'scripts', 'process_turtle_chase.py')) as script:
        lines = script.read().splitlines()
    position = 0
    for line in shown:
        if line.strip() == '...':
            continue
        assert line in lines[position:], line
        position = lines.index(line, position) + 1
    assert any('read_messages' in line for line in shown)
