"""bagwrite: a bag is written whole under its name, or not at all."""
import os

import pytest
import rosbag
from std_msgs.msg import String

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io.bagwrite import atomic_bag_writer


def _write_bag(path, count=3):
    with rosbag.Bag(path, 'w') as bag:
        for i in range(count):
            bag.write('/chatter', String(data='m%d' % i))


def test_atomic_writer_renames_only_when_complete(tmp_path):
    path = str(tmp_path / 'out.bag')
    with atomic_bag_writer(path) as bag:
        bag.write('/chatter', String(data='x'))
        assert not os.path.exists(path)
    with rosbag.Bag(path) as bag:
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
