"""An occupancy grid straight from a bag: its tf into a tf2 buffer, each scan at its stamp.

No master and no replay. The bag is read twice with rosbag, through
:mod:`~lab3_0036465831.ros_io.bagio` (a bad bag is one error): first every transform on /tf
and /tf_static (tf2_msgs/TFMessage or tf1's tf/tfMessage, frame ids with or without a
leading '/') into a tf2 BufferCore whose cache spans the whole bag, then each scan, placed
at its own stamp with tf2's lookup, into a :class:`~lab3_0036465831.core.occupancy_grid.
OccupancyGridMap`. A scan tf cannot place (before the first or after the last transform of
its chain, a frame not in the tree) is skipped and counted by reason. The scans are read
serialized (``read_messages(raw=True)``) and their ranges taken with numpy straight from
the bytes, which costs a fraction of genpy's deserializing.
"""
from __future__ import annotations

import collections
import math
import struct
from typing import Callable, Dict, Iterator, List, NamedTuple, Optional

import genpy
import numpy as np
import tf2_py
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage

from lab3_0036465831.core.occupancy_grid import (DEFAULT_CLEAR_RANGE, GridInfo,
                                                 OccupancyGridMap, classify,
                                                 crop_to_known)
from lab3_0036465831.core.planar import pose_from_transform
from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io import bagio
from lab3_0036465831.ros_io.scan_topics import choose_scan_topic
from lab3_0036465831.ros_io.frames import (TF_STATIC_TOPIC, TF_TOPIC, canonical_topic,
                                           normalize_frame_id)

_IDENTITY = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
# tf2 keeps transforms this long (s): longer than any bag, so nothing is dropped as old.
_CACHE_SECONDS = 10 ** 9
_AUTHORITY = 'bag'
# Share of the progress bar the tf pass takes.
_TF_SHARE = 0.25
_FRAME_ID = struct.Struct('<3I')   # header: seq, stamp secs, stamp nsecs; then frame_id


class BagMap(NamedTuple):
    """What :func:`map_from_bag` made and how.

    Attributes:
        values: (rows, cols) int8 occupancy values (0..100, -1 unknown), row 0 lowest y.
        info: where the grid lies.
        trajectory: (N, 2) the laser's positions at the scans used, in the fixed frame.
        scan_topic: the scans' topic.
        laser_frame: the first scan's frame id (without a leading '/').
        fixed_frame: the frame the map is in.
        scans_read: scans on the topic.
        scans_used: scans in the map.
        skipped: reason -> number of scans left out (``--every-n`` aside).
        not_selected: scans passed over by ``every_n``.
        occupied, free, unknown: cell counts by map_saver's thresholds.
    """

    values: np.ndarray
    info: GridInfo
    trajectory: np.ndarray
    scan_topic: str
    laser_frame: str
    fixed_frame: str
    scans_read: int
    scans_used: int
    skipped: Dict[str, int]
    not_selected: int
    occupied: int
    free: int
    unknown: int


class BagTf:
    """The bag's transforms in a tf2 buffer, and the tree they form.

    Attributes:
        buffer: the tf2 BufferCore.
        parents: child frame -> parent frame (the last one seen).
        loaded: transforms stored.
        dropped: transforms tf2 would reject (not finite, no or equal frame ids, a zero
            quaternion) or repeating an earlier stamp of the same frame; tf2 would print
            a warning for each, so they are left out here.
    """

    def __init__(self) -> None:
        """Create an empty buffer."""
        self.buffer = tf2_py.BufferCore(genpy.Duration(_CACHE_SECONDS))
        self.parents: Dict[str, str] = {}
        self.loaded = 0
        self.dropped = 0
        self._stamps: Dict[str, set] = collections.defaultdict(set)

    def add(self, transform, static: bool) -> None:
        """Store one geometry_msgs/TransformStamped."""
        parent = normalize_frame_id(transform.header.frame_id)
        child = normalize_frame_id(transform.child_frame_id)
        translation, rotation = transform.transform.translation, transform.transform.rotation
        qx, qy, qz, qw = rotation.x, rotation.y, rotation.z, rotation.w
        norm = qx * qx + qy * qy + qz * qz + qw * qw
        # A sum is finite only when every term is (NaN and inf carry through it);
        # |q| within 1 % of 1 (tf2's own limit) is |q|^2 within about 2 %.
        if (not parent or not child or parent == child
                or not math.isfinite(translation.x + translation.y + translation.z + norm)
                or abs(norm - 1.0) > 0.0201):
            self.dropped += 1
            return
        if not static:
            stamp = transform.header.stamp
            key = (stamp.secs, stamp.nsecs)
            stamps = self._stamps[child]
            if key in stamps:
                self.dropped += 1
                return
            stamps.add(key)
        transform.header.frame_id = parent
        transform.child_frame_id = child
        if static:
            self.buffer.set_transform_static(transform, _AUTHORITY)
        else:
            self.buffer.set_transform(transform, _AUTHORITY)
        self.parents[child] = parent
        self.loaded += 1

    def frames(self) -> List[str]:
        """Return every frame of the tree, sorted."""
        return sorted(set(self.parents) | set(self.parents.values()))

    def root_of(self, frame: str) -> str:
        """Return the root of the tree ``frame`` is in (the frame itself if it has no parent).

        Raises:
            Lab3Error: the parents above ``frame`` loop: there is no root (and tf2 refuses
                lookups through the loop).
        """
        start, seen = frame, [frame]
        while frame in self.parents:
            frame = self.parents[frame]
            if frame in seen:
                raise Lab3Error('the tf above the scans\' frame %s has a cycle (%s); give '
                                '--fixed-frame' % (start, ', '.join(sorted(seen))))
            seen.append(frame)
        return frame

    def pose(self, fixed_frame: str, frame: str, stamp) -> tuple:
        """Return the pose of ``frame`` in ``fixed_frame`` at ``stamp`` (tf2 exceptions pass)."""
        if frame == fixed_frame:
            return _IDENTITY
        transform = self.buffer.lookup_transform_core(fixed_frame, frame, stamp)
        return pose_from_transform(transform.transform)


class _Scan(NamedTuple):
    """What the map needs of a sensor_msgs/LaserScan, read straight from its bytes."""

    stamp: genpy.Time
    frame_id: str
    angle_min: float
    angle_increment: float
    range_min: float
    range_max: float
    ranges: np.ndarray


_U32 = struct.Struct('<I')
_SCAN_FIELDS = struct.Struct('<7f')   # angle_min, angle_max, increment, time_increment,
#                                       scan_time, range_min, range_max


def _decode_scan(data: bytes) -> Optional[_Scan]:
    """Return a LaserScan's fields from its serialized bytes (None when they are damaged).

    The layout is sensor_msgs/LaserScan's (md5 checked by the caller): a std_msgs/Header,
    seven float32, then the float32 arrays ranges and intensities.
    """
    try:
        _, secs, nsecs = _FRAME_ID.unpack_from(data, 0)
        (length,) = _U32.unpack_from(data, _FRAME_ID.size)
        position = _FRAME_ID.size + 4 + length
        frame_id = data[_FRAME_ID.size + 4:position].decode('utf-8')
        fields = _SCAN_FIELDS.unpack_from(data, position)
        position += _SCAN_FIELDS.size
        (count,) = _U32.unpack_from(data, position)
        ranges = np.frombuffer(data, dtype='<f4', count=count, offset=position + 4)
        return _Scan(genpy.Time(secs, nsecs), frame_id, fields[0], fields[2], fields[5],
                     fields[6], ranges)
    except (struct.error, ValueError, UnicodeDecodeError):
        return None


def _raw_messages(bag, topics: List[str], message_class, bag_name: str,
                  progress: Optional[Callable[[float], None]] = None) -> Iterator[tuple]:
    """Yield (topic, serialized bytes) of the messages on ``topics``, in rosbag's order.

    Each message's type is checked against ``message_class`` (its md5sum, which the raw
    tuple carries), so that bytes are decoded only by the layout they have.

    Raises:
        Lab3Error: a message of another definition.
    """
    if not topics:
        return
    start = bag.get_start_time()
    span = max(bag.get_end_time() - start, 1e-9)
    md5sum = message_class._md5sum
    for topic, raw, t in bag.read_messages(topics=topics, raw=True):
        datatype, data, message_md5 = raw[0], raw[1], raw[2]
        if message_md5 != md5sum:
            raise Lab3Error('%s: %s on %s has an unknown definition (md5 %s)'
                            % (bag_name, datatype, topic, message_md5))
        if progress is not None:
            progress(min(1.0, max(0.0, (t.to_sec() - start) / span)))
        yield topic, data


def _decode(message_class, data: bytes):
    message = message_class()
    try:
        message.deserialize(data)
    except (genpy.DeserializationError, struct.error, ValueError, TypeError, IndexError):
        return None
    return message


def load_tf(bag, bag_name: str, progress: Optional[Callable[[float], None]] = None) -> BagTf:
    """Read every transform of an open ``rosbag.Bag`` into a :class:`BagTf`."""
    tf = BagTf()
    # Every spelling of /tf and /tf_static: tf1-era bags may record 'tf'.
    topics = bagio.topic_names(bag, TF_TOPIC) + bagio.topic_names(bag, TF_STATIC_TOPIC)
    for topic, data in _raw_messages(bag, topics, TFMessage, bag_name, progress):
        # Deserialized into tf2_msgs' own class (rosbag's would be one made from the bag's
        # definition, which tf2 warns about).
        message = _decode(TFMessage, data)
        if message is None:
            tf.dropped += 1
            continue
        static = canonical_topic(topic) == TF_STATIC_TOPIC
        for transform in message.transforms:
            tf.add(transform, static)
    if progress is not None:
        progress(1.0)
    return tf


def _first_frame(bag, topic: str, bag_name: str) -> Optional[str]:
    """Return the frame id of the first decodable scan (reads only as far as that)."""
    for _, data in _raw_messages(bag, [topic], LaserScan, bag_name):
        scan = _decode_scan(data)
        if scan is not None:
            return normalize_frame_id(scan.frame_id)
    return None


def _skip_reason(err: tf2_py.TransformException, frame: str, fixed_frame: str) -> str:
    if isinstance(err, tf2_py.ExtrapolationException):
        text = str(err)
        if 'future' in text:
            return 'after the last tf'
        if 'past' in text:
            return 'before the first tf'
        return 'no tf at its stamp'
    if isinstance(err, tf2_py.ConnectivityException):
        return 'frame %s not connected to %s' % (frame, fixed_frame)
    if isinstance(err, tf2_py.LookupException):
        return 'frame %s not in the tf' % frame
    return 'tf error: %s' % str(err).strip().splitlines()[0]


def map_from_bag(bag_path: str, scan_topic: Optional[str] = None,
                 fixed_frame: Optional[str] = None, resolution: float = 0.05,
                 every_n: int = 1, clear_range: float = DEFAULT_CLEAR_RANGE,
                 progress: Optional[Callable[[float], None]] = None) -> BagMap:
    """Build the occupancy grid of a bag's scans, each placed by the bag's tf at its stamp.

    Args:
        bag_path: the bag.
        scan_topic: the LaserScan topic; None for the bag's only one.
        fixed_frame: the map's frame; None for the root of the laser's tf tree.
        resolution: cell size (m).
        every_n: use the 1st, (n+1)-th, ... scan only.
        clear_range: how far a beam without a return clears (m).
        progress: called with the fraction done.

    Raises:
        Lab3Error: bad input (the bag, the topic, the frames), or no scan could be placed.
    """
    if not (resolution > 0.0 and math.isfinite(resolution)):
        raise Lab3Error('the resolution must be a positive number of metres, not %r'
                        % (resolution,))
    if every_n < 1:
        raise Lab3Error('--every-n must be at least 1, not %d' % every_n)

    def tf_progress(fraction: float) -> None:
        if progress is not None:
            progress(_TF_SHARE * fraction)

    def scan_progress(fraction: float) -> None:
        if progress is not None:
            progress(_TF_SHARE + (1.0 - _TF_SHARE) * fraction)

    with bagio.open_bag(bag_path) as bag:
        topic = choose_scan_topic(bag, bag_path, scan_topic)
        if bag.get_message_count(topic) == 0:
            raise Lab3Error('%s has no messages on %s' % (bag_path, topic))
        laser_frame = _first_frame(bag, topic, bag_path)
        if laser_frame is None:
            raise Lab3Error('%s: no scan on %s can be decoded' % (bag_path, topic))
        tf = load_tf(bag, bag_path, tf_progress)
        fixed = _fixed_frame(tf, bag_path, laser_frame, fixed_frame)
        grid = OccupancyGridMap(resolution, clear_range)
        skipped: Dict[str, int] = collections.Counter()
        trajectory: List[tuple] = []
        scans_read = not_selected = 0
        for _, data in _raw_messages(bag, [topic], LaserScan, bag_path, scan_progress):
            scans_read += 1
            if (scans_read - 1) % every_n:
                not_selected += 1
                continue
            scan = _decode_scan(data)
            if scan is None:
                skipped['not decodable'] += 1
                continue
            frame = normalize_frame_id(scan.frame_id)
            try:
                pose = tf.pose(fixed, frame, scan.stamp)
            except tf2_py.TransformException as err:
                skipped[_skip_reason(err, frame, fixed)] += 1
                continue
            if not grid.add_scan(scan.ranges, scan.angle_min, scan.angle_increment,
                                 scan.range_min, scan.range_max, pose):
                skipped['no usable beams or geometry'] += 1
                continue
            trajectory.append(pose[:2])
        scan_progress(1.0)
    values, info = crop_to_known(grid.occupancy(), grid.info())
    if grid.rejected:
        skipped['beyond the largest map'] += grid.rejected
    if grid.scans == 0:
        reasons = ', '.join('%d %s' % (count, reason) for reason, count in
                            sorted(skipped.items(), key=lambda item: -item[1]))
        raise Lab3Error('no scan on %s could be placed in frame %s (%s)'
                        % (topic, fixed, reasons or 'none selected'))
    occupied, free = classify(values)
    return BagMap(values, info, np.array(trajectory, dtype=np.float64).reshape(-1, 2),
                  topic, laser_frame, fixed, scans_read, grid.scans, dict(skipped),
                  not_selected, int(occupied.sum()), int(free.sum()),
                  int(values.size - occupied.sum() - free.sum()))


def _fixed_frame(tf: BagTf, bag_name: str, laser_frame: str,
                 requested: Optional[str]) -> str:
    """Return the fixed frame: the one requested (checked), else the laser tree's root."""
    frames = tf.frames()
    if requested is not None:
        fixed = normalize_frame_id(requested)
        if fixed != laser_frame and fixed not in frames:
            raise Lab3Error('frame %s is not in the tf of %s; its frames: %s'
                            % (fixed, bag_name, ', '.join(frames) or 'none'))
        return fixed
    if not frames:
        raise Lab3Error('%s has no tf (%s, %s): the scans cannot be placed (give '
                        '--fixed-frame %s to map a laser that never moved)'
                        % (bag_name, TF_TOPIC, TF_STATIC_TOPIC, laser_frame))
    if laser_frame not in frames:
        raise Lab3Error('the scans\' frame %s is not in the tf of %s; its frames: %s'
                        % (laser_frame, bag_name, ', '.join(frames)))
    return tf.root_of(laser_frame)
