"""What the answer sheet needs to know of a bag, read from the bag itself.

:func:`read_bag_facts` reads the tf tree (see :mod:`~lab3_0036465831.reporting.tf_tree`),
the laser scan topic, its frame id and beam geometry, and how long the robot stands still.
The robot frame is the parent of the scan's frame (the laser is mounted on the robot base),
or REP 105's ``base_link`` in a longer rigid chain; the fixed (world) frame is the root of
the laser's tree. The same rules read a Stage recording.
"""
from __future__ import annotations

import os
from typing import Dict, List, NamedTuple, Optional, Tuple

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io import bagio
from lab3_0036465831.ros_io.scan_topics import choose_scan_topic, scan_topics
from lab3_0036465831.ros_io.frames import normalize_frame_id
from lab3_0036465831.reporting.tf_tree import (
    TF_STATIC_TOPIC, Edge, TfTree, Transform, read_tf_tree)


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
        scan_header_frame_id: the first scan's header.frame_id as recorded (what
            ``rostopic echo`` prints: a tf1-era '/laser' for the tree's 'laser'); '' when
            unknown, then ``scan_frame`` is meant.
        tf_static_latched: whether the bag's /tf_static is recorded as latched (rosbag play
            re-sends a latched topic when --start skips its messages, and drops an
            unlatched one); None when the bag has no /tf_static.
        robot_moves: False when the robot frame's transform never changes in the bag (then
            ``still_seconds`` is 0: there is no still start to skip).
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
    scan_header_frame_id: str = ''
    tf_static_latched: Optional[bool] = None
    robot_moves: bool = True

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
    scan_topic = choose_scan_topic(bag, bag_name, scan_topic)
    if topics[scan_topic].message_count < count:
        raise Lab3Error('%s has only %d messages on %s, fewer than j = %d'
                        % (bag_name, topics[scan_topic].message_count, scan_topic, count))
    tree = read_tf_tree(bag, bag_name)
    angle_mins = []
    angle_increments = []
    scan_frame = None
    header_frame_id = ''
    beam_count = 0
    for _, scan, _ in bag.read_messages(topics=[scan_topic]):
        if scan_frame is None:
            # tf1-era headers say '/laser' for the tree's 'laser'.
            header_frame_id = scan.header.frame_id
            scan_frame = normalize_frame_id(header_frame_id)
            beam_count = len(scan.ranges)
        angle_mins.append(scan.angle_min)
        angle_increments.append(scan.angle_increment)
        if len(angle_mins) == count:
            break
    facts = BagFacts(bag_name, tree, scan_topic, scan_frame, tuple(angle_mins),
                     tuple(angle_increments), beam_count, 0.0,
                     bag.get_end_time() - bag.get_start_time(), len(scan_topics(bag)),
                     header_frame_id, _latched(bag))
    # The edge above the laser's rigid chain is the one that moves the robot.
    edge = tree.edges.get(facts.moving_frame)
    if edge is not None and edge.count and (edge.static or edge.first_change is None):
        return facts._replace(robot_moves=False)
    return facts._replace(still_seconds=_still_seconds(edge, bag.get_start_time()))


def _latched(bag) -> Optional[bool]:
    """Whether every /tf_static message's connection header says ``latching: 1``.

    None when the bag has no /tf_static (either spelling). The headers come with the
    messages (``return_connection_header``); the first unlatched one ends the reading.
    """
    topics = bagio.topic_names(bag, TF_STATIC_TOPIC)
    if not topics:
        return None
    messages = bag.read_messages(topics=topics, raw=True, return_connection_header=True)
    return all(header.get('latching') in (b'1', '1') for _, _, _, header in messages)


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
    """Open a bag file and read its facts (see :func:`analyse_bag`).

    Raises:
        Lab3Error: what :func:`analyse_bag` raises, and a bag rosbag cannot read (one
            line naming it and the reason: see :mod:`~lab3_0036465831.ros_io.bagio`).
    """
    with bagio.open_bag(path) as bag:
        return analyse_bag(bag, os.path.basename(path), count, scan_topic)


def stage_conventions() -> BagFacts:
    """Return the Stage facts stage_ros gives, for use without a recording.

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
