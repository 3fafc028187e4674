"""bag_recover.py: a recording left without an index becomes an ordinary bag.

The unindexed bags are cut from complete ones (rosbag wrote them) the ways recorders leave
them: rosbag's Python writer killed between chunks (no index), ``rosbag record`` killed
with its last chunk open (its sizes 0), that cut in a record or followed by zeros, the open
chunk compressed (each complete bag written once, each test cutting its own copy). The
reference is what rosbag reads of the complete bag: each message whose record is complete
in the cut file, with its topic, time, bytes and connection header.
test/bag_killed_recorder.test kills a real ``rosbag record``.
"""
import os
import signal
import struct
import tracemalloc

import pytest
import rosbag

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io import bag_recovery

from lab3_testing import bagsurgery as surgery
from lab3_testing import unindexed_bags as unindexed
from lab3_testing.processes import signal_while_writing
from lab3_testing.paths import SCRIPTS

import bag_recover


@pytest.fixture(scope='module')
def written(tmp_path_factory):
    """The complete chase bags rosbag wrote, each on first use, with what rosbag reads of
    them: (bytes, layout, messages) by (compression, seconds); read only."""
    folder, bags = tmp_path_factory.mktemp('complete'), {}

    def of(compression, seconds):
        if (compression, seconds) not in bags:
            path = str(folder / ('%s-%g.bag' % (compression, seconds)))
            _, buf, layout = unindexed.complete(path, compression, seconds=seconds)
            bags[compression, seconds] = (bytes(buf), layout, unindexed.rosbag_messages(path))
        return bags[compression, seconds]
    return of


def complete(tmp_path, written, compression='none', seconds=6.0):
    """A complete chase bag of many chunks, copied as tmp_path/complete.bag: (its path, its
    bytes, its layout, what rosbag reads of it)."""
    data, layout, messages = written(compression, seconds)
    (tmp_path / 'complete.bag').write_bytes(data)
    return str(tmp_path / 'complete.bag'), bytearray(data), layout, messages


def run(argv):
    result = surgery.run_main(bag_recover.main, argv)
    assert result.traceback is None, result.traceback
    return result


def recover(tmp_path, data: bytes, name='rec.bag.active'):
    """Write ``data`` as ``name`` in a folder of its own, run bag_recover.py on it; return
    (the one line it printed, what rosbag reads of its output)."""
    folder = tmp_path / 'run'
    folder.mkdir()
    path = folder / name
    path.write_bytes(data)
    result = run([str(path)])
    assert (result.status, result.stderr) == (0, ''), result.stderr
    lines = result.stdout.splitlines()
    assert len(lines) == 1, result.stdout
    output = str(path)[:-len('.active')]
    assert sorted(os.listdir(str(folder))) == sorted([name, os.path.basename(output)])
    assert path.read_bytes() == data  # the input is left as it was
    return lines[0], unindexed.rosbag_messages(output)


def same_messages(recovered, original):
    key = ('topic', 'data', 'time_ns', 'header')
    as_keys = [[tuple(getattr(m, k) for k in key) for m in messages]
               for messages in (recovered, original)]
    assert as_keys[0] == as_keys[1]


def says(line, messages):
    """The line counts the messages and the seconds from the first to the last."""
    seconds = (max(m.time_ns for m in messages) - min(m.time_ns for m in messages)) / 1e9
    assert ': %d messages on %d topics, %.2f s of recording; left out ' % (
        len(messages), len({m.topic for m in messages}), seconds) in line, line


@pytest.mark.parametrize('compression', ['none', 'bz2', 'lz4'])
def test_a_bag_whose_writer_was_killed_between_chunks_is_recovered_whole(tmp_path, written,
                                                                         compression):
    path, buf, layout, original = complete(tmp_path, written, compression)
    line, recovered = recover(tmp_path, bytes(surgery.drop_index(buf, layout)))
    same_messages(recovered, original)
    says(line, original)
    assert line.endswith('left out nothing (every record in it is complete)')
    with rosbag.Bag(str(tmp_path / 'run' / 'rec.bag')) as bag:
        assert bag.get_compression_info().compression == compression


def test_the_chunk_a_killed_recorder_left_open_is_recovered(tmp_path, written):
    path, buf, layout, original = complete(tmp_path, written)
    assert original[-1].end > layout.chunks[-1].data_pos  # messages in the open chunk
    line, recovered = recover(tmp_path, bytes(surgery.leave_last_chunk_open(buf, layout)))
    same_messages(recovered, original)
    says(line, original)


def test_a_record_cut_off_by_the_end_of_the_file_is_left_out(tmp_path, written):
    path, buf, layout, original = complete(tmp_path, written)
    opened = surgery.leave_last_chunk_open(buf, layout)
    last = surgery.message_records(buf, layout.chunks[-1])[-3]
    cut = last.data_pos + 5  # in the middle of the third last message's data
    line, recovered = recover(tmp_path, bytes(opened[:cut]))
    kept = [m for m in original if m.end <= cut]
    same_messages(recovered, kept)
    says(line, kept)
    assert line.endswith('left out the last %d bytes, from byte %d, a record that the end of '
                         'the file cuts off' % (cut - last.pos, last.pos))


def test_a_closed_compressed_chunk_cut_off_gives_what_of_it_decompresses(tmp_path, written):
    """A chunk whose header says it is complete but which the file does not hold: read as
    far as it decompresses, which for an lz4 block cut short is nothing."""
    path, buf, layout, original = complete(tmp_path, written, 'lz4')
    chunk = layout.chunks[2]
    cut = chunk.data_pos + 100
    line, recovered = recover(tmp_path, bytes(surgery.drop_index(buf, layout)[:cut]))
    kept = [m for m in original if m.end <= chunk.pos]
    same_messages(recovered, kept)
    assert line.endswith('left out what did not decompress of the lz4 chunk that the end of '
                         'the file cuts off at byte %d (its 100 bytes to the end of the file '
                         'gave 0 messages)' % chunk.pos), line


def test_zeros_where_the_file_system_wrote_no_data_end_the_recording(tmp_path, written):
    path, buf, layout, original = complete(tmp_path, written)
    opened = surgery.leave_last_chunk_open(buf, layout)
    last = surgery.message_records(buf, layout.chunks[-1])[-4]
    zeroed = bytes(opened[:last.pos]) + bytes(len(opened) - last.pos)
    line, recovered = recover(tmp_path, zeroed)
    kept = [m for m in original if m.end <= last.pos]
    same_messages(recovered, kept)
    assert line.endswith('left out the last %d bytes, from byte %d, which start with zeros '
                         'where a record should be (data the file system never wrote)'
                         % (len(zeroed) - last.pos, last.pos))


# The open chunk outgrows its compression's first block (bz2 here: 100 kB; lz4: 1 MiB) well
# before the cut below: 20 s of chase are 300 kB of chunks, 90 s 1.5 MB.
@pytest.mark.parametrize('compression, seconds', [pytest.param('bz2', 20.0, id='bz2'),
                                                  pytest.param('lz4', 90.0, id='lz4')])
def test_a_compressed_open_chunk_gives_what_of_it_decompresses(tmp_path, written, compression,
                                                               seconds):
    path, buf, layout, original = complete(tmp_path, written, seconds=seconds)
    data = unindexed.compressed_open_chunk(buf, layout, compression)
    _, whole = recover(tmp_path, data)
    same_messages(whole, original)  # the whole stream: every message
    (tmp_path / 'run').rename(tmp_path / 'whole')
    chunk = layout.chunks[2]
    open_data = surgery.read_record(data, chunk.pos).data_pos  # where its stream starts
    cut = chunk.pos + (len(data) - chunk.pos) * 4 // 5  # past the first block
    line, recovered = recover(tmp_path, data[:cut])
    in_closed = [m for m in original if m.end <= chunk.pos]
    # what decompresses of the cut stream: more than the closed chunks, fewer than all
    assert len(in_closed) < len(recovered) < len(original)
    same_messages(recovered, original[:len(recovered)])
    assert line.endswith(' left out what did not decompress of the %s chunk left open at byte '
                         '%d (its %d bytes to the end of the file gave %d messages)'
                         % (compression, chunk.pos, cut - open_data,
                            len(recovered) - len(in_closed))), line


def test_each_connection_keeps_its_own_header_as_the_recorder_wrote_it(tmp_path):
    """Two latched broadcasters on /tf_static are two connections: both stay latched, each
    with its callerid, so that rosbag play re-latches both."""
    definition = 'uint8 data\n'
    headers = [{'topic': '/tf_static', 'type': 'std_msgs/UInt8', 'callerid': caller,
                'md5sum': '7c8164229e7d2c17eb95e9231617fdee', 'latching': '1',
                'message_definition': definition} for caller in ('/static_a', '/static_b')]
    headers.append(dict(headers[0], topic='/other', latching='0', callerid='/talker'))
    records = [unindexed.connection(conn, header) for conn, header in enumerate(headers)]
    sent = [(conn, 10**9 * (5 + number) + number, bytes([number])) for number, conn
            in enumerate([0, 1, 2, 1, 0, 2])]
    records += [unindexed.message(*one) for one in sent]
    line, recovered = recover(tmp_path, unindexed.left_open(records))
    assert [(m.time_ns, m.data) for m in recovered] == [(t, data) for _, t, data in sent]
    assert [m.header for m in recovered] == [
        {name: value.encode() for name, value in headers[conn].items()} for conn, _, _ in sent]
    assert ': 6 messages on 2 topics, 5.00 s of recording; left out nothing' in line


def test_memory_stays_flat_on_a_long_recording(tmp_path):
    """Messages are written as they are read: a 40 MB recording needs a fraction of that."""
    path = tmp_path / 'long.bag.active'
    body = [unindexed.connection(0, {'topic': '/blob', 'type': 'std_msgs/String',
                                     'md5sum': '992ce8a1687cec8c8bd883ec73ca41d1',
                                     'message_definition': 'string data\n'})]
    blob = struct.pack('<I', 16000) + b'x' * 16000
    body += [unindexed.message(0, 10**9 + 10**7 * number, blob) for number in range(2500)]
    path.write_bytes(unindexed.left_open(body))
    tracemalloc.start()
    try:
        recovered = bag_recovery.recover(str(path), str(tmp_path / 'long.bag'))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert recovered.messages == 2500
    assert peak < 8 * 1024 * 1024, peak


def refusal(argv):
    result = run(argv)
    lines = result.stderr.splitlines()
    assert (result.status, result.stdout, len(lines)) == (1, '', 1), result
    assert lines[0].startswith('bag_recover.py: error: ')
    return lines[0][len('bag_recover.py: error: '):]


def lone(tmp_path, data: bytes, name='rec.bag.active') -> str:
    (tmp_path / 'in').mkdir()
    (tmp_path / 'in' / name).write_bytes(data)
    return str(tmp_path / 'in' / name)


def damaged_unindexed(tmp_path, written, change):
    path, buf, layout, _ = complete(tmp_path, written)
    cut = surgery.drop_index(buf, layout)
    where = change(cut, layout)
    return lone(tmp_path, bytes(cut)), where


def _rename_time(buf, layout):
    record = surgery.message_records(buf, layout.chunks[1])[2]
    surgery.rename_field(buf, record, b'time', b'tame')
    return 'the record at byte %d (in the chunk at byte %d) has no time field' % (
        record.pos, layout.chunks[1].pos)


def _unknown_connection(buf, layout):
    record = surgery.message_records(buf, layout.chunks[0])[0]
    surgery.put_u32(buf, record.field(b'conn').value_pos, 77)
    return ('the record at byte %d (in the chunk at byte %d) is a message on connection 77, '
            'which no connection record before it declares' % (record.pos, layout.chunks[0].pos))


def _chunk_size(buf, layout):
    chunk = layout.chunks[3]
    surgery.put_u32(buf, chunk.field(b'size').value_pos, chunk.data_length + 1)
    return 'the none chunk at byte %d is %d bytes long, but its size field says %d' % (
        chunk.pos, chunk.data_length, chunk.data_length + 1)


def _strange_op(buf, layout):
    index = surgery.read_record(buf, layout.chunks[0].end)  # the chunk's first index record
    buf[index.field(b'op').value_pos] = 9
    return 'the record at byte %d is of op 9, not a record that follows the file header' % (
        index.pos)


def _nanoseconds(buf, layout):
    record = surgery.message_records(buf, layout.chunks[2])[1]
    surgery.put_u32(buf, record.field(b'time').value_pos + 4, 10**9)
    return ('the record at byte %d (in the chunk at byte %d) has a time of 1000000000 '
            'nanoseconds (at most 999999999)' % (record.pos, layout.chunks[2].pos))


def _chunk_cut_short(buf, layout):
    """A closed chunk whose sizes say it ends 5 bytes before its last record does."""
    chunk = layout.chunks[1]
    surgery.put_u32(buf, chunk.field(b'size').value_pos, chunk.data_length - 5)
    surgery.put_u32(buf, chunk.data_pos - 4, chunk.data_length - 5)
    return 'the record at byte %d (in the chunk at byte %d) runs past the end of its chunk' % (
        surgery.chunk_records(buf, chunk)[-1].pos, chunk.pos)


@pytest.mark.parametrize('change', [_rename_time, _unknown_connection, _chunk_size,
                                    _strange_op, _nanoseconds, _chunk_cut_short])
def test_a_damaged_complete_record_is_refused_saying_what_and_where(tmp_path, written, change):
    path, where = damaged_unindexed(tmp_path, written, change)
    assert refusal([path]) == '%s is damaged: %s' % (path, where)
    assert os.listdir(os.path.dirname(path)) == ['rec.bag.active']


POSE = {'topic': '/p', 'type': 'std_msgs/UInt8', 'md5sum': '7c8164229e7d2c17eb95e9231617fdee',
        'message_definition': 'uint8 data\n'}


@pytest.mark.parametrize('second, text', [
    (dict(POSE, topic=''), 'has an empty topic'),
    (dict(POSE, callerid='/other'), 'declares connection 0 again, unlike {first}')])
def test_a_connection_that_rosbag_could_not_write_is_refused(tmp_path, second, text):
    records = [unindexed.connection(0, POSE), unindexed.message(0, 10**9, b'\x01'),
               unindexed.connection(0, second), unindexed.message(0, 2 * 10**9, b'\x02')]
    data = unindexed.left_open(records)
    chunk = surgery.read_record(data, len(unindexed.file_header()))
    first, _, again, _ = surgery.complete_records(data, chunk.data_pos)
    at = 'the record at byte %d (in the chunk at byte {0})'.format(chunk.pos)
    path = lone(tmp_path, data)
    assert refusal([path]) == '%s is damaged: %s %s' % (path, at % again.pos,
                                                        text.format(first=at % first.pos))


@pytest.mark.parametrize('compression', ['bz2', 'lz4'])
def test_a_compressed_chunk_of_another_size_than_its_header_says_is_refused(tmp_path, written,
                                                                            compression):
    path, buf, layout, _ = complete(tmp_path, written, compression)
    cut = surgery.drop_index(buf, layout)
    chunk = layout.chunks[1]
    size = struct.unpack('<I', chunk.field(b'size').value)[0]
    surgery.put_u32(cut, chunk.field(b'size').value_pos, size - 1)
    path = lone(tmp_path, bytes(cut))
    assert refusal([path]) == ('%s is damaged: the %s chunk at byte %d does not decompress to '
                               'the %d bytes its header says' % (path, compression, chunk.pos,
                                                                 size - 1))


def test_a_bag_with_an_index_is_refused(tmp_path, written):
    path, _, _, _ = complete(tmp_path, written)
    assert refusal([path, '-o', str(tmp_path / 'x.bag')]) == (
        '%s has an index (from byte %d): rosbag reads it as it is'
        % (path, surgery.layout(path).index_pos))
    assert not (tmp_path / 'x.bag').exists()


def test_a_bag_whose_index_rosbag_cannot_read_is_recovered_whole(tmp_path, written):
    """An index_pos that points past the index: rosbag finds no index; the records are all
    there, and all come back, as rosbag reads them from the bag before the damage."""
    path, buf, layout, original = complete(tmp_path, written)
    damaged_index = bytearray(buf)
    surgery.put_u64(damaged_index, layout.file_header.field(b'index_pos').value_pos,
                    layout.index_pos + 7)
    line, recovered = recover(tmp_path, bytes(damaged_index))
    same_messages(recovered, original)
    assert line.endswith('left out nothing (every record in it is complete)'), line


def test_damaged_index_records_are_not_read(tmp_path, written):
    """Bytes of the index garbled, its start intact: the chunks before it are all there."""
    path, buf, layout, original = complete(tmp_path, written)
    garbled = bytearray(buf)
    for offset in range(layout.index_pos, len(garbled), 97):
        garbled[offset] ^= 0x5A
    line, recovered = recover(tmp_path, bytes(garbled))
    same_messages(recovered, original)
    assert line.endswith('left out nothing (every record in it is complete)'), line


@pytest.mark.parametrize('compression', ['none', 'bz2'])
def test_a_copy_cut_short_keeps_every_message_before_the_cut(tmp_path, written, compression):
    """A file cut inside a chunk: the chunks before it and, when uncompressed, that chunk's
    records up to the cut, as rosbag reads them from the whole bag."""
    path, buf, layout, original = complete(tmp_path, written, compression)
    cut_at = layout.chunks[3].data_pos + layout.chunks[3].data_length // 2
    line, recovered = recover(tmp_path, bytes(buf[:cut_at]))
    if compression == 'none':
        kept = [message for message in original if message.end <= cut_at]
    else:  # a compressed chunk decompresses as a whole, or gives nothing
        kept = [message for message in original if message.end <= layout.chunks[3].pos]
    assert 0 < len(kept) < len(original)
    same_messages(recovered, kept)
    assert ' left out ' in line and 'left out nothing' not in line, line


@pytest.mark.parametrize('data, text', [
    (b'', 'is empty (0 bytes), not a bag file'),
    (b'hello\n', 'is not a bag file: it does not start with the line "#ROSBAG V2.0"'),
    (b'#ROSBAG V1.2\n' + bytes(100), 'is not a bag file: it does not start with the line '
                                     '"#ROSBAG V2.0"'),
    (unindexed.file_header(), 'holds no complete message: nothing to recover'),
    (unindexed.file_header()[:50], 'ends at byte 50, inside its file header')])
def test_what_is_not_a_recording_is_refused(tmp_path, data, text):
    path = lone(tmp_path, data)
    assert refusal([path]) == '%s %s' % (path, text)
    assert os.listdir(os.path.dirname(path)) == ['rec.bag.active']


def test_missing_files_and_folders_are_refused(tmp_path):
    assert refusal([str(tmp_path / 'none.bag.active')]).startswith(
        'cannot read %s: No such file' % (tmp_path / 'none.bag.active'))
    assert refusal([str(tmp_path)]) == '%s is a directory, not a bag file' % tmp_path


def test_the_input_is_never_replaced_nor_an_existing_bag_by_default(tmp_path, written):
    path, buf, layout, original = complete(tmp_path, written)
    data = bytes(surgery.drop_index(buf, layout))
    plain = lone(tmp_path, data, 'rec.bag')
    recovered = plain[:-len('.bag')] + '_recovered.bag'
    assert run([plain]).status == 0  # a name without .active: NAME_recovered.bag beside it
    assert len(unindexed.rosbag_messages(recovered)) == len(original)
    assert refusal([plain]) == ('%s exists already; name another output with -o OUT.bag '
                                '(or move it away)' % recovered)
    os.remove(recovered)
    assert refusal([plain, '-o', plain]).startswith('the output %s is the input' % plain)
    active = plain + '.active'
    with open(active, 'wb') as f:
        f.write(data)
    assert refusal([active]) == ('%s exists already; name another output with -o OUT.bag '
                                 '(or move it away)' % plain)
    with open(plain, 'rb') as f:
        assert f.read() == data
    assert sorted(os.listdir(os.path.dirname(plain))) == ['rec.bag', 'rec.bag.active']
    out = str(tmp_path / 'in' / 'out.bag')
    assert run([plain, '-o', out]).status == 0
    assert len(unindexed.rosbag_messages(out)) == len(original)


def test_the_library_refuses_what_the_command_does(tmp_path):
    with pytest.raises(Lab3Error, match='is empty'):
        bag_recovery.recover(lone(tmp_path, b''), str(tmp_path / 'out.bag'))
    assert not (tmp_path / 'out.bag').exists()


@pytest.fixture(scope='module')
def many_messages():
    """A recording of 200000 messages (it takes a while to recover); read only."""
    times = [10**9 + 10**6 * number for number in range(200000)]
    # The records differ only in their time field: unindexed.message's bytes, each made
    # from the first one's (checked against it below).
    first = unindexed.message(0, times[0], b'\x07')
    at = first.index(b'time=') + len(b'time=')
    head, tail = first[:at], first[at + 8:]
    records = [head + struct.pack('<II', *divmod(time, 10**9)) + tail for time in times]
    for number in (0, 1, 12345, len(times) - 1):
        assert records[number] == unindexed.message(0, times[number], b'\x07')
    return unindexed.left_open([unindexed.connection(0, POSE)] + records)


@pytest.mark.parametrize('signum', [signal.SIGTERM, signal.SIGINT])
def test_a_recovery_stopped_mid_write_leaves_nothing(tmp_path, many_messages, signum):
    """kill or Ctrl-C while the recovered bag is written: one line, no file behind."""
    path = lone(tmp_path, many_messages)
    folder = os.path.dirname(path)
    process, stdout, stderr = signal_while_writing(
        [os.path.join(SCRIPTS, 'bag_recover.py'), path], folder, signum)
    assert (process.returncode, stdout, stderr) == (
        128 + signum, '', 'bag_recover.py: interrupted; nothing written\n')
    assert os.listdir(folder) == ['rec.bag.active']
