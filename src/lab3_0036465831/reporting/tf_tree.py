"""The tf tree of a bag, as tf2 holds it once the bag has played to its end.

One model serves the answer sheet (frames, root, leaves, the fixed mount, how long the
robot stands still) and the picture of the tree (``scripts/bag_tf_tree.py``): each frame's
edge to its parent with the facts rqt_tf_tree labels it with.

rqt_tf_tree asks a tf2 buffer for ``allFramesAsYAML``, which reports per child frame the
parent of its newest transform, the broadcaster (the callerid of the node whose transform
was stored last), ``rate`` = transforms in the buffer / (newest - oldest stamp, at least
0.0001 s), ``buffer_length`` = newest - oldest stamp, and the newest and oldest stamps. The
buffer keeps the last 10 s of stamps per frame (tf2_ros.Buffer's default cache time); a
static frame (first heard on /tf_static) keeps one transform and reports rate 10000,
buffer length 0 and stamp 0. :class:`TfTreeBuilder` applies tf2's own rules to the bag's
transforms in bag order, so the numbers are what rqt_tf_tree would show at the bag's end:
a transform tf2 drops (its own parent, an empty frame id, NaN, an unnormalised
quaternion, a stamp already in the buffer or older than its 10 s) is dropped here too.
The broadcaster is the callerid recorded in the bag (a live rqt_tf_tree on a played bag
names ``rosbag play``'s node instead). Memory stays flat: per frame, only the stamps of
the last 10 s are kept.
"""
from __future__ import annotations

import bisect
import math
import struct
from typing import Dict, List, NamedTuple, Optional, Tuple

import genpy

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io.frames import (TF_STATIC_TOPIC, TF_TOPIC, canonical_topic,
                                           normalize_frame_id)

TF_TOPICS = (TF_TOPIC, TF_STATIC_TOPIC)
# tf1's tf/tfMessage has tf2_msgs/TFMessage's fields (and md5sum) under another name.
TF_TYPES = ('tf2_msgs/TFMessage', 'tf/tfMessage')
# tf2_ros.Buffer's default cache time, which rqt_tf_tree's buffer uses.
CACHE_SECONDS = 10.0
NO_AUTHORITY = 'no recorded authority'
_NS = 1000000000
# tf2 divides by at least this span (s): a static frame's "rate" is 1 / 0.0001.
_MIN_SPAN = 0.0001
# tf2 refuses a rotation whose squared norm is further than this from 1.
_QUATERNION_TOLERANCE = 0.01
# Values that differ by less than this (metres, quaternion units) count as the same.
_SAME_TOLERANCE = 1e-9
# Compact a frame's stamp list once this many pruned stamps lead it.
_COMPACT_AFTER = 4096


class Transform(NamedTuple):
    """A transform's values: translation (x, y, z) and rotation quaternion (x, y, z, w)."""

    translation: Tuple[float, float, float]
    rotation: Tuple[float, float, float, float]


class Edge(NamedTuple):
    """A frame's link to its parent, as tf2 reports it at the bag's end.

    Attributes:
        parent, child: the frames (without leading '/').
        broadcaster: the callerid of the last stored transform, or ``NO_AUTHORITY``.
        static: the frame was first heard on /tf_static (tf2 then keeps one transform).
        rate: Hz, transforms in the 10 s buffer over their span (static: 10000).
        buffer_length: seconds between the buffer's oldest and newest stamps (static: 0).
        most_recent, oldest: the buffer's newest and oldest stamps, seconds (static: 0).
        count: transforms tf2 stored for the frame over the whole bag.
        first_stamp, last_stamp: the earliest and latest of their stamps (s).
        values: a static frame's last values; a moving frame's first values.
        constant: every stored transform had the first one's values (to 1e-9).
        first_change: the stamp (s) of the first transform, in bag order, whose values
            differ from the first one's; None if none does.
    """

    parent: str
    child: str
    broadcaster: str = NO_AUTHORITY
    static: bool = False
    rate: float = 0.0
    buffer_length: float = 0.0
    most_recent: float = 0.0
    oldest: float = 0.0
    count: int = 0
    first_stamp: float = 0.0
    last_stamp: float = 0.0
    values: Optional[Transform] = None
    constant: bool = True
    first_change: Optional[float] = None


class TfTree:
    """The frames of a bag's tf and how they hang together; one or several trees."""

    def __init__(self, name: str, edges: Dict[str, Edge], dropped: int = 0) -> None:
        """Take the edges, keyed by child frame; ``name`` names the bag in messages."""
        self.name = name
        self.edges = dict(edges)
        self.dropped = dropped

    @classmethod
    def from_parents(cls, name: str, parents: Dict[str, str]) -> 'TfTree':
        """Build a tree of bare edges (no rates) from child -> parent."""
        return cls(name, {child: Edge(parent, child) for child, parent in parents.items()})

    @property
    def parents(self) -> Dict[str, str]:
        """child frame -> parent frame, every edge."""
        return {child: edge.parent for child, edge in self.edges.items()}

    @property
    def roots(self) -> List[str]:
        """Frames without a parent, sorted."""
        return sorted({edge.parent for edge in self.edges.values()} - set(self.edges))

    def all_frames(self) -> List[str]:
        """Every frame, by depth below its root, then by name; frames in a cycle last."""
        names = set(self.edges) | {edge.parent for edge in self.edges.values()}
        return sorted(names, key=lambda name: (self._depth(name), name))

    def _depth(self, frame: str) -> int:
        depth = 0
        while frame in self.edges:
            frame = self.edges[frame].parent
            depth += 1
            if depth > len(self.edges):
                return len(self.edges) + 1
        return depth

    def root_of(self, frame: str) -> Optional[str]:
        """The root above ``frame``; None when a cycle is above it."""
        if self._depth(frame) > len(self.edges):
            return None
        while frame in self.edges:
            frame = self.edges[frame].parent
        return frame

    def trees(self) -> List[Tuple[str, List[str]]]:
        """Each root with the frames of its tree (root first, by depth and name)."""
        frames = self.all_frames()
        return [(root, [name for name in frames if self.root_of(name) == root])
                for root in self.roots]

    def cyclic_frames(self) -> List[str]:
        """Frames below no root: in a cycle, or hanging from one."""
        return [name for name in self.all_frames() if self.root_of(name) is None]

    def children(self, frame: str) -> List[str]:
        """The frames whose parent is ``frame``, sorted."""
        return sorted(child for child, edge in self.edges.items() if edge.parent == frame)

    def chain(self, frame: str) -> List[str]:
        """The frames from the root down to ``frame``.

        Raises:
            Lab3Error: a cycle is above ``frame``.
        """
        if self.root_of(frame) is None:
            raise Lab3Error('%s: the tf tree has a cycle through %s' % (self.name, frame))
        chain = [frame]
        while chain[-1] in self.edges:
            chain.append(self.edges[chain[-1]].parent)
        return chain[::-1]

    def leaves(self, root: str) -> List[str]:
        """The frames of ``root``'s tree without children."""
        parents = {edge.parent for edge in self.edges.values()}
        return sorted(child for child in self.edges
                      if child not in parents and self.root_of(child) == root)

    def fixed_edge(self, parent: str, child: str) -> Optional[Tuple[Transform, str]]:
        """The values and topic of a fixed edge: static, or constant on /tf; else None."""
        edge = self.edges.get(child)
        if edge is None or edge.parent != parent or edge.values is None:
            return None
        if edge.static:
            return edge.values, TF_STATIC_TOPIC
        if edge.constant:
            return edge.values, TF_TOPIC
        return None


class _FrameState:
    """What the builder keeps of one child frame while reading (tf2's cache of it)."""

    __slots__ = ('parent', 'broadcaster', 'static', 'stamps', 'start', 'count', 'first_ns',
                 'last_ns', 'values', 'constant', 'first_change_ns')

    def __init__(self, static: bool) -> None:
        self.static = static
        self.parent = ''
        self.broadcaster = NO_AUTHORITY
        self.stamps: List[int] = []  # ascending; stamps[start:] are in the buffer
        self.start = 0
        self.count = 0
        self.first_ns: Optional[int] = None
        self.last_ns: Optional[int] = None
        self.values: Optional[Transform] = None
        self.constant = True
        self.first_change_ns: Optional[int] = None


def _values(transform) -> Transform:
    translation = transform.translation
    rotation = transform.rotation
    return Transform((translation.x, translation.y, translation.z),
                     (rotation.x, rotation.y, rotation.z, rotation.w))


def _differ(first: Transform, second: Transform) -> bool:
    return max(abs(a - b) for a, b in zip(first.translation + first.rotation,
                                          second.translation + second.rotation)) > _SAME_TOLERANCE


def _valid(parent: str, child: str, values: Transform) -> bool:
    """tf2's checks before it stores a transform."""
    if not parent or not child or parent == child:
        return False
    if any(math.isnan(v) for v in values.translation + values.rotation):
        return False
    return abs(sum(v * v for v in values.rotation) - 1.0) < _QUATERNION_TOLERANCE


class TfTreeBuilder:
    """Feed transforms in bag order; get the tree tf2 would hold at the end."""

    def __init__(self, cache_seconds: float = CACHE_SECONDS) -> None:
        self._cache_ns = int(round(cache_seconds * _NS))
        self._frames: Dict[str, _FrameState] = {}
        self.dropped = 0

    def add(self, transform, authority: Optional[str], static: bool) -> bool:
        """Store a geometry_msgs/TransformStamped as tf2 would; return whether it did.

        Args:
            transform: the transform (any class with TransformStamped's fields).
            authority: the callerid of its publisher; None when the bag has none.
            static: it came on /tf_static.
        """
        parent = normalize_frame_id(transform.header.frame_id)
        child = normalize_frame_id(transform.child_frame_id)
        values = _values(transform.transform)
        if not _valid(parent, child, values):
            self.dropped += 1
            return False
        state = self._frames.get(child)
        if state is None:
            state = self._frames[child] = _FrameState(static)
        stamp = transform.header.stamp.to_nsec()
        if not state.static and not self._insert(state, stamp):
            self.dropped += 1
            return False
        state.parent = parent
        state.broadcaster = authority or NO_AUTHORITY
        state.count += 1
        if state.static:
            state.values = values
            return True
        state.first_ns = stamp if state.first_ns is None else min(state.first_ns, stamp)
        state.last_ns = stamp if state.last_ns is None else max(state.last_ns, stamp)
        if state.values is None:
            state.values = values
        elif _differ(values, state.values):
            state.constant = False
            if state.first_change_ns is None:
                state.first_change_ns = stamp
        return True

    def _insert(self, state: _FrameState, stamp: int) -> bool:
        """tf2's TimeCache::insertData: refuse an old or repeated stamp, prune to 10 s."""
        stamps = state.stamps
        if len(stamps) > state.start:
            if stamps[-1] > stamp + self._cache_ns:
                return False
            index = bisect.bisect_left(stamps, stamp, state.start)
            if index < len(stamps) and stamps[index] == stamp:
                return False
            stamps.insert(index, stamp)
        else:
            stamps.append(stamp)
        state.start = bisect.bisect_left(stamps, stamps[-1] - self._cache_ns, state.start)
        if state.start > _COMPACT_AFTER and state.start * 2 > len(stamps):
            del stamps[:state.start]
            state.start = 0
        return True

    def tree(self, name: str) -> TfTree:
        """Return the tree as it stands."""
        return TfTree(name, {child: self._edge(child, state)
                             for child, state in self._frames.items()}, self.dropped)

    @staticmethod
    def _edge(child: str, state: _FrameState) -> Edge:
        edge = Edge(state.parent, child, state.broadcaster, state.static, count=state.count,
                    values=state.values, constant=state.constant)
        if state.static:
            return edge._replace(rate=1.0 / _MIN_SPAN)
        kept = state.stamps[state.start:]
        span = (kept[-1] - kept[0]) / _NS
        change = state.first_change_ns
        return edge._replace(rate=len(kept) / max(span, _MIN_SPAN), buffer_length=span,
                             most_recent=kept[-1] / _NS, oldest=kept[0] / _NS,
                             first_stamp=state.first_ns / _NS, last_stamp=state.last_ns / _NS,
                             first_change=None if change is None else change / _NS)


def _text(value) -> str:
    return value.decode('utf-8', 'replace') if isinstance(value, bytes) else str(value)


def tf_topics(bag_name: str, topics: dict) -> List[str]:
    """Return the bag's /tf and /tf_static topics (as the bag spells them).

    Args:
        bag_name: for the error message.
        topics: ``bag.get_type_and_topic_info().topics``.

    Raises:
        Lab3Error: neither is there, or one carries another message type.
    """
    found = sorted(name for name in topics if canonical_topic(name) in TF_TOPICS)
    if not found:
        raise Lab3Error('%s has no /tf or /tf_static' % bag_name)
    for name in found:
        if topics[name].msg_type not in TF_TYPES:
            raise Lab3Error('%s: %s carries %s, not %s' % (bag_name, name, topics[name].msg_type,
                                                           ' or '.join(TF_TYPES)))
    return found


def read_tf_tree(bag, bag_name: str) -> TfTree:
    """Read the tf tree of an open ``rosbag.Bag`` (its /tf and /tf_static, in bag order).

    Raises:
        Lab3Error: no /tf or /tf_static, a damaged message, or no transform tf2 would keep.
    """
    topics = tf_topics(bag_name, bag.get_type_and_topic_info().topics)
    builder = TfTreeBuilder()
    try:
        messages = bag.read_messages(topics=topics, return_connection_header=True)
        for topic, message, _, header in messages:
            static = canonical_topic(topic) == TF_STATIC_TOPIC
            callerid = header.get('callerid') if header else None
            authority = _text(callerid) if callerid else None
            for transform in message.transforms:
                builder.add(transform, authority, static)
    except (genpy.DeserializationError, struct.error, ValueError, TypeError) as err:
        raise Lab3Error('%s: cannot decode a tf message: %s' % (bag_name, err)) from err
    tree = builder.tree(bag_name)
    if not tree.edges:
        raise Lab3Error('%s: no transform on %s that tf2 would keep (%d dropped)'
                        % (bag_name, ' or '.join(topics), tree.dropped))
    return tree
