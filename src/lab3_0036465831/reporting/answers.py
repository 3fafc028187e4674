"""The answer sheet: the written answers of Tasks 2-4, computed from the bags.

:func:`render` writes the answers from the facts of the bags
(:mod:`~lab3_0036465831.reporting.bag_facts`: the tf tree, the fixed base-to-laser
transform, the laser scan topic, its frame id and beam geometry, how long the robot stands
still) and the JMBAG: every value and command line built from those, nothing typed in.
"""
from __future__ import annotations

import math
import shlex
from typing import List, Optional, Sequence, Tuple

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.core.planar import is_yaw_only
from lab3_0036465831.geometry import compose_transforms, rpy_from_quaternion, yaw_from_quaternion
from lab3_0036465831.reporting.package_info import (  # noqa: F401 (read here by tools)
    j_of, jmbag_from_package, package_name)
from lab3_0036465831.reporting.bag_facts import BagFacts
from lab3_0036465831.reporting.tf_tree import CACHE_SECONDS, Transform
from lab3_0036465831.ros_io.scan_topics import SCAN_TYPE


def _past_the_last(j: int, beam_count: int) -> str:
    """Return the sentence saying that index j is past the scan's last measurement, or ''."""
    if j < beam_count:
        return ''
    return (' Index j = %d is past the last one: these scans have no measurement j, and the '
            'angle above is where it would be.' % j)


def _number(value: float) -> str:
    """Format a value as rostopic echo prints it (Python's repr), -0.0 as 0.0."""
    return repr(value + 0.0)


def _vector(values: Sequence[float]) -> str:
    return '(%s)' % ', '.join(_number(v) for v in values)


def _compose(first: Transform, second: Transform) -> Transform:
    """Return the transform ``first * second`` (second's frame expressed in first's parent)."""
    return Transform(*compose_transforms(first, second))


def _static_mount(facts: BagFacts) -> Tuple[str, str, Transform, str]:
    """The fixed robot-to-laser transform and where it comes from.

    Each edge from the robot frame to the laser must be on /tf_static or constant on /tf
    (tf1-era robots and stageros publish fixed mounts on /tf); a chain of them is composed.

    Returns:
        (robot frame, laser frame, transform, the sheet's words for its source).
    """
    pieces = []
    mount = None
    for parent, child in facts.mount_edges():
        fixed = facts.fixed_edge(parent, child)
        if fixed is None:
            raise Lab3Error('%s: %s -> %s is neither on /tf_static nor constant on /tf'
                            % (facts.bag_name, parent, child))
        values, topic = fixed
        mount = values if mount is None else _compose(mount, values)
        pieces.append((parent, child, topic))
    if len(pieces) == 1:
        source = 'published on `%s`' % pieces[0][2]
        if pieces[0][2] == '/tf':
            source += ' (the same values in every message)'
    else:
        source = 'the composition of the fixed transforms %s' % ', '.join(
            '`%s -> %s` (on `%s`)' % piece for piece in pieces)
    return facts.robot_frame, facts.scan_frame, mount, source


def _degrees(angle: float) -> str:
    return _number(round(math.degrees(angle), 9))


def _rotation_angles(rotation: Sequence[float]) -> str:
    """The angles of a mount's rotation: its yaw, or roll, pitch and yaw as tf_echo has them.

    The yaw 2 atan2(z, w) holds for a rotation about z alone; a laser mounted upside down
    or tilted has a roll or pitch, and then only the RPY angles describe it.
    """
    if is_yaw_only(rotation[0], rotation[1]):
        return '(yaw %s degrees)' % _degrees(yaw_from_quaternion(rotation[2], rotation[3]))
    return '(roll %s, pitch %s, yaw %s degrees)' % tuple(
        _degrees(angle) for angle in rpy_from_quaternion(tuple(rotation)))


def _shell(word: str) -> str:
    """A word of a command line, quoted if the shell would split or expand it."""
    return shlex.quote(str(word))


def _tf_tree_words(package: str, facts: BagFacts, picture: Optional[str]) -> List[str]:
    """The picture of a bag's tf tree, how to draw it, and its edges as rqt_tf_tree has them."""
    lines = []
    if picture:
        lines += ['![The tf tree of %s](%s)' % (facts.bag_name, picture), '']
    lines += [
        'On ROS Noetic, rqt_tf_tree shows this tree while the bag plays. Debian 12 has no '
        'rqt_tf_tree; here this package draws the same tree from the bag itself, without '
        'playing it:',
        '',
        '```',
        'rosrun %s bag_tf_tree.py %s -o %s' % (package, _shell(facts.bag_name),
                                               _shell(picture or 'tf_tree.png')),
        '```',
        '',
        'Its edges, as tf2 holds them once the bag has played to its end (rates over each '
        "frame's last %g s, the tf2 buffer rqt_tf_tree reads):" % CACHE_SECONDS,
        '',
        '| Edge | Broadcaster | Average rate | Buffer length | Transforms in the bag |',
        '| --- | --- | --- | --- | --- |',
    ]
    for frame in facts.frames:
        edge = facts.tree.edges.get(frame)
        if edge is None:
            continue
        rate, length = (('static (`/tf_static`)', '-') if edge.static else
                        ('%.3f Hz' % edge.rate, '%.3f s' % edge.buffer_length))
        lines.append('| `%s -> %s` | `%s` | %s | %s | %d |' % (
            edge.parent, edge.child, edge.broadcaster, rate, length, edge.count))
    return lines + ['']


def _unlatched_static_words(facts: BagFacts, skip: int) -> List[str]:
    """A warning when ``--start`` would drop the bag's fixed transforms, else nothing.

    rosbag play re-sends the messages of a latched topic that --start skips; a /tf_static
    recorded without ``latching: 1`` is skipped like any other topic, and the nodes then
    never hear the transforms it carries.
    """
    static = [edge for edge in facts.tree.edges.values()
              if edge.static and facts.tree.root_of(edge.child) == facts.root]
    if skip <= 0 or facts.tf_static_latched is not False or not static:
        return []
    return ['This bag\'s `/tf_static` is not latched (its connection header lacks '
            '`latching: 1`), so `--start` drops it and the nodes never hear %s: to run them, '
            'play the bag from its start (`rosbag play --clock %s`).'
            % (', '.join('`%s -> %s`' % (edge.parent, edge.child) for edge in static),
               _shell(facts.bag_name)), '']


def _frame_id_words(facts: BagFacts) -> str:
    """The scan header's frame id as recorded, and tf's name for it when that differs."""
    header = facts.scan_header_frame_id or facts.scan_frame
    if header == facts.scan_frame:
        return '`%s`, examined with' % header
    return ('`%s` (tf2 names this frame `%s`: it drops the leading `/` of tf1-era ids), '
            'examined with' % (header, facts.scan_frame))


def render(package: str, jmbag: str, fer: BagFacts, stage: BagFacts, stage_source: str,
           fer_picture: Optional[str] = None, stage_picture: Optional[str] = None) -> str:
    """Return the answer sheet (Markdown).

    Args:
        package: the catkin package (``lab3_<JMBAG>``).
        jmbag: the JMBAG.
        fer: the facts of fer-bc-ground-floor.bag.
        stage: the facts of a Stage recording (or of the Stage conventions).
        stage_source: where the Stage facts come from, for the sheet.
        fer_picture, stage_picture: the pictures of the two tf trees, relative to the
            sheet; None: no picture.
    """
    j = j_of(jmbag)
    bag = fer.bag_name
    root = fer.root
    robot = fer.robot_frame
    parent, laser, mount, mount_source = _static_mount(fer)
    angle_min = fer.angle_mins[0]
    angle_increment = fer.angle_increments[0]
    constant = len(set(fer.angle_mins)) == 1 and len(set(fer.angle_increments)) == 1
    angle_j = angle_min + j * angle_increment
    skip = int(math.floor(fer.still_seconds))
    scan_remap = fer.scan_topic
    stage_scan = stage.scan_topic.lstrip('/')
    stage_root = stage.root
    stage_robot = stage.robot_frame
    # Command lines take each name as one shell word (frames and bags may have spaces).
    bag_word, root_word, robot_word = _shell(bag), _shell(root), _shell(robot)
    scan_word, stage_scan_word = _shell(scan_remap), _shell(stage_scan)
    stage_root_word, stage_robot_word = _shell(stage_root), _shell(stage_robot)
    trajectory = 'rosrun %s trajectory_visualization.py' % package
    points = 'rosrun %s laserscan_to_points.py' % package
    lines = [
        '# Lab 3 answers: %s' % package,
        '',
        'Generated by `tools/make_answers.py` from `%s`, the Stage answers from %s.'
        % (bag, stage_source),
        'Do not edit by hand: run `make answers` again.',
        '',
        '- JMBAG: %s' % jmbag,
        '- j = last two digits + 100 = %s + 100 = **%d**' % (jmbag[-2:], j),
        '',
        '## Task 2: Visualizing the trajectory',
        '',
        '### a) Playing the bag, the tf tree',
        '',
        '```',
        'rosparam set use_sim_time true',
        'rosbag play --clock --start %d %s' % (skip, bag_word),
        'rosrun rqt_tf_tree rqt_tf_tree',
        '```',
        '',
        ('The robot stands still for the first %.1f s of the bag (%.0f s long), hence\n'
         '`--start %d`.' % (fer.still_seconds, fer.duration, skip)) if fer.robot_moves else
        ('The robot does not move in %s (%.0f s long): play it from the start\n'
         '(`--start 0`).' % (bag, fer.duration)),
        '',
    ] + _unlatched_static_words(fer, skip) + [
        '- Frames in the tree: %s' % ', '.join('`%s`' % f for f in fer.frames),
        '- Root (world) frame: `%s`' % root,
        '- Its child frame: %s' % ', '.join('`%s`' % f for f in fer.children(root)),
        '- Leaf frame (no children): %s' % ', '.join('`%s`' % f for f in fer.leaves),
        '- The tree: %s' % ' -> '.join('`%s`' % f for f in fer.chain(laser)),
    ] + ([
        '- Unconnected to it (other trees in the bag): %s'
        % ', '.join('`%s`' % f for f in fer.other_frames),
    ] if fer.other_frames else []) + [
        '',
    ] + _tf_tree_words(package, fer, fer_picture) + [
        '### b) The fixed transform between the vehicle base frame and the laser frame',
        '',
        '`%s -> %s`, %s; `rosrun tf tf_echo %s %s` shows it:'
        % (parent, laser, mount_source, _shell(parent), _shell(laser)),
        '',
        '- Translation (x, y, z) [m]: %s' % _vector(mount.translation),
        '- Rotation quaternion (x, y, z, w): %s %s'
        % (_vector(mount.rotation), _rotation_angles(mount.rotation)),
        '',
        '### k) Trajectory visualization node for the bag',
        '',
        '```',
        '%s _fixed_frame_id:=%s _robot_frame_id:=%s' % (trajectory, root_word, robot_word),
        '```',
        '',
        '### m) Trajectory visualization node for Stage',
        '',
        '```',
        '%s _fixed_frame_id:=%s _robot_frame_id:=%s'
        % (trajectory, stage_root_word, stage_robot_word),
        '```',
        '',
        'Stage\'s world frame is `%s` (tf %s); set it as the fixed frame in RViz too.'
        % (stage_root, ' -> '.join('`%s`' % f for f in stage.chain(stage.scan_frame))),
        '',
    ] + ([
        '![The tf tree of the Stage recording](%s)' % stage_picture,
        '',
    ] if stage_picture else []) + [
        'The simulator and the keyboard teleop, each in its own terminal (with the course\'s '
        'stage_ros: `rosrun stage_ros stageros simple_rps.world` and '
        '`rosrun teleop_twist_keyboard teleop_twist_keyboard.py`; this package brings '
        'stand-ins with the same interface):',
        '',
        '```',
        'rosrun %s stage_sim.py' % package,
        'rosrun %s teleop_keyboard.py' % package,
        '```',
        '',
        'or all of Tasks 2-4 on Stage at once, driven by the autopilot: '
        '`roslaunch %s stage.launch rviz:=true`.' % package,
        '',
        '## Task 3: Laser sensor visualization',
        '',
        '### b) The laser scan topic',
        '',
        '`%s` (type `%s`), found with `rosbag info %s`, which lists every topic with its'
        % (fer.scan_topic, SCAN_TYPE, bag),
        'message type; %s.' % ('it is the only `%s` topic' % SCAN_TYPE
                               if fer.scan_topic_count == 1 else
                               'it is the one asked for of its %d `%s` topics'
                               % (fer.scan_topic_count, SCAN_TYPE)),
        '',
        '### c) j',
        '',
        'j = %d' % j,
        '',
        '### d) angle_min of the first j messages',
        '',
        '```',
        'rostopic echo -b %s -n %d %s' % (bag_word, j, _shell(fer.scan_topic + '/angle_min')),
        '```',
        '',
        '- angle_min = %s rad (%s degrees)'
        % (_number(angle_min), _number(round(math.degrees(angle_min), 9))),
        '- angle_increment = %s rad (%s degrees)'
        % (_number(angle_increment), _number(round(math.degrees(angle_increment), 9))),
        '- Both are the same in all of the first %d messages: %s'
        % (j, 'yes' if constant else 'no'),
        '- Angle of the measurement with index j = %d: angle_min + %d * angle_increment = '
        '%s rad (%s degrees)'
        % (j, j, _number(angle_j), _number(round(math.degrees(angle_j), 9))),
        '- Each scan has %d measurements (indices 0 to %d).'
        % (fer.beam_count, fer.beam_count - 1) + _past_the_last(j, fer.beam_count),
        '',
        '### g) laserscan_to_points.py for the bag',
        '',
        'The node subscribes to `scan`; remap it to the bag\'s topic:',
        '',
        '```',
        '%s scan:=%s' % (points, scan_word),
        'rosbag play --clock %s' % bag_word,
        '```',
        '',
        '(The Task 3 version, kept as `laserscan_to_points_task3.py`, runs with the same '
        'remapping.)',
        '',
        '### h) The frame id of the LaserScan messages',
        '',
        _frame_id_words(fer),
        '',
        '```',
        'rostopic echo -b %s -n 1 %s' % (bag_word, _shell(fer.scan_topic + '/header/frame_id')),
        '```',
        '',
        '### i) laserscan_to_points.py for Stage',
        '',
        '```',
        '%s scan:=%s' % (points, stage_scan_word),
        '```',
        '',
        '## Task 4: Mapping with known poses',
        '',
        '### f) Points in the fixed frame, the bag',
        '',
        '```',
        '%s scan:=%s _fixed_frame_id:=%s' % (points, scan_word, root_word),
        '```',
        '',
        '### h) The map from the bag (map_fer.png)',
        '',
        '```',
        'rosparam set use_sim_time true',
        '%s _fixed_frame_id:=%s _robot_frame_id:=%s' % (trajectory, root_word, robot_word),
        '%s scan:=%s _fixed_frame_id:=%s _accumulate_points:=true _accumulate_every_n:=50'
        % (points, scan_word, root_word),
        'rosbag play --clock %s' % bag_word,
        '```',
        '',
        '### h) The map from Stage (map_stage.png) and its recording',
        '',
        '```',
        '%s _fixed_frame_id:=%s _robot_frame_id:=%s'
        % (trajectory, stage_root_word, stage_robot_word),
        '%s scan:=%s _fixed_frame_id:=%s _accumulate_points:=true _accumulate_every_n:=1'
        % (points, stage_scan_word, stage_root_word),
        'rosrun %s teleop_keyboard.py' % package,
        'rosbag record -o stage_exploration /tf %s' % _shell('/' + stage_scan),
        '```',
        '',
    ]
    return '\n'.join(lines)
