"""lab3_testing.lz4_stream, the Noetic lane's roslz4, against the machine's compiled roslz4.

The machine's own Python runs the same cases with its roslz4 (``lab3_testing.lz4_checks``
in a child process): the stand-in must write the same bytes, call by call, and read every
stream, whole, cut short, extended or damaged, to the same bytes or the same error. And
rosbag here (in the Noetic lane: on the stand-in) writes the lz4 bag the machine's rosbag
writes, byte for byte, and reads it.
"""
import os
import pickle
import subprocess

import rosbag

from lab3_testing import lz4_checks, lz4_stream
from lab3_testing.paths import REPO

# Debian's Python, with the compiled roslz4 (whichever Python runs the tests).
MACHINE_PYTHON = '/usr/bin/python3'


def _on_the_machine(*args, stdin=None):
    path = [os.path.join(REPO, 'test')] + [p for p in [os.environ.get('PYTHONPATH')] if p]
    result = subprocess.run([MACHINE_PYTHON, '-m', 'lab3_testing.lz4_checks'] + list(args),
                            input=stdin, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=dict(os.environ, PYTHONPATH=os.pathsep.join(path)),
                            timeout=300)
    assert result.returncode == 0, result.stderr.decode()
    return result.stdout


def test_the_stand_in_writes_and_reads_what_roslz4_does():
    cases = {'streams': lz4_checks.streams()}
    # Damaged copies of a stream of stored (incompressible) blocks and of a stream of many
    # small pieces (as rosbag writes records): cut in a block, a size, the checksum.
    made = [lz4_stream.compress(b''.join(pieces)) for pieces in cases['streams'][-2:]]
    cases['damaged'] = [copy for stream in made for copy in lz4_checks.damaged(stream)]
    expected = pickle.loads(_on_the_machine(stdin=pickle.dumps(cases)))
    got = lz4_checks.outcomes(lz4_stream, cases)
    assert sorted(got) == sorted(expected)
    differing = ['%s: roslz4 %s, the stand-in %s' % (key, expected[key], got[key])
                 for key in sorted(expected) if got[key] != expected[key]]
    assert differing == []
    assert len(expected) > 70   # the cases ran: streams, copies, calls after the end


def test_rosbag_here_writes_and_reads_the_machines_lz4_bag(tmp_path):
    theirs, ours = str(tmp_path / 'machine.bag'), str(tmp_path / 'here.bag')
    _on_the_machine('--bag', theirs)
    lz4_checks.write_bag(ours)
    with open(theirs, 'rb') as machine, open(ours, 'rb') as here:
        assert machine.read() == here.read()
    with rosbag.Bag(theirs) as bag:
        compression = bag.get_compression_info()
        assert compression.compression == 'lz4'
        # Several chunks (of 64 KiB, lz4_checks.write_bag), each compressed on its own.
        assert compression.uncompressed > 5 * 64 * 1024 > 0 < compression.compressed
        read = [(message.data, t) for _, message, t in bag.read_messages()]
    with rosbag.Bag(ours) as bag:
        assert read == [(message.data, t) for _, message, t in bag.read_messages()]
    assert len(read) == 3000
