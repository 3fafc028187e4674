"""A bag without an index (its recorder was killed): read what is complete, warn once.

The killed bags are made from a complete one the ways recorders leave them: rosbag's
Python writer killed between chunks (no index), ``rosbag record`` killed with its last
chunk open (the chunk's sizes 0, no index), and that cut in the middle of a record. The
reference is the complete bag read with rosbag, up to the last complete record.
test/bag_killed_recorder.test kills a real ``rosbag record``.
"""
import math
import os
import re
import struct

import pytest
import rosbag

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io import bagio

from lab3_testing import bagsurgery as surgery

import process_turtle_chase


def complete_bag(tmp_path, compression='none'):
    path = surgery.write_chase_bag(str(tmp_path / ('complete-%s.bag' % compression)),
                                   compression)
    with open(path, 'rb') as f:
        return path, bytearray(f.read()), surgery.layout(path)


def chaser_poses_before(path, buf, cut=None):
    """The chaser poses (x, y, time ns) of the complete bag whose records end before cut."""
    poses = []
    with rosbag.Bag(path) as bag:
        for _, raw, t in bag.read_messages(topics=['/turtle1/pose'], raw=True):
            chunk_pos, offset = raw[3]
            chunk = surgery.read_record(buf, chunk_pos)
            if chunk.field(b'compression').value != b'none':
                end = chunk.end  # a compressed chunk is whole or not there
            else:
                end = surgery.read_record(buf, chunk.data_pos + offset).end
            if cut is None or end <= cut:
                x, y = struct.unpack_from('<2f', raw[1])
                poses.append((x, y, t.to_nsec()))
    return poses


def expected_lines(bag_arg, poses):
    distance = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(poses, poses[1:]))
    duration = (poses[-1][2] - poses[0][2]) / 1e9
    return ['Covered distance: %.2f TurtleSim units' % distance,
            'Average velocity: %.2f TurtleSim units/s' % (distance / duration),
            'Chase session duration: %.2f s' % duration,
            'Wrote %d messages to %s_processed.bag' % (2 * len(poses),
                                                       bag_arg.split('.bag')[0])]


def killed(tmp_path, buf, name='killed.bag.active'):
    path = str(tmp_path / 'run' / name)
    os.makedirs(os.path.dirname(path))
    with open(path, 'wb') as f:
        f.write(buf)
    return path


def run(path):
    result = surgery.run_main(process_turtle_chase.main, [path, surgery.TARGET_TOPIC])
    assert result.traceback is None, result.traceback
    return result


def warning_of(result):
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and ': warning: ' in lines[0], result.stderr
    return lines[0]


def test_python_writer_killed_between_chunks(tmp_path):
    path, buf, layout = complete_bag(tmp_path)
    bag = killed(tmp_path, surgery.drop_index(buf, layout), 'killed.bag')
    result = run(bag)
    assert result.status == 0
    with rosbag.Bag(path) as complete:
        total = complete.get_message_count()
    assert re.search(r'warning: %s has no index \(its recorder was stopped before it closed the '
                     r'bag\): read %d messages in %d chunks, [\d.]+ s of recording; every '
                     r'record in it is complete$' % (re.escape(bag), total, len(layout.chunks)),
                     warning_of(result))
    assert result.stdout.splitlines()[3:] == expected_lines(bag, chaser_poses_before(path, buf))


def test_rosbag_record_killed_with_its_last_chunk_open(tmp_path):
    path, buf, layout = complete_bag(tmp_path)
    bag = killed(tmp_path, surgery.leave_last_chunk_open(buf, layout))
    result = run(bag)
    assert result.status == 0
    assert 'every record in it is complete' in warning_of(result)
    # NAME.bag.active gives NAME_processed.bag
    assert result.stdout.splitlines()[3:] == expected_lines(bag, chaser_poses_before(path, buf))
    assert sorted(os.listdir(os.path.dirname(bag))) == ['killed.bag.active',
                                                        'killed_processed.bag']


@pytest.mark.parametrize('into_record', [1, 20, 37])
def test_killed_in_the_middle_of_a_record(tmp_path, into_record):
    path, buf, layout = complete_bag(tmp_path)
    open_bag = surgery.leave_last_chunk_open(buf, layout)
    chunk = layout.chunks[-1]
    messages = surgery.message_records(buf, chunk)
    cut = messages[len(messages) // 2].pos + into_record
    bag = killed(tmp_path, open_bag[:cut])
    result = run(bag)
    assert result.status == 0
    kept = chaser_poses_before(path, buf, cut)
    assert 0 < len(kept) < len(chaser_poses_before(path, buf))
    assert re.search(r'the last %d bytes, from byte %d, hold no complete record and were left '
                     r'out$' % (into_record, messages[len(messages) // 2].pos),
                     warning_of(result))
    assert result.stdout.splitlines()[3:] == expected_lines(bag, kept)


@pytest.mark.parametrize('compression', ['bz2', 'lz4'])
def test_compressed_chunk_left_open_is_read_as_far_as_it_decompresses(tmp_path, compression):
    path, buf, layout = complete_bag(tmp_path, compression)
    bag = killed(tmp_path, surgery.leave_last_chunk_open(buf, layout)[:-50])
    result = run(bag)
    assert result.status == 0
    # A compressed stream cut short gives nothing of its last block: here, of the chunk.
    assert re.search(r'; the %s chunk it left open, at byte %d, gave 0 of them, what '
                     r'decompresses of it$' % (compression, layout.chunks[-1].pos),
                     warning_of(result))
    poses = chaser_poses_before(path, buf, layout.chunks[-1].pos)
    assert result.stdout.splitlines()[3:] == expected_lines(bag, poses)


def test_a_complete_chunk_that_is_damaged_is_an_error_not_a_cut(tmp_path):
    path, buf, layout = complete_bag(tmp_path)
    cut = surgery.drop_index(buf, layout)
    record = surgery.message_records(cut, layout.chunks[2])[3]
    surgery.rename_field(cut, record, b'time', b'tyme')
    bag = killed(tmp_path, cut, 'killed.bag')
    result = run(bag)
    assert result.status == 1
    assert result.stderr.splitlines() == [
        'process_turtle_chase.py: error: %s is damaged: the record at byte %d (in the chunk at '
        'byte %d) has no time field' % (bag, record.pos, layout.chunks[2].pos)]


def test_killed_before_a_complete_message(tmp_path):
    path, buf, layout = complete_bag(tmp_path)
    chunk = layout.chunks[0]
    open_bag = surgery.leave_last_chunk_open(buf[:chunk.end], layout._replace(
        index_pos=chunk.end, chunks=[chunk]))
    first = surgery.message_records(buf, chunk)[0]
    bag = killed(tmp_path, open_bag[:first.pos + 10])
    result = run(bag)
    assert result.status == 1
    assert result.stderr.splitlines() == [
        'process_turtle_chase.py: error: %s has no index (its recorder was stopped before it '
        'closed the bag) and no complete message' % bag]
    assert os.listdir(os.path.dirname(bag)) == ['killed.bag.active']


def test_other_readers_warn_too(tmp_path, capsys):
    path, buf, layout = complete_bag(tmp_path)
    bag = killed(tmp_path, surgery.leave_last_chunk_open(buf, layout))
    warnings = []
    with bagio.open_bag(bag, warnings.append) as reader:
        with rosbag.Bag(path) as complete:
            assert reader.get_message_count() == complete.get_message_count()
            assert [(t, m.x) for _, m, t in reader.read_messages(topics='/turtle1/pose')] == [
                (t, m.x) for _, m, t in complete.read_messages(topics='/turtle1/pose')]
    assert len(warnings) == 1 and 'has no index' in warnings[0]
    with bagio.open_bag(bag):
        pass
    assert re.match(r'\S+: warning: %s has no index' % re.escape(bag), capsys.readouterr().err)


def test_a_bag_of_another_recorder_without_index_names_its_file(tmp_path):
    with pytest.raises(Lab3Error, match='has no index .* and no complete message'):
        bagio.open_bag(killed(tmp_path, b'#ROSBAG V2.0\n' + surgery.encode_record(
            [(b'op', b'\x03'), (b'index_pos', bytes(8)), (b'conn_count', bytes(4)),
             (b'chunk_count', bytes(4))], b' ' * 10)))
