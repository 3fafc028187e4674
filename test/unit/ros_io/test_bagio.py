"""bagio: one clear error for every unusable bag; atomic writes never leave partial files."""
import os
import re
import subprocess
import sys

import pytest
import rosbag
from std_msgs.msg import String

from lab3_0036465831.ros_io.bagio import open_bag
from lab3_0036465831.ros_io.bagwrite import atomic_bag_writer
from lab3_0036465831.errors import Lab3Error
from lab3_testing.processes import without_read_override


def _write_bag(path, count=3):
    with rosbag.Bag(path, 'w') as bag:
        for i in range(count):
            bag.write('/chatter', String(data='m%d' % i))


def test_open_bag_reads_a_good_bag(tmp_path):
    path = str(tmp_path / 'good.bag')
    _write_bag(path)
    with open_bag(path) as bag:
        assert bag.get_message_count() == 3


@pytest.mark.parametrize('content, match', [
    (None, 'no such file'),
    (b'', 'is empty'),
    (b'this is not a bag at all\n' * 10, 'is not a bag file'),
    (b'#ROSBAG V1.2\n' + b'\0' * 100, 'is a version 1.2 bag'),
])
def test_open_bag_rejects_bad_files(tmp_path, content, match):
    path = str(tmp_path / 'bad.bag')
    if content is not None:
        with open(path, 'wb') as f:
            f.write(content)
    with pytest.raises(Lab3Error, match=match):
        open_bag(path)


def test_open_bag_rejects_a_directory(tmp_path):
    with pytest.raises(Lab3Error, match='is a directory'):
        open_bag(str(tmp_path))


def test_open_bag_rejects_an_unreadable_file(tmp_path):
    path = str(tmp_path / 'locked.bag')
    _write_bag(path)
    os.chmod(path, 0)
    # In a child without root's read override, so that the mode binds in CI (root) too.
    probe = ('import sys\nfrom lab3_0036465831.ros_io.bagio import open_bag\n'
             'from lab3_0036465831.errors import Lab3Error\ntry:\n    open_bag(sys.argv[1])\n'
             'except Lab3Error as err:\n    sys.exit(str(err))\n')
    result = subprocess.run(without_read_override([sys.executable, '-c', probe, path]),
                            stderr=subprocess.PIPE, universal_newlines=True, timeout=60)
    assert result.returncode == 1
    assert 'permission denied' in result.stderr


def test_open_bag_reads_an_unindexed_bag_with_one_warning(tmp_path):
    path = str(tmp_path / 'killed.bag')
    _write_bag(path, count=50)
    # A recorder killed before closing leaves the index out and index_pos 0.
    with rosbag.Bag(path) as bag:
        index_pos = bag._index_data_pos
    with open(path, 'rb') as f:
        data = bytearray(f.read(index_pos))
    at = data.index(b'index_pos=') + len(b'index_pos=')
    data[at:at + 8] = bytes(8)
    with open(path, 'wb') as f:
        f.write(data)
    warnings = []
    with open_bag(path, warnings.append) as bag:
        assert [m.data for _, m, _ in bag.read_messages()] == ['m%d' % i for i in range(50)]
    assert len(warnings) == 1
    assert re.match(r'%s has no index \(its recorder was stopped before it closed the bag\): '
                    r'read 50 messages in 1 chunk, [\d.]+ s of recording; every record in it '
                    r'is complete$' % re.escape(path), warnings[0])


def test_atomic_writer_renames_only_when_complete(tmp_path):
    path = str(tmp_path / 'out.bag')
    with atomic_bag_writer(path) as bag:
        bag.write('/chatter', String(data='x'))
        assert not os.path.exists(path)
    with open_bag(path) as bag:
        assert bag.get_message_count() == 1
    assert os.listdir(str(tmp_path)) == ['out.bag']


def test_atomic_writer_keeps_the_old_file_on_failure(tmp_path):
    path = str(tmp_path / 'out.bag')
    _write_bag(path, count=2)
    before = open(path, 'rb').read()
    with pytest.raises(RuntimeError):
        with atomic_bag_writer(path) as bag:
            bag.write('/chatter', String(data='x'))
            raise RuntimeError('interrupted')
    assert open(path, 'rb').read() == before
    assert os.listdir(str(tmp_path)) == ['out.bag']


def test_atomic_writer_needs_an_existing_directory(tmp_path):
    with pytest.raises(Lab3Error, match='does not exist'):
        with atomic_bag_writer(str(tmp_path / 'missing' / 'out.bag')):
            pass


def test_atomic_writer_reports_a_directory_in_the_way(tmp_path):
    path = tmp_path / 'out.bag'
    path.mkdir()
    with pytest.raises(Lab3Error, match='cannot write'):
        with atomic_bag_writer(str(path)) as bag:
            bag.write('/chatter', String(data='x'))
    assert sorted(os.listdir(str(tmp_path))) == ['out.bag']
