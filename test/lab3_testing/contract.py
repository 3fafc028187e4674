"""The assignment's printed lines and rules, checked against what a node did.

The references here follow what the node reported, never a quiet machine: a scan whose
transform did not come within the 0.2 s (sim time) lookup timeout gives one
'Tf exception: ...' line and no marker, and the every-n schedule still counts it.
"""
import re

import numpy as np
import rospy
import tf2_geometry_msgs
import tf2_ros
from geometry_msgs.msg import PointStamped

from lab3_testing.references import laser_pose, reference_fixed_points, reference_projection

LASER_STARTUP = ['Starting the LaserScan to points node.', 'fixed_frame_id: %s',
                 'accumulate_points: %s', 'accumulate_every_n: %d']
TRAJECTORY_STARTUP = ['Starting the trajectory visualization node.',
                      'fixed_frame_id: %s', 'robot_frame_id: %s']
LASER_RESTART = 'Timestamp has jumped backwards. Clearing the buffer.'
TRAJECTORY_RESTART = 'Timestamp has jumped backwards. Clearing the trajectory marker.'
TF_EXCEPTION = 'Tf exception: '
TIMER_PERIOD = 1.0 / 30.0  # Task 2 g): the trajectory node's timer, in sim time

# tf2 names the stamp it was asked for: 'Requested time 1489148120.007155657 but ...'.
_REQUESTED = re.compile(r'[Rr]equested time (\d+)\.(\d{1,9})')


def laser_startup_lines(fixed_frame_id='map', accumulate_points=False, accumulate_every_n=50):
    """Return the four lines the Task 4 node must print first."""
    return [LASER_STARTUP[0], LASER_STARTUP[1] % fixed_frame_id,
            LASER_STARTUP[2] % accumulate_points, LASER_STARTUP[3] % accumulate_every_n]


def trajectory_startup_lines(fixed_frame_id='map', robot_frame_id='base_link'):
    """Return the three lines the Task 2 node must print first."""
    return [TRAJECTORY_STARTUP[0], TRAJECTORY_STARTUP[1] % fixed_frame_id,
            TRAJECTORY_STARTUP[2] % robot_frame_id]


def tf_exception_lines(lines):
    """Return the 'Tf exception: ...' lines of a node's stdout."""
    return [line for line in lines if line.startswith(TF_EXCEPTION)]


def requested_stamp(line):
    """Return the stamp a 'Tf exception:' line says was asked for (None if it names none)."""
    match = _REQUESTED.search(line)
    if match is None:
        return None
    return rospy.Time(int(match.group(1)), int(match.group(2).ljust(9, '0')))


def stamp_in(stamp, stamps):
    """Return whether ``stamp`` is one of ``stamps``, within a microsecond (tf2 prints the
    stamps of its exceptions from a double)."""
    return any(abs((stamp - other).to_sec()) <= 1e-6 for other in stamps)


def failed_stamps(lines, scans=None):
    """Return the stamps of the scans whose lookups failed, from the node's stdout.

    tf2 names the requested time in most of its exceptions, but not in "frame does not
    exist": a lookup made before the frame was ever in the node's buffer (the first scans of
    a bag can come before its first tf on a busy machine). A frame once in the buffer stays
    until a restart clears it, and the node takes its scans in order, so such lines come
    first in a run (the output from the start or from a restart line on) and are the run's
    first scans: with ``scans`` (the bag's LaserScan messages, in order) they are counted
    as those.

    Raises:
        AssertionError for a 'Tf exception:' line that names no requested time where the
        rule above cannot say which scan it was (no ``scans``, or after a named failure).
    """
    stamps = []
    unnamed, named_in_run = 0, False
    for line in lines:
        if line == LASER_RESTART:
            stamps.extend(scan.header.stamp for scan in (scans or [])[:unnamed])
            unnamed, named_in_run = 0, False
            continue
        if not line.startswith(TF_EXCEPTION):
            continue
        stamp = requested_stamp(line)
        if stamp is not None:
            stamps.append(stamp)
            named_in_run = True
        elif scans is None or named_in_run:
            raise AssertionError('a Tf exception naming no scan stamp: %r' % line)
        else:
            unnamed += 1
    stamps.extend(scan.header.stamp for scan in (scans or [])[:unnamed])
    return stamps


def output_problems(lines, startup, allowed=(LASER_RESTART, TRAJECTORY_RESTART)):
    """Return messages naming each stdout line that breaks the printed-output contract:
    the startup lines first, then only restart lines and 'Tf exception:' lines."""
    problems = []
    if lines[:len(startup)] != startup:
        problems.append('startup lines %r, expected %r' % (lines[:len(startup)], startup))
    for line in lines[len(startup):]:
        if line not in allowed and not line.startswith(TF_EXCEPTION):
            problems.append('unexpected stdout line %r' % line)
    return problems


def accumulation_schedule(count, every_n, first=0):
    """Return the indices of the scans the node processes: first, first + n, ... (Task 4 g))."""
    return list(range(first, count, every_n))


def map_positions(received, expected):
    """Return where each received map's stamp is in ``expected`` (the stamps of every map
    the node published, in order).

    Each map replaces the one before, and a node publishing megabyte maps keeps a short
    queue per subscriber: a subscriber that falls behind misses some of them. What it gets
    must still be published maps in order, ending with the last.

    Raises:
        AssertionError naming the first received stamp that breaks this.
    """
    positions, start = [], 0
    for stamp in received:
        later = [i for i in range(start, len(expected)) if expected[i] == stamp]
        if not later:
            raise AssertionError('map stamped %.6f is not a later published map (expected '
                                 'one of %s)' % (stamp.to_sec(),
                                                 [s.to_sec() for s in expected[start:]]))
        positions.append(later[0])
        start = later[0] + 1
    if not positions or positions[-1] != len(expected) - 1:
        raise AssertionError('the last map (stamped %s) did not come' % (
            expected[-1].to_sec() if expected else None))
    return positions


def split_at_restarts(messages, field='points'):
    """Split Marker (or Path: field 'poses') messages into runs at each restart.

    A run starts where the trajectory or the map got shorter than in the message before.
    """
    runs = []
    for message in messages:
        if not runs or len(getattr(message, field)) < len(getattr(runs[-1][-1], field)):
            runs.append([])
        runs[-1].append(message)
    return runs


def timer_tick_bounds(seconds, period=TIMER_PERIOD):
    """Return (least, most) points a sim-time timer makes in ``seconds`` of motion.

    At most one point per tick (rospy's timer catches up on a late tick but never adds
    one), so ``seconds / period`` plus the ticks at both ends; at least every other tick:
    a tick is lost only when the timer is two periods late, which one stall can do but a
    timer that keeps its rate does not do for half its ticks.
    """
    ticks = seconds / period
    return 0.5 * ticks, ticks + 3


class ScanReferences:
    """The tf2 reference of each scan of a bag, computed when first asked for, then kept."""

    def __init__(self, buffer, fixed_frame, scans):
        """Refer scans to ``fixed_frame`` with the tf2 ``buffer``."""
        self.buffer, self.fixed_frame, self.scans = buffer, fixed_frame, scans
        self._poses, self._points = {}, {}
        self._index_of = {scan.header.stamp: index for index, scan in enumerate(scans)}
        self._seconds = None

    def pose(self, index):
        """Return the laser's pose (x, y, z, qx, qy, qz, qw) at scan ``index``, None where
        tf2 cannot place the scan."""
        if index not in self._poses:
            try:
                self._poses[index] = laser_pose(self.buffer, self.fixed_frame,
                                                self.scans[index])[0]
            except tf2_ros.TransformException:
                self._poses[index] = None
        return self._poses[index]

    def points(self, index):
        """Return the (N, 2) fixed-frame points of scan ``index``."""
        if index not in self._points:
            self._points[index], self._poses[index] = reference_fixed_points(
                self.buffer, self.fixed_frame, self.scans[index])
        return self._points[index]

    def first_point(self, index):
        """Return the first fixed-frame point of scan ``index`` (None if it has none)."""
        if index in self._points:
            points = self._points[index]
            return points[0] if len(points) else None
        beams = reference_projection(self.scans[index])
        if not len(beams):
            return None
        transform = laser_pose(self.buffer, self.fixed_frame, self.scans[index])[1]
        point = PointStamped()
        point.point.x, point.point.y = beams[0]
        result = tf2_geometry_msgs.do_transform_point(point, transform).point
        return np.array([result.x, result.y])

    def index(self, stamp):
        """Return the index of the scan stamped ``stamp``, within a microsecond: tf2 prints
        the stamps of its exceptions from a double, exact to about 0.1 us."""
        if stamp in self._index_of:
            return self._index_of[stamp]
        seconds = stamp.to_sec()
        if self._seconds is None:
            self._seconds = np.array([scan.header.stamp.to_sec() for scan in self.scans])
        nearest = int(np.argmin(np.abs(self._seconds - seconds)))
        if abs(self._seconds[nearest] - seconds) > 1e-6:
            raise AssertionError('no scan of the bag is stamped %.9f' % seconds)
        return nearest


class ScheduledScans:
    """The scans an accumulating node processes (Task 4 g)), and the tf2 reference of each.

    The node counts every scan it receives and processes the 1st, (n+1)-th, ... of them; a
    scheduled scan whose lookup fails adds nothing and leaves the previous pose as it was;
    one whose pose equals the previously processed scan's is skipped; every other adds its
    points. The references are computed once, so that what the node did can be checked
    against them as often as needed.
    """

    def __init__(self, buffer, fixed_frame, scans, indices):
        """Compute the fixed-frame points and the laser pose of each scheduled scan."""
        self.references = ScanReferences(buffer, fixed_frame, scans)
        self.scans = scans
        self.indices = list(indices)
        self.stamps = [scans[index].header.stamp for index in self.indices]
        self.points = {index: self.references.points(index) for index in self.indices}
        self.poses = {index: self.references.pose(index) for index in self.indices}

    def expected(self, failed=()):
        """Return [(index, points)] of the scans processed when those stamped ``failed``
        failed their lookups."""
        failed = {self.references.index(stamp) for stamp in failed}
        processed, previous = [], None
        for index in self.indices:
            if index in failed or self.poses[index] == previous:
                continue
            previous = self.poses[index]
            processed.append((index, self.points[index]))
        return processed

    def skipped(self, failed=()):
        """Return the indices of the scheduled scans skipped for an unchanged pose."""
        processed = {index for index, _ in self.expected(failed)}
        failed = {self.references.index(stamp) for stamp in failed}
        return [index for index in self.indices if index not in processed and index not in failed]

    def account(self, marker_stamps, tf_lines):
        """Check what the node did with each scheduled scan; return the processed scans.

        Each scheduled scan must be processed (a marker with its stamp, its pose unlike
        the previously processed scan's), skipped (its pose equal to that one's) or failed
        (no marker): the failed scans must be as many as the node's 'Tf exception:' lines,
        and a line naming a stamp must name a failed scan. This needs every marker the
        node published (not only the last), but no stamp in the exception lines.

        Returns:
            ([(index, points)] of the processed scans in order, [index] of the failed).

        Raises:
            AssertionError naming the first scan that breaks the rule.
        """
        published = set(marker_stamps)
        known = set(self.stamps)
        unexpected = [stamp.to_sec() for stamp in marker_stamps if stamp not in known]
        if unexpected:
            raise AssertionError('markers of scans off the schedule: %s' % unexpected)
        processed, failed, unchanged, previous = [], [], [], None
        for index, stamp in zip(self.indices, self.stamps):
            pose = self.poses[index]
            if stamp in published:
                if pose == previous:
                    raise AssertionError('scan %d has the pose of the previous processed '
                                         'scan, yet it was mapped' % index)
                processed.append((index, self.points[index]))
                previous = pose
            elif pose != previous:
                failed.append(index)
            else:
                unchanged.append(index)  # skipped, or its lookup failed first
        stamps = [self.scans[index].header.stamp for index in failed]
        if not len(failed) <= len(tf_lines) <= len(failed) + len(unchanged):
            raise AssertionError(
                '%d scheduled scans were neither mapped nor skipped (stamps %s), but the '
                'node printed %d Tf exception lines: %r'
                % (len(failed), [s.to_sec() for s in stamps], len(tf_lines), tf_lines))
        for line in tf_lines:
            stamp = requested_stamp(line)
            if stamp is not None and self.references.index(stamp) not in failed + unchanged:
                raise AssertionError('a Tf exception for a scan that is not a failed '
                                     'scheduled one: %r' % line)
        return processed, failed


def schedule_finished(references, every_n, marker_stamps, failed):
    """Return whether an accumulating node has nothing left to map in the bag.

    After its last scheduled scan known (the last marker's, or a later failed lookup's),
    the scans every n on to the bag's end must add nothing (the pose unchanged, or a scan
    tf2 cannot place). rospy keeps the newest scans of an overflowing subscriber queue, so
    the end of the bag arrives whole and its schedule is every n.
    """
    if not marker_stamps:
        return False
    last_mapped = references.index(marker_stamps[-1])
    last_known = max([last_mapped] + [references.index(stamp) for stamp in failed])
    pose = references.pose(last_mapped)
    return all(references.pose(later) in (pose, None)
               for later in range(last_known + every_n, len(references.scans), every_n))


def map_schedule(references, every_n, final_points, failed, first=0, tolerance=1e-6):
    """Reconstruct which scans an accumulating node mapped from its final map.

    The node schedules every n-th scan *it receives* and its final map is the points of the
    scheduled scans it mapped, in order. A scheduled scan whose lookup failed (a 'Tf
    exception:' line naming its stamp) adds nothing and does not change the previous pose;
    one whose pose equals the previously mapped scan's is skipped. rospy drops the oldest
    scans of a subscriber queue that overflows (a node falling behind a fast replay on a
    busy machine), and the test cannot see which: after such a loss the next scheduled scan
    lies more than n scans of the bag after the previous one. So the map is read from its
    start: the next scheduled scan is n scans on, or, where the points there are not that
    scan's, a later one (scans were lost before it).

    Args:
        references: ScanReferences of the bag's scans.
        every_n: accumulate_every_n.
        final_points: the (N, 2) points of the node's last map marker.
        failed: the stamps of the scans whose lookups failed (failed_stamps).
        first: the first scheduled scan (1 after a restart: the first scan reveals it).

    Returns:
        (mapped indices in order, [(a, b)] pairs of scheduled scans with scans lost
        between them).

    Raises:
        AssertionError naming where the map stops following the rule.
    """
    failed = {references.index(stamp) for stamp in failed}
    count = len(references.scans)
    mapped, losses, cursor, previous, scheduled = [], [], 0, None, first - every_n

    def matches(index):
        first = references.first_point(index)
        if first is None or cursor >= len(final_points):
            return False
        if np.max(np.abs(final_points[cursor] - first)) > tolerance:
            return False
        points = references.points(index)
        block = final_points[cursor:cursor + len(points)]
        return block.shape == points.shape and np.max(np.abs(block - points)) <= tolerance

    while cursor < len(final_points):
        index = scheduled + every_n
        if index < count and index in failed:
            scheduled = index
            continue
        if index < count and references.pose(index) in (previous, None):
            scheduled = index  # skipped: the pose did not change (or tf2 cannot place it)
            continue
        if index < count and matches(index):
            found = index
        else:  # scans were lost: the next mapped scan lies further on
            found = next((later for later in range(index + 1, count)
                          if later in failed or (references.pose(later) not in (previous, None)
                                                 and matches(later))), None)
            if found is None:
                raise AssertionError('the map has %d points more after scan %d: no later '
                                     'scan gives them' % (len(final_points) - cursor,
                                                          max(scheduled, 0)))
            losses.append((scheduled, found))
            if found in failed:
                scheduled = found
                continue
        mapped.append(found)
        cursor += len(references.points(found))
        previous = references.pose(found)
        scheduled = found
    return mapped, losses
