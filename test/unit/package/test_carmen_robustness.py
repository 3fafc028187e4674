"""tools/carmen_to_bag.py's topic option: named as a recorder names topics."""
import pytest
import rosbag

# tools/ is on the path (conftest.py): these tests drive the tool's main.
import carmen_to_bag

LOG = ('FLASER 3 1.0 2.0 3.0 0 0 0 0 0 0 1.0 host 1.0\n'
       'FLASER 3 1.5 2.5 3.5 0.1 0 0 0 0 0 1.1 host 1.1\n')


@pytest.mark.parametrize('topic', ['base_scan', '/base_scan', 'base_scan/'])
def test_topic_gets_its_leading_slash(tmp_path, topic):
    log = tmp_path / 'x.log'
    log.write_text(LOG)
    out = str(tmp_path / 'x.bag')
    assert carmen_to_bag.main([str(log), out, '--topic', topic]) == 0
    with rosbag.Bag(out) as bag:
        topics = set(bag.get_type_and_topic_info().topics)
    assert topics == {'/tf', '/tf_static', '/base_scan'}


def test_tf_is_not_a_scan_topic(tmp_path, capsys):
    log = tmp_path / 'x.log'
    log.write_text(LOG)
    out = tmp_path / 'x.bag'
    assert carmen_to_bag.main([str(log), str(out), '--topic', 'tf']) == 1
    error = capsys.readouterr().err
    assert '/tf cannot be the LaserScan topic' in error and error.count('\n') == 1
    assert not out.exists()
