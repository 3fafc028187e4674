"""reporting.tf_tree: the tree and each edge's rqt_tf_tree facts, against tf2's own buffer.

The reference is tf2 itself: the same transforms go into a tf2_ros.BufferCore with the
same authorities, and its ``all_frames_as_yaml`` (what rqt_tf_tree draws from) must report
what the model does: parent, broadcaster, rate, buffer length, newest and oldest stamp.
"""
import math
import random
import tracemalloc

import pytest
import rosbag
import rospy
import yaml
from genpy.dynamic import generate_dynamic
from geometry_msgs.msg import TransformStamped
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.reporting import tf_tree
from lab3_testing.compiled_ros import module

TF1_MESSAGE = generate_dynamic('tf/tfMessage', TFMessage._full_text)['tf/tfMessage']


def _transform(stamp, parent, child, x=0.0, yaw=0.0, rotation=None):
    transform = TransformStamped()
    transform.header.stamp = rospy.Time.from_sec(stamp)
    transform.header.frame_id = parent
    transform.child_frame_id = child
    transform.transform.translation.x = x
    (transform.transform.rotation.x, transform.transform.rotation.y,
     transform.transform.rotation.z, transform.transform.rotation.w) = (
        rotation or (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)))
    return transform


def _tree(stream):
    builder = tf_tree.TfTreeBuilder()
    for transform, authority, static in stream:
        builder.add(transform, authority, static)
    return builder.tree('test')


def _tf2_frames(stream):
    """Feed (transform, authority, static) to tf2; return its allFramesAsYAML, parsed."""
    core = module('tf2_ros').BufferCore(rospy.Duration(tf_tree.CACHE_SECONDS))
    for transform, authority, static in stream:
        if static:
            core.set_transform_static(transform, authority)
        else:
            core.set_transform(transform, authority)
    return yaml.safe_load(core.all_frames_as_yaml()) or {}


def _assert_like_tf2(stream):
    tree = _tree(stream)
    reference = _tf2_frames(stream)
    assert sorted(tree.edges) == sorted(reference)
    for child, expected in reference.items():
        edge = tree.edges[child]
        assert edge.parent == expected['parent'], child
        assert edge.broadcaster == expected['broadcaster'], child
        # tf2 prints three decimals.
        for ours, theirs in ((edge.rate, 'rate'), (edge.buffer_length, 'buffer_length'),
                             (edge.most_recent, 'most_recent_transform'),
                             (edge.oldest, 'oldest_transform')):
            assert ours == pytest.approx(expected[theirs], abs=5.1e-4), (child, theirs)
    return tree


def test_a_steady_publisher_keeps_ten_seconds():
    stream = [(_transform(100 + 0.1 * i, 'odom', 'base'), '/stage', False) for i in range(300)]
    tree = _assert_like_tf2(stream)
    edge = tree.edges['base']
    assert edge.buffer_length == pytest.approx(10.0)
    assert edge.rate == pytest.approx(10.1)  # 101 stamps over 10 s, as tf2 counts
    assert (edge.count, edge.first_stamp, edge.last_stamp) == (300, 100.0, pytest.approx(129.9))


def test_jitter_reordering_repeats_and_old_stamps_as_tf2_takes_them():
    generator = random.Random(7)
    stream = []
    for index in range(600):
        stamp = 50 + 0.02 * index + generator.uniform(-0.05, 0.05)
        stream.append((_transform(stamp, 'map', 'robot', x=index), '/loc%d' % (index % 3),
                       False))
        if index % 50 == 0:  # a repeated stamp and one older than the 10 s buffer
            stream.append((_transform(stamp, 'map', 'robot'), '/repeat', False))
            stream.append((_transform(stamp - 11, 'map', 'robot'), '/old', False))
    tree = _assert_like_tf2(stream)
    assert tree.edges['robot'].broadcaster.startswith('/loc')
    assert tree.dropped >= 2 * 12


def test_static_frames_and_frames_heard_on_both_topics():
    stream = [(_transform(5, 'base_link', 'laser', x=0.2), '/rsp', True),
              (_transform(6, 'base_link', 'laser', x=0.3), '/rsp2', True),
              (_transform(1, 'odom', 'base_link'), '/odom', False),
              (_transform(2, 'odom', 'base_link'), '/odom', False),
              # A static message for a moving frame goes into its moving buffer, and a
              # /tf message for a static frame replaces the static one (tf2's caches).
              (_transform(3, 'odom', 'base_link'), '/latecomer', True),
              (_transform(9, 'base_link', 'laser', x=0.4), '/on_tf', False)]
    tree = _assert_like_tf2(stream)
    laser = tree.edges['laser']
    assert laser.static and laser.rate == 10000.0 and laser.buffer_length == 0.0
    assert laser.values.translation == (0.4, 0.0, 0.0) and laser.count == 3
    assert not tree.edges['base_link'].static
    assert tree.fixed_edge('base_link', 'laser')[1] == '/tf_static'


def test_transforms_tf2_refuses_are_refused():
    stream = [(_transform(1, '/map', '/odom'), '/a', False),  # leading slashes: stripped
              (_transform(1, 'odom', 'odom'), '/self', False),
              (_transform(1, '', 'lost'), '/no_parent', False),
              (_transform(1, 'odom', ''), '/no_child', False),
              (_transform(1, 'odom', 'nan', x=float('nan')), '/nan', False),
              (_transform(1, 'odom', 'bent', rotation=(0.0, 0.0, 0.0, 1.1)), '/q', False),
              (_transform(1, 'odom', 'near', rotation=(0.0, 0.0, 0.0, 1.004)), '/q', False),
              (_transform(1, 'odom', 'far', x=float('inf')), '/inf', False)]
    tree = _assert_like_tf2(stream)
    assert sorted(tree.edges) == ['far', 'near', 'odom']
    assert tree.edges['odom'].parent == 'map' and tree.dropped == 5


def test_a_frame_that_changes_parent_hangs_from_its_newest():
    stream = [(_transform(1 + 0.1 * i, 'odom' if i < 20 else 'map', 'base'), '/x', False)
              for i in range(30)]
    tree = _assert_like_tf2(stream)
    assert tree.parents == {'base': 'map'}


def test_constant_and_moving_edges_and_the_first_change():
    stream = [(_transform(10 + 0.1 * i, 'base', 'laser', x=0.5), '/s', False)
              for i in range(20)]
    stream += [(_transform(10 + 0.1 * i, 'odom', 'base', x=max(0.0, i - 12.0)), '/s', False)
               for i in range(20)]
    tree = _tree(stream)
    laser, base = tree.edges['laser'], tree.edges['base']
    assert laser.constant and laser.first_change is None
    assert tree.fixed_edge('base', 'laser') == (laser.values, '/tf')
    assert not base.constant and base.first_change == pytest.approx(11.3)
    assert tree.fixed_edge('odom', 'base') is None
    assert tree.fixed_edge('map', 'base') is None  # not its parent


def test_several_trees_roots_leaves_and_cycles():
    parents = {'odom': 'map', 'base': 'odom', 'laser': 'base', 'camera': 'base',
               'turtle2': 'world', 'a': 'b', 'b': 'a', 'c': 'a'}
    tree = tf_tree.TfTree.from_parents('bag', parents)
    assert tree.roots == ['map', 'world']
    assert tree.trees() == [('map', ['map', 'odom', 'base', 'camera', 'laser']),
                            ('world', ['world', 'turtle2'])]
    assert tree.cyclic_frames() == ['a', 'b', 'c']
    assert tree.leaves('map') == ['camera', 'laser']
    assert tree.chain('laser') == ['map', 'odom', 'base', 'laser']
    assert tree.root_of('c') is None
    with pytest.raises(Lab3Error, match='cycle through c'):
        tree.chain('c')


def test_memory_stays_flat_however_long_the_stream():
    def peak(seconds):
        builder = tf_tree.TfTreeBuilder()
        transform = _transform(0, 'odom', 'base')
        tracemalloc.start()
        for index in range(int(seconds * 100)):
            transform.header.stamp = rospy.Time(0, index * 10000000)
            builder.add(transform, '/x', False)
        result = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert builder.tree('t').edges['base'].buffer_length == pytest.approx(10.0)
        return result
    assert peak(1000) < 1.5 * peak(100)


def _write_bag(path, with_callerid=True):
    header = {'callerid': '/old_robot', 'latching': '0'}
    with rosbag.Bag(path, 'w') as bag:
        static = TFMessage([_transform(0, '/base_link', '/laser', x=0.1)])
        bag.write('/tf_static', static, rospy.Time(1),
                  connection_header=dict(header, callerid='/rsp', latching='1',
                                         topic='/tf_static', type=TFMessage._type,
                                         md5sum=TFMessage._md5sum,
                                         message_definition=TFMessage._full_text)
                  if with_callerid else None)
        for index in range(50):
            stamp = 1 + 0.05 * index
            message = TF1_MESSAGE(transforms=[_transform(stamp, '/odom', '/base_link', x=index)])
            bag.write('/tf', message, rospy.Time.from_sec(stamp),
                      connection_header=dict(header, topic='/tf', type=TF1_MESSAGE._type,
                                             md5sum=TF1_MESSAGE._md5sum,
                                             message_definition=TF1_MESSAGE._full_text)
                      if with_callerid else None)


def test_read_a_tf1_era_bag_with_its_callerids(tmp_path):
    path = str(tmp_path / 'old.bag')
    _write_bag(path)
    with rosbag.Bag(path) as bag:
        tree = tf_tree.read_tf_tree(bag, 'old.bag')
    assert tree.parents == {'laser': 'base_link', 'base_link': 'odom'}
    assert tree.edges['laser'].broadcaster == '/rsp' and tree.edges['laser'].static
    base = tree.edges['base_link']
    assert base.broadcaster == '/old_robot' and base.count == 50
    assert base.rate == pytest.approx(50 / 2.45)


def test_a_bag_without_callerids_says_so(tmp_path):
    path = str(tmp_path / 'plain.bag')
    _write_bag(path, with_callerid=False)
    with rosbag.Bag(path) as bag:
        tree = tf_tree.read_tf_tree(bag, 'plain.bag')
    assert {e.broadcaster for e in tree.edges.values()} == {tf_tree.NO_AUTHORITY}


@pytest.mark.parametrize('topic, message, match', [
    ('/scan', String('x'), 'no /tf or /tf_static'),
    ('/tf', String('x'), '/tf carries std_msgs/String'),
    ('/tf', TFMessage([_transform(1, 'a', 'a')]), r'no transform on /tf that tf2 would keep'),
])
def test_bags_without_a_usable_tree(tmp_path, topic, message, match):
    path = str(tmp_path / 'bad.bag')
    with rosbag.Bag(path, 'w') as bag:
        bag.write(topic, message, rospy.Time(1))
    with rosbag.Bag(path) as bag, pytest.raises(Lab3Error, match=match):
        tf_tree.read_tf_tree(bag, 'bad.bag')
