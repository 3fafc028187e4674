"""The tf tree picture and scripts/bag_tf_tree.py: the graph drawn, its layout, bad input.

The graph is checked before it is drawn (the Picture and its DOT text) and after Graphviz
laid it out (``dot -Tplain`` gives every box's position): root above child, separate
trees side by side. The script runs as a user runs it, without a display, on the FER bag;
its main() is called in this process (lab3_testing.in_process), in the environment each
case sets, for the other formats and the bad input.
"""
import os
import re
import subprocess

import pytest
import rosbag
import rospy
import yaml
from genpy.dynamic import generate_dynamic
from geometry_msgs.msg import TransformStamped
from tf2_msgs.msg import TFMessage

import bag_tf_tree
from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.reporting import tf_tree, tf_tree_picture
from lab3_testing.bags import drop_index
from lab3_testing.compiled_ros import module
from lab3_testing.in_process import run_main
from lab3_testing.paths import REPO

SCRIPT = os.path.join(REPO, 'scripts', 'bag_tf_tree.py')
FER_BAG = os.path.join(REPO, 'data', 'fer-bc-ground-floor.bag')
REAL = os.path.join(REPO, '..', 'shared', 'data', 'real')
TF1_MESSAGE = generate_dynamic('tf/tfMessage', TFMessage._full_text)['tf/tfMessage']
PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


def _transform(stamp, parent, child, x=0.0):
    transform = TransformStamped()
    transform.header.stamp = rospy.Time.from_sec(stamp)
    transform.header.frame_id = parent
    transform.child_frame_id = child
    transform.transform.translation.x = x
    transform.transform.rotation.w = 1.0
    return transform


def _header(topic, message_class, callerid, latching):
    return {'topic': topic, 'type': message_class._type, 'md5sum': message_class._md5sum,
            'message_definition': message_class._full_text, 'callerid': callerid,
            'latching': latching}


# Two robots' trees in one tf1-era bag: '/map' -> '/odom' -> '/base' (+ a static laser),
# and '/world' -> '/turtle' with a frame id that DOT would choke on unescaped.
ODD_FRAME = 'cam "front" \\ left'


def _two_tree_bag(path):
    with rosbag.Bag(path, 'w') as bag:
        bag.write('/tf_static', TFMessage([_transform(0, 'base', 'laser', 0.2)]), rospy.Time(1),
                  connection_header=_header('/tf_static', TFMessage, '/rsp', '1'))
        for index in range(200):
            stamp = 1 + 0.05 * index
            transforms = [_transform(stamp, '/odom', '/base', index)]
            if index % 10 == 0:
                transforms += [_transform(stamp, '/map', '/odom'),
                               _transform(stamp, '/world', '/turtle', index),
                               _transform(stamp, '/turtle', ODD_FRAME)]
            bag.write('/tf', TF1_MESSAGE(transforms=transforms), rospy.Time.from_sec(stamp),
                      connection_header=_header('/tf', TF1_MESSAGE, '/robot', '0'))


def _tf2_yaml(path):
    """What tf2's buffer reports after hearing the whole bag (the reference)."""
    core = module('tf2_ros').BufferCore(rospy.Duration(tf_tree.CACHE_SECONDS))
    with rosbag.Bag(path) as bag:
        for topic, message, _, header in bag.read_messages(
                topics=['/tf', '/tf_static'], return_connection_header=True):
            callerid = header['callerid'].decode()
            for transform in message.transforms:
                if topic == '/tf_static':
                    core.set_transform_static(transform, callerid)
                else:
                    core.set_transform(transform, callerid)
    return yaml.safe_load(core.all_frames_as_yaml())


def _layout(source):
    """Lay the DOT text out with dot -Tplain: {label: (x, y)} of every box."""
    plain = subprocess.run(['dot', '-Tplain'], input=source, stdout=subprocess.PIPE,
                           universal_newlines=True, check=True).stdout
    positions = {}
    for line in plain.splitlines():
        fields = line.split()
        if fields and fields[0] == 'node':
            positions[fields[1]] = (float(fields[2]), float(fields[3]))
    return positions


# tf2 warns that the bag's dynamic message classes are not geometry_msgs'; values are right.
@pytest.mark.filterwarnings('ignore:.*should be of type')
def test_the_graph_of_two_trees(tmp_path):
    path = str(tmp_path / 'two.bag')
    _two_tree_bag(path)
    out = str(tmp_path / 'two.png')
    picture = tf_tree_picture.draw_bag(path, out)
    assert picture.trees == (('map', ('map', 'odom', 'base', 'laser')),
                             ('world', ('world', 'turtle', ODD_FRAME)))
    assert picture.rootless == ()
    assert {(e.parent, e.child) for e in picture.edges} == {
        ('map', 'odom'), ('odom', 'base'), ('base', 'laser'), ('world', 'turtle'),
        ('turtle', ODD_FRAME)}
    reference = _tf2_yaml(path)
    for edge in picture.edges:
        expected = reference[edge.child]
        assert edge.label[0] == 'Broadcaster: %s' % expected['broadcaster']
        if edge.static:
            assert edge.child == 'laser' and edge.label[1] == 'Static (/tf_static)'
            continue
        assert edge.label[1] == 'Average rate: %.3f Hz' % expected['rate']
        assert edge.label[2] == 'Buffer length: %.3f sec' % expected['buffer_length']
        assert edge.label[3] == 'Most recent transform: %.3f' % expected[
            'most_recent_transform']
    with open(out, 'rb') as stream:
        assert stream.read(8) == PNG_MAGIC


@pytest.mark.filterwarnings('ignore:.*should be of type')
@pytest.mark.parametrize('name, chain', [
    ('stage_reference/willow_scripted.bag',
     ['odom', 'base_footprint', 'base_link', 'base_laser_link']),
    ('turtle_tf_chase_2014-03-31.bag', ['world', 'turtle1', 'carrot']),
])
def test_recordings_made_by_others_against_tf2(tmp_path, name, chain):
    path = os.path.join(REAL, name)
    if not os.path.exists(path):
        pytest.skip('%s is not here (recordings by others, not part of the package)' % path)
    picture = tf_tree_picture.draw_bag(path, str(tmp_path / 'tree.png'))
    assert len(picture.trees) == 1 and picture.trees[0][0] == chain[0]
    assert set(chain) <= set(picture.frames)
    reference = _tf2_yaml(path)
    assert {edge.child for edge in picture.edges} == set(reference)
    for edge in picture.edges:
        expected = reference[edge.child]
        assert edge.parent == expected['parent']
        assert edge.label[0] == 'Broadcaster: %s' % expected['broadcaster']
        if not edge.static:
            assert edge.label[1] == 'Average rate: %.3f Hz' % expected['rate']
            assert edge.label[2] == 'Buffer length: %.3f sec' % expected['buffer_length']


def test_layout_root_on_top_and_trees_side_by_side(tmp_path):
    path = str(tmp_path / 'two.bag')
    _two_tree_bag(path)
    with rosbag.Bag(path) as bag:
        picture = tf_tree_picture.picture_of(tf_tree.read_tf_tree(bag, 'two.bag'))
    source = tf_tree_picture.dot_source(picture)
    ids = {frame: 'n%d' % index for index, frame in enumerate(picture.frames)}
    positions = _layout(source)
    assert set(positions) == set(ids.values())
    for edge in picture.edges:  # every parent is drawn above its child
        assert positions[ids[edge.parent]][1] > positions[ids[edge.child]][1]
    left = [positions[ids[f]][0] for f in picture.trees[0][1]]
    right = [positions[ids[f]][0] for f in picture.trees[1][1]]
    assert max(left) < min(right) or max(right) < min(left)
    # The odd frame id is shown literally (escaped for DOT, unescaped by it).
    svg = subprocess.run(['dot', '-Tsvg'], input=source, stdout=subprocess.PIPE,
                         universal_newlines=True, check=True).stdout
    assert 'cam &quot;front&quot; \\ left' in svg


def test_a_cycle_is_drawn_apart_with_a_warning(tmp_path):
    path = str(tmp_path / 'cycle.bag')
    with rosbag.Bag(path, 'w') as bag:
        transforms = [_transform(1, 'map', 'odom'), _transform(1, 'a', 'b'),
                      _transform(1, 'b', 'a')]
        bag.write('/tf', TFMessage(transforms), rospy.Time(1))
    warnings = []
    picture = tf_tree_picture.draw_bag(path, str(tmp_path / 'cycle.dot'), warnings.append)
    assert picture.trees == (('map', ('map', 'odom')),) and picture.rootless == ('a', 'b')
    assert len(warnings) == 1 and 'a, b form a cycle' in warnings[0]
    with open(str(tmp_path / 'cycle.dot')) as stream:
        source = stream.read()
    assert 'no root: a cycle' in source and source == tf_tree_picture.dot_source(picture)


def _run(*args, cwd=None, env=None):
    return subprocess.run([SCRIPT] + list(args), cwd=cwd, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, universal_newlines=True, timeout=120,
                          env=env)


def _headless_env(**changes):
    env = {k: v for k, v in os.environ.items() if k not in ('DISPLAY', 'WAYLAND_DISPLAY')}
    env.update(changes)
    return env


def _main(monkeypatch, *args, env):
    """The script's main() in this process with os.environ set to ``env`` (which the dot
    program it runs gets): a CompletedProcess, as _run."""
    for name in set(os.environ) - set(env):
        monkeypatch.delenv(name)
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    try:
        return run_main(bag_tf_tree.main, args)
    finally:
        monkeypatch.undo()


@pytest.mark.skipif(not os.path.exists(FER_BAG), reason='make data writes the FER bag')
def test_script_draws_the_fer_bag_headless_to_the_default_name(tmp_path):
    result = _run(FER_BAG, cwd=str(tmp_path), env=_headless_env())
    assert result.returncode == 0, result.stderr
    assert result.stdout == ''
    assert 'wrote fer-bc-ground-floor_tf_tree.png: 3 frames, 2 edges, 1 tree' in result.stderr
    assert os.listdir(str(tmp_path)) == ['fer-bc-ground-floor_tf_tree.png']
    with open(str(tmp_path / 'fer-bc-ground-floor_tf_tree.png'), 'rb') as stream:
        assert stream.read(8) == PNG_MAGIC


@pytest.mark.parametrize('fmt, magic', [('svg', b'<?xml'), ('pdf', b'%PDF'),
                                        ('dot', b'digraph')])
def test_other_formats_by_extension(tmp_path, monkeypatch, fmt, magic):
    path = str(tmp_path / 'two.bag')
    _two_tree_bag(path)
    out = tmp_path / ('tree.' + fmt)
    result = _main(monkeypatch, path, '-o', str(out), env=_headless_env())
    assert result.returncode == 0, result.stderr
    assert out.read_bytes().startswith(magic)


def _bad(tmp_path, kind):
    """Set up one kind of bad input; return (bag, output, environment)."""
    bag = str(tmp_path / 'two.bag')
    _two_tree_bag(bag)
    out = str(tmp_path / 'out.png')
    env = _headless_env()
    if kind == 'missing bag':
        bag = str(tmp_path / 'nothing.bag')
    elif kind == 'not a bag':
        bag = str(tmp_path / 'text.bag')
        with open(bag, 'w') as stream:
            stream.write('not a bag\n')
    elif kind == 'no index':
        drop_index(bag)
    elif kind == 'no tf':
        bag = str(tmp_path / 'notf.bag')
        with rosbag.Bag(bag, 'w') as writer:
            writer.write('/chatter', TFMessage(), rospy.Time(1))
    elif kind == 'bad extension':
        out = str(tmp_path / 'out.jpg')
    elif kind == 'no folder':
        out = str(tmp_path / 'nowhere' / 'out.png')
    elif kind == 'no dot program':
        # Only python3 on the PATH (for the script's shebang), no dot.
        only_python = tmp_path / 'python_only'
        only_python.mkdir()
        (only_python / 'python3').symlink_to('/usr/bin/python3')
        env['PATH'] = str(only_python)
    elif kind == 'dot fails':
        fake = tmp_path / 'bin'
        fake.mkdir()
        (fake / 'dot').write_text('#!/bin/sh\necho "Error: out of fonts" >&2\n'
                                  'echo half > "$3"\nexit 3\n')
        (fake / 'dot').chmod(0o755)
        env['PATH'] = str(fake) + os.pathsep + env['PATH']
    return bag, out, env


@pytest.mark.parametrize('kind, match', [
    ('missing bag', 'no such file'),
    ('not a bag', 'text.bag: This does not appear to be a bag file'),
    ('no index', r'two\.bag has no index .*: bag_recover\.py \S*two\.bag writes'),
    ('no tf', 'has no /tf or /tf_static'),
    ('bad extension', 'must end in .png, .svg, .pdf, .dot'),
    ('no folder', 'does not exist'),
    ('no dot program', "cannot run Graphviz's dot program"),
    ('dot fails', 'dot could not draw .*: Error: out of fonts'),
])
def test_bad_input_one_line_nonzero_and_no_picture(tmp_path, monkeypatch, kind, match):
    bag, out, env = _bad(tmp_path, kind)
    before = set(os.listdir(str(tmp_path)))
    result = _main(monkeypatch, bag, '-o', out, env=env)
    assert result.returncode == 1
    assert result.stderr.count('\n') == 1 and 'Traceback' not in result.stderr
    assert result.stderr.startswith('bag_tf_tree.py: error: ')
    assert re.search(match, result.stderr), result.stderr
    assert set(os.listdir(str(tmp_path))) == before  # no picture, no temporary file


def test_bad_output_name_is_refused_before_reading(tmp_path):
    with pytest.raises(Lab3Error, match='must end in'):
        tf_tree_picture.draw_bag(str(tmp_path / 'missing.bag'), str(tmp_path / 'x.gif'))
