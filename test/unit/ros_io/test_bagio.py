"""bagio: rosbag's errors on a bad bag become one Lab3Error; every other error passes.

Asserted against rosbag itself: a good bag is the rosbag.Bag rosbag opens; a bad one is
refused with the bag's name and rosbag's reason; errors of the block's own code, and those
of a bag written in the block, are not blamed on the bag being read.
"""
import os
import subprocess
import sys

import genpy
import pytest
import rosbag
from geometry_msgs.msg import Point
from std_msgs.msg import String

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io import bagio
from lab3_testing.bags import drop_index
from lab3_testing.processes import without_read_override


def _write_bag(path, count=3, topic='/chatter'):
    with rosbag.Bag(path, 'w', chunk_threshold=1024) as bag:
        for i in range(count):
            bag.write(topic, String(data='m%d' % i), genpy.Time(100 + i))
    return path


def test_open_bag_is_rosbags_bag(tmp_path):
    path = _write_bag(str(tmp_path / 'good.bag'))
    with bagio.open_bag(path) as bag:
        assert isinstance(bag, rosbag.Bag) and bag.mode == 'r'
        assert [m.data for _, m, _ in bag.read_messages()] == ['m0', 'm1', 'm2']
    assert bag._file is None or bag._file.closed  # closed with the block


@pytest.mark.parametrize('content, match', [
    (None, r'^no such file: .*bad\.bag$'),
    (b'', r'^cannot read bag .*bad\.bag: empty file$'),
    (b'this is not a bag at all\n' * 10,
     r'^cannot read bag .*bad\.bag: This does not appear to be a bag file$'),
    (b'#ROSBAG V3.0\n' + b'\0' * 100, r'^cannot read bag .*bad\.bag: unknown bag version 300$'),
])
def test_open_bag_rejects_bad_files(tmp_path, content, match):
    path = str(tmp_path / 'bad.bag')
    if content is not None:
        with open(path, 'wb') as f:
            f.write(content)
    with pytest.raises(Lab3Error, match=match):
        with bagio.open_bag(path):
            pass


def test_open_bag_rejects_a_directory(tmp_path):
    with pytest.raises(Lab3Error, match='is a directory, not a bag file'):
        with bagio.open_bag(str(tmp_path)):
            pass


def test_open_bag_rejects_an_unreadable_file(tmp_path):
    path = _write_bag(str(tmp_path / 'locked.bag'))
    os.chmod(path, 0)
    # In a child without root's read override, so that the mode binds in CI (root) too.
    probe = ('import sys\nfrom lab3_0036465831.ros_io.bagio import open_bag\n'
             'from lab3_0036465831.errors import Lab3Error\ntry:\n'
             '    with open_bag(sys.argv[1]):\n        pass\n'
             'except Lab3Error as err:\n    sys.exit(str(err))\n')
    result = subprocess.run(without_read_override([sys.executable, '-c', probe, path]),
                            stderr=subprocess.PIPE, universal_newlines=True, timeout=60)
    assert result.returncode == 1
    assert result.stderr.strip() == 'cannot read %s: permission denied' % path


def test_an_unindexed_bag_points_to_bag_recover(tmp_path):
    path = drop_index(_write_bag(str(tmp_path / 'killed.bag'), count=50))
    with pytest.raises(rosbag.ROSBagUnindexedException):
        rosbag.Bag(path)  # what rosbag makes of it
    with pytest.raises(Lab3Error) as raised:
        with bagio.open_bag(path):
            pass
    assert str(raised.value) == bagio.UNINDEXED % (path, path)
    assert 'bag_recover.py %s' % path in str(raised.value)


def test_a_message_that_does_not_deserialize_is_named_in_the_block(tmp_path):
    path = str(tmp_path / 'short.bag')
    with rosbag.Bag(path, 'w') as bag:
        bag.write('/point', (Point._type, b'\x00' * 5, Point._md5sum, Point), genpy.Time(1),
                  raw=True)
    with pytest.raises(Lab3Error, match=r'^cannot read bag .*short\.bag: a message does not '
                                        r'deserialize: '):
        with bagio.open_bag(path) as bag:
            list(bag.read_messages())


def test_errors_of_the_blocks_own_code_pass_unchanged(tmp_path):
    path = _write_bag(str(tmp_path / 'good.bag'))
    with pytest.raises(KeyError, match='mine'):
        with bagio.open_bag(path) as bag:
            for _ in bag.read_messages():
                raise KeyError('mine')
    with pytest.raises(Lab3Error, match='^my own$'):
        with bagio.reading_errors(path):
            raise Lab3Error('my own')


def test_an_error_of_a_bag_written_in_the_block_is_not_the_read_bags(tmp_path):
    """A full disk while writing the output is the output's error (atomic_output's)."""
    path = _write_bag(str(tmp_path / 'good.bag'))
    if not os.path.exists('/dev/full'):
        pytest.skip('no /dev/full on this machine')
    with pytest.raises(OSError) as raised:
        with bagio.open_bag(path) as in_bag, rosbag.Bag('/dev/full', 'w') as out_bag:
            for topic, message, t in in_bag.read_messages():
                out_bag.write(topic, message, t)
    assert not isinstance(raised.value, Lab3Error)


def test_topic_names_finds_every_spelling_of_a_topic(tmp_path):
    path = str(tmp_path / 'scan.bag')
    with rosbag.Bag(path, 'w') as bag:
        for topic in ('/scan_front', 'scan_front', '/scan_rear'):
            bag.write(topic, String(data=topic), genpy.Time(100))
    with bagio.open_bag(path) as bag:
        for asked in ('scan_front', '/scan_front', '/scan_front/'):
            assert sorted(bagio.topic_names(bag, asked)) == ['/scan_front', 'scan_front']
        assert bagio.topic_names(bag, '/scan') == []
        assert bagio.topics_text(bag) == '/scan_front, /scan_rear, scan_front'
    empty = str(tmp_path / 'empty.bag')
    rosbag.Bag(empty, 'w').close()
    with bagio.open_bag(empty) as bag:
        assert bagio.topics_text(bag) == 'none'
