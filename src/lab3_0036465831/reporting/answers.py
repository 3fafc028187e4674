"""The answer sheet: the written answers of Tasks 2-4, computed from the bags.

:func:`analyse_bag` reads what the questions ask about (the tf tree, the fixed base-to-laser
transform, the laser scan topic, its frame id and beam geometry, how long the robot stands
still) and :func:`render` writes the answers, every value and command line built from those
facts and the JMBAG, nothing typed in.

The robot frame is the parent of the scan's frame (the laser is mounted on the robot base);
the fixed (world) frame is the root of the tf tree. The same rules read a Stage recording.
"""
from __future__ import annotations

import math
import os
import re
from typing import Dict, List, NamedTuple, Optional, Sequence, Tuple

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io.frames import canonical_topic, normalize_frame_id
from lab3_0036465831.core.planar import yaw_from_quaternion
from lab3_0036465831.reporting.tf_tree import Edge, TfTree, Transform, read_tf_tree

SCAN_TYPE = 'sensor_msgs/LaserScan'


class BagFacts(NamedTuple):
    """What the answer sheet needs from a bag.

    Attributes:
        bag_name: the bag's file name (as the commands use it).
        tree: the bag's tf tree (every edge, static or moving, with its values).
        scan_topic: the LaserScan topic; scan_frame: its messages' frame id.
        angle_mins, angle_increments: the first ``count`` scans' values, in bag order.
        beam_count: beams in the first scan.
        still_seconds: how long the robot frame stays put in the fixed frame at the start.
        duration: the bag's length in seconds.
        scan_topic_count: how many LaserScan topics the bag has.
    """

    bag_name: str
    tree: TfTree
    scan_topic: str
    scan_frame: str
    angle_mins: Tuple[float, ...]
    angle_increments: Tuple[float, ...]
    beam_count: int
    still_seconds: float
    duration: float
    scan_topic_count: int = 1

    @property
    def parents(self) -> Dict[str, str]:
        """child frame -> parent frame, every edge of the tf tree."""
        return self.tree.parents

    @property
    def frames(self) -> List[str]:
        """Every frame of the laser's tree, root first, then by depth and name."""
        return [name for name in self.tree.all_frames() if self.tree.root_of(name) == self.root]

    @property
    def other_frames(self) -> List[str]:
        """Frames of other trees, unconnected to the laser's (a real robot's extras)."""
        return [name for name in self.tree.all_frames() if self.tree.root_of(name) != self.root]

    @property
    def roots(self) -> List[str]:
        """Frames without a parent."""
        return self.tree.roots

    @property
    def root(self) -> str:
        """The world frame: the root of the tree, the laser's tree when there are several."""
        roots = self.roots
        if len(roots) == 1:
            return roots[0]
        if self.scan_frame in self.parents:
            return self.chain(self.scan_frame)[0]
        raise Lab3Error('%s: the tf tree has %d roots (%s), and the scan frame %s is in none'
                        % (self.bag_name, len(roots), ', '.join(roots), self.scan_frame))

    @property
    def leaves(self) -> List[str]:
        """Frames of the laser's tree without children."""
        return self.tree.leaves(self.root)

    def children(self, frame: str) -> List[str]:
        """The frames whose parent is ``frame``."""
        return self.tree.children(frame)

    def chain(self, frame: str) -> List[str]:
        """The frames from the root down to ``frame``."""
        return self.tree.chain(frame)

    def fixed_edge(self, parent: str, child: str) -> Optional[Tuple[Transform, str]]:
        """The values and topic of a fixed edge: on /tf_static, or constant on /tf; else None."""
        return self.tree.fixed_edge(parent, child)

    def _rigid_chain(self) -> List[str]:
        """The frames rigidly attached to the laser, from the top one down to its parent.

        The laser's parent always counts (the laser is mounted on the robot); above it, a
        frame counts while its edge is fixed and its parent is not the root (the world).
        """
        if self.scan_frame not in self.parents:
            raise Lab3Error('%s: the scan frame %s is not in the tf tree'
                            % (self.bag_name, self.scan_frame))
        chain = [self.parents[self.scan_frame]]
        while (chain[0] in self.parents and self.parents[chain[0]] in self.parents
               and self.parents[chain[0]] not in chain
               and self.fixed_edge(self.parents[chain[0]], chain[0]) is not None):
            chain.insert(0, self.parents[chain[0]])
        return chain

    @property
    def moving_frame(self) -> str:
        """The top of the laser's rigid chain: the child of the edge that moves the robot."""
        return self._rigid_chain()[0]

    @property
    def robot_frame(self) -> str:
        """The robot base frame, rigidly carrying the laser.

        The laser's parent for a laser mounted on the base itself. In a longer rigid chain
        (base_footprint -> base_link -> laser_mount -> laser), REP 105's ``base_link`` when
        the chain has it, else the top of the chain.
        """
        chain = self._rigid_chain()
        return 'base_link' if 'base_link' in chain else chain[0]

    def mount_edges(self) -> List[Tuple[str, str]]:
        """The (parent, child) edges from the robot frame down to the scan frame."""
        chain = self._rigid_chain() + [self.scan_frame]
        chain = chain[chain.index(self.robot_frame):]
        return list(zip(chain[:-1], chain[1:]))


def jmbag_from_package(name: str) -> str:
    """Return the JMBAG in a package name ``lab3_<JMBAG>``."""
    match = re.fullmatch(r'lab3_([0-9]{2,})', name)
    if not match:
        raise Lab3Error('package name %r is not lab3_<JMBAG>' % name)
    return match.group(1)


def j_of(jmbag: str) -> int:
    """Return j, the last two digits of the JMBAG plus 100 (Task 3 c)."""
    if not re.fullmatch(r'[0-9]{2,}', jmbag):
        raise Lab3Error('JMBAG must be digits, got %r' % jmbag)
    return int(jmbag[-2:]) + 100


def package_name(package_xml: str) -> str:
    """Return the <name> of a package.xml."""
    try:
        with open(package_xml, encoding='utf-8') as stream:
            match = re.search(r'<name>\s*([^<\s]+)\s*</name>', stream.read())
    except OSError as err:
        raise Lab3Error('cannot read %s: %s' % (package_xml, err.strerror)) from err
    if not match:
        raise Lab3Error('%s has no <name>' % package_xml)
    return match.group(1)


def _scan_topics(topics: dict) -> List[str]:
    return sorted(name for name, info in topics.items() if info.msg_type == SCAN_TYPE)


def _choose_scan_topic(bag_name: str, topics: dict, scan_topic: Optional[str]) -> str:
    """Return the LaserScan topic: the one given, else the bag's only one."""
    scan_topics = _scan_topics(topics)
    if scan_topic is not None:
        # Either spelling names a topic: 'scan_rear' is /scan_rear, as the bag may have it.
        wanted = canonical_topic(scan_topic)
        matches = [name for name in scan_topics if canonical_topic(name) == wanted]
        if not matches:
            raise Lab3Error('%s has no LaserScan topic %s; its LaserScan topics: %s'
                            % (bag_name, wanted, ', '.join(scan_topics) or 'none'))
        return matches[0]
    if len(scan_topics) != 1:
        raise Lab3Error('%s has %d LaserScan topics (%s); one expected (choose one with '
                        '--scan-topic)'
                        % (bag_name, len(scan_topics), ', '.join(scan_topics) or 'none'))
    return scan_topics[0]


def analyse_bag(bag, bag_name: str, count: int, scan_topic: Optional[str] = None
                ) -> BagFacts:
    """Read the facts of an open ``rosbag.Bag``.

    Args:
        bag: the open bag.
        bag_name: its file name, for the commands and messages.
        count: how many scans' angle_min and angle_increment to read (j).
        scan_topic: the LaserScan topic to answer about; None: the bag's only one.

    Raises:
        Lab3Error: no LaserScan topic, more than one (and none chosen), no tf, or fewer
            than ``count`` scans.
    """
    topics = bag.get_type_and_topic_info().topics
    scan_topic = _choose_scan_topic(bag_name, topics, scan_topic)
    if topics[scan_topic].message_count < count:
        raise Lab3Error('%s has only %d messages on %s, fewer than j = %d'
                        % (bag_name, topics[scan_topic].message_count, scan_topic, count))
    tree = read_tf_tree(bag, bag_name)
    angle_mins = []
    angle_increments = []
    scan_frame = None
    beam_count = 0
    for _, scan, _ in bag.read_messages(topics=[scan_topic]):
        if scan_frame is None:
            # tf1-era headers say '/laser' for the tree's 'laser'.
            scan_frame = normalize_frame_id(scan.header.frame_id)
            beam_count = len(scan.ranges)
        angle_mins.append(scan.angle_min)
        angle_increments.append(scan.angle_increment)
        if len(angle_mins) == count:
            break
    facts = BagFacts(bag_name, tree, scan_topic, scan_frame, tuple(angle_mins),
                     tuple(angle_increments), beam_count, 0.0,
                     bag.get_end_time() - bag.get_start_time(), len(_scan_topics(topics)))
    # The edge above the laser's rigid chain is the one that moves the robot.
    still = _still_seconds(tree.edges.get(facts.moving_frame), bag.get_start_time())
    return facts._replace(still_seconds=still)


def _still_seconds(edge: Optional[Edge], start: float) -> float:
    """Seconds from the bag's start to the first transform of ``edge`` unlike its first.

    0 for no edge or a static one; up to its last transform when it never changes.
    """
    if edge is None or edge.static or edge.count == 0:
        return 0.0
    if edge.first_change is None:
        return edge.last_stamp - start
    return edge.first_change - start


def read_bag_facts(path: str, count: int, scan_topic: Optional[str] = None) -> BagFacts:
    """Open a bag file and read its facts (see :func:`analyse_bag`)."""
    from lab3_0036465831.ros_io.bagio import open_bag

    with open_bag(path) as bag:
        return analyse_bag(bag, os.path.basename(path), count, scan_topic)


def _number(value: float) -> str:
    """Format a value as rostopic echo prints it (Python's repr), -0.0 as 0.0."""
    return repr(value + 0.0)


def _vector(values: Sequence[float]) -> str:
    return '(%s)' % ', '.join(_number(v) for v in values)


def _compose(first: Transform, second: Transform) -> Transform:
    """Return the transform ``first * second`` (second's frame expressed in first's parent)."""
    ax, ay, az, aw = first.rotation
    bx, by, bz, bw = second.rotation
    rotation = (aw * bx + ax * bw + ay * bz - az * by,
                aw * by - ax * bz + ay * bw + az * bx,
                aw * bz + ax * by - ay * bx + az * bw,
                aw * bw - ax * bx - ay * by - az * bz)
    # Rotate second's translation by first's rotation: v + 2 w (q x v) + 2 q x (q x v).
    vx, vy, vz = second.translation
    cx, cy, cz = ay * vz - az * vy, az * vx - ax * vz, ax * vy - ay * vx
    ddx, ddy, ddz = ay * cz - az * cy, az * cx - ax * cz, ax * cy - ay * cx
    tx, ty, tz = first.translation
    translation = (tx + vx + 2 * (aw * cx + ddx), ty + vy + 2 * (aw * cy + ddy),
                   tz + vz + 2 * (aw * cz + ddz))
    return Transform(translation, rotation)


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


def _yaw_degrees(rotation: Sequence[float]) -> float:
    return math.degrees(yaw_from_quaternion(rotation[2], rotation[3]))


def render(package: str, jmbag: str, fer: BagFacts, stage: BagFacts,
           stage_source: str) -> str:
    """Return the answer sheet (Markdown).

    Args:
        package: the catkin package (``lab3_<JMBAG>``).
        jmbag: the JMBAG.
        fer: the facts of fer-bc-ground-floor.bag.
        stage: the facts of a Stage recording (or of the Stage conventions).
        stage_source: where the Stage facts come from, for the sheet.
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
        'rosbag play --clock --start %d %s' % (skip, bag),
        'rosrun rqt_tf_tree rqt_tf_tree',
        '```',
        '',
        'The robot stands still for the first %.1f s of the bag (%.0f s long), hence'
        % (fer.still_seconds, fer.duration),
        '`--start %d`.' % skip,
        '',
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
        '### b) The fixed transform between the vehicle base frame and the laser frame',
        '',
        '`%s -> %s`, %s; `rosrun tf tf_echo %s %s` shows it:'
        % (parent, laser, mount_source, parent, laser),
        '',
        '- Translation (x, y, z) [m]: %s' % _vector(mount.translation),
        '- Rotation quaternion (x, y, z, w): %s (yaw %s degrees)'
        % (_vector(mount.rotation), _number(round(_yaw_degrees(mount.rotation), 9))),
        '',
        '### k) Trajectory visualization node for the bag',
        '',
        '```',
        '%s _fixed_frame_id:=%s _robot_frame_id:=%s' % (trajectory, root, robot),
        '```',
        '',
        '### m) Trajectory visualization node for Stage',
        '',
        '```',
        '%s _fixed_frame_id:=%s _robot_frame_id:=%s' % (trajectory, stage_root, stage_robot),
        '```',
        '',
        'Stage\'s world frame is `%s` (tf %s); set it as the fixed frame in RViz too.'
        % (stage_root, ' -> '.join('`%s`' % f for f in stage.chain(stage.scan_frame))),
        '',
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
        'rostopic echo -b %s -n %d %s/angle_min' % (bag, j, fer.scan_topic),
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
        % (fer.beam_count, fer.beam_count - 1),
        '',
        '### g) laserscan_to_points.py for the bag',
        '',
        'The node subscribes to `scan`; remap it to the bag\'s topic:',
        '',
        '```',
        '%s scan:=%s' % (points, scan_remap),
        'rosbag play --clock %s' % bag,
        '```',
        '',
        '(The Task 3 version, kept as `laserscan_to_points_task3.py`, runs with the same '
        'remapping.)',
        '',
        '### h) The frame id of the LaserScan messages',
        '',
        '`%s`, examined with' % fer.scan_frame,
        '',
        '```',
        'rostopic echo -b %s -n 1 %s/header/frame_id' % (bag, fer.scan_topic),
        '```',
        '',
        '### i) laserscan_to_points.py for Stage',
        '',
        '```',
        '%s scan:=%s' % (points, stage_scan),
        '```',
        '',
        '## Task 4: Mapping with known poses',
        '',
        '### f) Points in the fixed frame, the bag',
        '',
        '```',
        '%s scan:=%s _fixed_frame_id:=%s' % (points, scan_remap, root),
        '```',
        '',
        '### h) The map from the bag (map_fer.png)',
        '',
        '```',
        'rosparam set use_sim_time true',
        '%s _fixed_frame_id:=%s _robot_frame_id:=%s' % (trajectory, root, robot),
        '%s scan:=%s _fixed_frame_id:=%s _accumulate_points:=true _accumulate_every_n:=50'
        % (points, scan_remap, root),
        'rosbag play --clock %s' % bag,
        '```',
        '',
        '### h) The map from Stage (map_stage.png) and its recording',
        '',
        '```',
        '%s _fixed_frame_id:=%s _robot_frame_id:=%s' % (trajectory, stage_root, stage_robot),
        '%s scan:=%s _fixed_frame_id:=%s _accumulate_points:=true _accumulate_every_n:=1'
        % (points, stage_scan, stage_root),
        'rosrun %s teleop_keyboard.py' % package,
        'rosbag record -o stage_exploration /tf /%s' % stage_scan,
        '```',
        '',
    ]
    return '\n'.join(lines)


def stage_conventions() -> BagFacts:
    """Return the Stage facts stage_ros gives (SPEC_NOTES.md, Stage), for use without a bag.

    stageros publishes ``base_scan`` in ``base_laser_link`` and the tf tree
    ``odom -> base_footprint -> base_link -> base_laser_link``.
    """
    parents = {'base_footprint': 'odom', 'base_link': 'base_footprint',
               'base_laser_link': 'base_link'}
    return BagFacts('stage', TfTree.from_parents('stage', parents), 'base_scan',
                    'base_laser_link', (), (), 0, 0.0, 0.0)


def find_stage_bag(folder: str) -> Optional[str]:
    """Return the newest ``stage_exploration*.bag`` in a folder, or None."""
    try:
        names = sorted(name for name in os.listdir(folder)
                       if name.startswith('stage_exploration') and name.endswith('.bag'))
    except OSError:
        return None
    return os.path.join(folder, names[-1]) if names else None
