"""CARMEN laser logs with corrected poses, read and turned into a bag like the FER bag's.

A CARMEN ``FLASER`` line is
``FLASER n r1 ... rn x y theta odom_x odom_y odom_theta timestamp host logger_timestamp``.
In a *corrected* log ``x y theta`` is the laser's pose in the world, found by SLAM.

The bag has the structure of fer-bc-ground-floor.bag, so the same nodes and commands map it:
- ``/tf``: ``map -> base_link`` at each scan's time, the corrected pose. CARMEN gives the
  laser's pose, not the robot's, so ``base_link`` *is* that pose;
- ``/tf_static``: ``base_link -> laser``, the identity (the two frames coincide), latched;
- ``/scan_front``: LaserScan in frame ``laser`` with the log's beam geometry (180 beams are
  1 degree apart from -90 degrees), ``range_max`` the log's max-range reading, and every
  max-range reading (no return) written as exactly 0.0.
Log times that are not UNIX times (before 1973) are shifted by 10^9 s (to 2001-09-09), so
that no stamp is zero or near it (tf treats time 0 as "latest").
"""
from __future__ import annotations

import gzip
import math
from typing import Iterator, NamedTuple, Optional

import genpy
import numpy as np

from lab3_0036465831.standins.fer import mission
from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.ros_io import bagwrite
from lab3_0036465831.ros_io.frames import canonical_topic
from lab3_0036465831.ros_io.msgs import connection_header, laser_scan, planar_transform

CALLERIDS = {
    mission.TF_TOPIC: '/carmen_log_player',
    mission.TF_STATIC_TOPIC: '/carmen_log_player',
    mission.SCAN_TOPIC: '/carmen_log_player',
}
EPOCH_THRESHOLD = 1.0e8
EPOCH_SHIFT = 1.0e9
# A max-range reading is the largest value in the log when it occurs this often at least.
MAX_RANGE_MIN_SHARE = 1e-4


class LaserLog(NamedTuple):
    """The FLASER scans of a log, in time order.

    Attributes:
        times: (N,) log timestamps, seconds, increasing.
        poses: (N, 3) corrected laser poses ``x, y, theta`` (metres, radians).
        ranges: (N, n) float64 readings, metres.
        reordered: how many scans were older than the scan before them in the file (the
            scans are sorted here).
        dropped: how many scans repeated an earlier timestamp (left out).
    """

    times: np.ndarray
    poses: np.ndarray
    ranges: np.ndarray
    reordered: int
    dropped: int


def _open_text(path: str):
    """Open a log as text, gzip-compressed or plain (told apart by the gzip magic)."""
    try:
        with open(path, 'rb') as stream:
            magic = stream.read(2)
        if magic == b'\x1f\x8b':
            return gzip.open(path, 'rt', encoding='ascii', errors='replace')
        return open(path, 'r', encoding='ascii', errors='replace')
    except IsADirectoryError as err:
        raise Lab3Error('%s is a directory, not a CARMEN log' % path) from err
    except OSError as err:
        raise Lab3Error('cannot read %s: %s' % (path, err.strerror)) from err


def _flaser_lines(path: str) -> Iterator[tuple]:
    """Yield ``(line number, fields)`` of every FLASER line."""
    stream = _open_text(path)
    try:
        with stream:
            for number, line in enumerate(stream, start=1):
                if line.startswith('FLASER'):
                    yield number, line.split()
    except (OSError, EOFError) as err:
        raise Lab3Error('cannot read %s: %s' % (path, err)) from err


def read_log(path: str) -> LaserLog:
    """Read the FLASER scans of a CARMEN log (gzip or plain).

    Raises:
        Lab3Error: unreadable file, no FLASER line, a malformed line (with its number), or
            scans with differing beam counts.
    """
    times, poses, ranges = [], [], []
    beam_count = None
    for number, fields in _flaser_lines(path):
        try:
            count = int(fields[1])
            if count <= 0:
                raise ValueError('beam count %d' % count)
            values = [float(value) for value in fields[2:2 + count + 7]]
            if len(values) < count + 7:
                raise ValueError('%d numbers after the beam count, %d expected'
                                 % (len(values), count + 7))
        except (IndexError, ValueError) as err:
            raise Lab3Error('%s line %d: malformed FLASER line (%s)' % (path, number, err)) \
                from err
        if beam_count is None:
            beam_count = count
        elif count != beam_count:
            raise Lab3Error('%s line %d: FLASER line has %d beams, earlier ones %d'
                            % (path, number, count, beam_count))
        ranges.append(values[:count])
        poses.append(values[count:count + 3])
        times.append(values[count + 6])
    if not times:
        raise Lab3Error('%s has no FLASER lines: not a CARMEN laser log' % path)
    times = np.array(times)
    reordered = int(np.count_nonzero(np.diff(times) < 0.0))
    order = np.argsort(times, kind='stable')
    times = times[order]
    keep = np.concatenate([[True], np.diff(times) > 0.0])
    return LaserLog(times[keep], np.array(poses)[order][keep], np.array(ranges)[order][keep],
                    reordered, int(np.count_nonzero(~keep)))


def detect_max_range(ranges: np.ndarray) -> Optional[float]:
    """Return the log's max-range (no return) reading, or None when the log has none.

    That is the largest reading, provided it occurs often (a sensor reports its maximum for
    every beam that sees nothing; a real echo at exactly the largest distance is rare).
    """
    largest = float(ranges.max())
    if np.count_nonzero(ranges == largest) >= max(2, MAX_RANGE_MIN_SHARE * ranges.size):
        return largest
    return None


def default_angle_increment(beam_count: int) -> float:
    """Return the beam spacing of a 180 degree CARMEN scan of ``beam_count`` beams, radians.

    180 beams are 1 degree apart (as the Intel and ACES logs are read), 181 likewise (the
    last beam at +90 degrees), 360 or 361 beams half a degree.
    """
    intervals = beam_count if beam_count % 2 == 0 else beam_count - 1
    return math.pi / max(intervals, 1)


def to_bag_time(times: np.ndarray) -> np.ndarray:
    """Return ROS times (seconds) for log times: shifted by 10^9 s unless already UNIX."""
    if times.size and times.min() < EPOCH_THRESHOLD:
        return times + EPOCH_SHIFT
    return times.copy()


def write_bag(bag, log: LaserLog, max_range: Optional[float] = None,
              angle_min: float = -math.pi / 2.0, angle_increment: Optional[float] = None,
              topic: str = mission.SCAN_TOPIC) -> dict:
    """Write the log into an open ``rosbag.Bag`` with the FER bag's structure.

    Args:
        bag: the bag, open for writing.
        log: the scans.
        max_range: the no-return reading; readings at or above it become 0.0. None detects
            it (:func:`detect_max_range`); without one, range_max is just above the largest
            reading.
        angle_min: angle of the first beam, radians.
        angle_increment: beam spacing, radians; None for :func:`default_angle_increment`.
        topic: the LaserScan topic (a leading '/' is added when missing).

    Returns:
        A summary: scans, messages, max_range, no_return (readings written as 0.0), start
        and end (bag times).
    """
    from sensor_msgs.msg import LaserScan
    from tf2_msgs.msg import TFMessage

    # As a recorder names it: a topic given as 'base_scan' is played as /base_scan.
    topic = canonical_topic(topic)
    if topic in (mission.TF_TOPIC, mission.TF_STATIC_TOPIC, '/'):
        raise Lab3Error('%s cannot be the LaserScan topic' % topic)
    beam_count = log.ranges.shape[1]
    if angle_increment is None:
        angle_increment = default_angle_increment(beam_count)
    if max_range is None:
        max_range = detect_max_range(log.ranges)
    if max_range is None:
        range_max = float(np.nextafter(np.float32(log.ranges.max()), np.float32(np.inf)))
        no_return = log.ranges <= 0.0
    else:
        range_max = float(max_range)
        no_return = (log.ranges >= max_range) | (log.ranges <= 0.0)
    ranges = np.where(no_return, 0.0, log.ranges).astype(np.float32)
    headers = {
        mission.TF_STATIC_TOPIC: connection_header(
            mission.TF_STATIC_TOPIC, TFMessage, CALLERIDS[mission.TF_STATIC_TOPIC], True),
        mission.TF_TOPIC: connection_header(
            mission.TF_TOPIC, TFMessage, CALLERIDS[mission.TF_TOPIC]),
        topic: connection_header(topic, LaserScan, CALLERIDS[mission.SCAN_TOPIC]),
    }
    times = to_bag_time(log.times)
    scan_period = float(np.median(np.diff(times))) if times.size > 1 else 0.0
    start = genpy.Time.from_sec(float(times[0]))
    static = TFMessage([planar_transform(start, mission.BASE_FRAME, mission.LASER_FRAME,
                                         0.0, 0.0, 0.0, 0.0)])
    bag.write(mission.TF_STATIC_TOPIC, static, start,
              connection_header=headers[mission.TF_STATIC_TOPIC])
    for index, seconds in enumerate(times):
        stamp = genpy.Time.from_sec(float(seconds))
        x, y, theta = log.poses[index]
        pose = planar_transform(stamp, mission.FIXED_FRAME, mission.BASE_FRAME,
                                float(x), float(y), 0.0, float(theta))
        bag.write(mission.TF_TOPIC, TFMessage([pose]), stamp,
                  connection_header=headers[mission.TF_TOPIC])
        scan = laser_scan(stamp, mission.LASER_FRAME, ranges[index], angle_min,
                          angle_increment, 0.0, range_max, scan_time=scan_period, seq=index)
        bag.write(topic, scan, stamp, connection_header=headers[topic])
    return {'scans': int(times.size), 'messages': 1 + 2 * int(times.size),
            'max_range': max_range, 'no_return': int(np.count_nonzero(no_return)),
            'start': float(times[0]), 'end': float(times[-1])}


def convert(log_path: str, bag_path: str, max_range: Optional[float] = None,
            angle_min_deg: float = -90.0, angle_increment_deg: Optional[float] = None,
            topic: str = mission.SCAN_TOPIC) -> dict:
    """Read a log and write its bag (atomically): the command line of carmen_to_bag.py.

    Angles are in degrees here, as the command line takes them. Returns :func:`write_bag`'s
    summary plus the log's: reordered, dropped, beams.
    """
    log = read_log(log_path)
    increment = None if angle_increment_deg is None else math.radians(angle_increment_deg)
    with bagwrite.atomic_bag_writer(bag_path) as bag:
        summary = write_bag(bag, log, max_range=max_range,
                            angle_min=math.radians(angle_min_deg),
                            angle_increment=increment, topic=topic)
    summary.update(reordered=log.reordered, dropped=log.dropped,
                   beams=int(log.ranges.shape[1]))
    return summary
