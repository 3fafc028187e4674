#!/usr/bin/env python3
"""rostest: both Task 2-4 nodes over many replays of a bag, accumulating.

laserscan_to_points.py (accumulate_points, every 4th scan) and trajectory_visualization.py run
on one bag replayed ~replays times with separate `rosbag play` runs, then ~replays loops
of `rosbag play --loop`. Every replay must end with the map the rule gives (the scans of
the replay, identical poses skipped, the ones whose lookups the node reported as failed
left out), the same map each time after the first (a restart consumes the first scan of
a replay and clears the tf buffer, so the first replay maps a scan more), and a fresh
trajectory (as many points as markers since the restart). Both nodes stay alive and
quiet, and their resident memory over the last three replays is within 10 % of that over
replays 2-4 (medians).

Private parameters:
    ~replays (int, 5): replays of each kind.
    ~report (str, ''): a file to write the figures to (make soak prints it).
"""
import os
import tempfile
import unittest

import numpy as np
import rospy
import rostest
from visualization_msgs.msg import Marker

from lab3_testing import bags, contract, graph, references, scenarios
from lab3_testing.collectors import RawCollector, SimClock
from lab3_testing.paths import PACKAGE
from lab3_testing.processes import TRACEBACK, NodeUnderTest
from lab3_testing.waiting import wait_for

DURATION = 3.0
STILL = 0.5
EVERY_N = 4
MEMORY_GROWTH = 0.10
TOLERANCE = 1e-9


class TestSoak(unittest.TestCase):
    """Replays without end: the same map, a fresh trajectory, flat memory."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('soak_test')
        cls.replays = int(rospy.get_param('~replays', 5))
        cls.report = rospy.get_param('~report', '')
        cls.workdir = tempfile.TemporaryDirectory(prefix='lab3_soak_')
        cls.bag_path = os.path.join(cls.workdir.name, 'soak.bag')
        scenarios.chain_bag(cls.bag_path, duration=DURATION, still=STILL,
                            same_still_scans=True)
        cls.scans = bags.read_scans(cls.bag_path)
        cls.bag_end = bags.bag_span(cls.bag_path)[1]
        reference = references.reference_buffer(cls.bag_path)
        cls.references = contract.ScanReferences(reference, 'map', cls.scans)
        cls.final = references.position(reference, 'map', 'base_link', cls.bag_end)
        cls.reference = reference
        cls.points = RawCollector('/points', Marker, keep_all=False)
        cls.trajectory = RawCollector('/robot_positions', Marker, keep_all=False)
        cls.clock = SimClock()
        cls.laser = NodeUnderTest('laserscan_to_points.py', 'soak_points',
                                  params={'accumulate_points': True,
                                          'accumulate_every_n': EVERY_N},
                                  remaps={'scan': '/scan_front'})
        cls.robot = NodeUnderTest('trajectory_visualization.py', 'soak_trajectory')
        cls.figures = []
        try:
            graph.wait_for_subscriptions([cls.laser.name, cls.robot.name], ['/tf'])
            graph.wait_for_subscriptions([cls.laser.name], ['/scan_front'])
            wait_for(lambda: cls.points.connected() and cls.trajectory.connected(),
                     'the nodes to publish')
            for replay in range(cls.replays):
                cls.replay_by_play(replay)
            cls.replay_by_loop()
            cls.alive = (cls.laser.alive(), cls.robot.alive())
        finally:
            cls.laser.stop()
            cls.robot.stop()
        # The first replay maps a scan more (see the module's docstring): the maps are
        # compared with the second's.
        for figure in cls.figures:
            second = cls.figures[1]['map']
            figure['same'] = (figure['map'].shape == second.shape
                              and np.array_equal(figure['map'], second))
        cls.write_report()

    @classmethod
    def replay_by_play(cls, replay):
        """Play the bag once; record the figures once both nodes are done with it."""
        since = len(cls.laser.stdout_lines())
        cls.points.clear()
        cls.trajectory.clear()
        bags.play(cls.bag_path)

        def done():
            lines = cls.laser.stdout_lines()[since:]
            answered = contract.schedule_finished(cls.references, EVERY_N, cls.points.stamps(),
                                                  contract.failed_stamps(lines, cls.scans))
            marker = cls.trajectory.last()
            return answered and marker is not None and all(
                abs(a - b) <= TOLERANCE
                for a, b in zip(references.xyz(marker.points[-1]), cls.final))
        cls.clock.run_until(done, 'replay %d to be mapped and traced' % (replay + 1),
                            start=cls.bag_end)
        cls.record('play', cls.laser.stdout_lines()[since:], first=0 if replay == 0 else 1,
                   map_marker=cls.points.last(), trajectory=cls.trajectory.last(),
                   trajectory_markers=cls.trajectory.count())

    @classmethod
    def replay_by_loop(cls):
        """Play the bag with --loop; record each loop's figures as the next one begins."""
        since = len(cls.laser.stdout_lines())
        cls.points.clear()
        cls.trajectory.clear()
        player = bags.player(cls.bag_path, '--loop')
        try:
            for loop in range(cls.replays):
                # A loop is over when the map of the next one has begun.
                wait_for(lambda: len(cls.points.finished_runs()) > loop
                         and len(cls.trajectory.finished_runs()) > loop,
                         'loop %d to end' % (loop + 1))
                lines = cls.laser.stdout_lines()[since:]
                segments = _split(lines, contract.LASER_RESTART)
                _, map_marker = cls.points.finished_runs()[loop]
                trajectory_stamps, trajectory = cls.trajectory.finished_runs()[loop]
                cls.record('loop', segments[loop + 1] if loop + 1 < len(segments) else [],
                           first=1, map_marker=map_marker, trajectory=trajectory,
                           trajectory_markers=len(trajectory_stamps))
        finally:
            player.stop()

    @classmethod
    def record(cls, kind, lines, first, map_marker, trajectory, trajectory_markers):
        """Check one replay against the rule and keep its figures."""
        failed = contract.failed_stamps(lines, cls.scans)
        got = references.marker_xy(map_marker)
        try:
            mapped, losses = contract.map_schedule(cls.references, EVERY_N, got, failed,
                                                   first=first)
        except AssertionError as err:
            print('soak: replay %d breaks the rule: %s (failed lookups: scans %s; %d points; '
                  'stdout %r)' % (len(cls.figures) + 1, err,
                                  [cls.references.index(stamp) for stamp in failed],
                                  len(got), lines[:8]))
            mapped, losses = None, None
        cls.figures.append({
            'kind': kind, 'map': got, 'points': len(got), 'mapped': mapped,
            'rule': mapped is not None, 'failed': len(failed),
            'losses': len(losses) if losses is not None else None,
            'fresh': len(trajectory.points) == trajectory_markers,
            'trajectory': len(trajectory.points),
            'traced': np.allclose(references.xyz(trajectory.points[-1]), references.position(
                cls.reference, 'map', 'base_link', trajectory.header.stamp),
                rtol=0, atol=TOLERANCE),
            'rss': (cls.laser.resident_kib(), cls.robot.resident_kib())})

    @classmethod
    def write_report(cls):
        lines = ['soak: %d replays by rosbag play, then %d loops of rosbag play --loop'
                 % (cls.replays, cls.replays)]
        for number, figure in enumerate(cls.figures, 1):
            lines.append(
                'soak: replay %2d (%s): map %6d points, by the rule: %s (lookups timed out %d, '
                'scans lost %s), the same as replay 2: %s; trajectory fresh: %s (%d points); '
                'RSS laserscan_to_points %.1f MiB, trajectory_visualization %.1f MiB'
                % (number, figure['kind'], figure['points'], _yes(figure['rule']),
                   figure['failed'], figure['losses'], _yes(figure['same']),
                   _yes(figure['fresh']),
                   figure['trajectory'], figure['rss'][0] / 1024.0, figure['rss'][1] / 1024.0))
        print('\n'.join(lines), flush=True)
        if cls.report:
            with open(cls.report, 'w') as report:
                report.write('\n'.join(lines) + '\n')

    def test_every_replay_maps_what_the_rule_gives(self):
        self.assertEqual(len(self.figures), 2 * self.replays)
        self.assertEqual([f['rule'] for f in self.figures], [True] * len(self.figures))
        # The node's scan queue is unbounded: every scheduled scan arrives.
        self.assertEqual([f['losses'] for f in self.figures], [0] * len(self.figures))

    def test_every_replay_ends_with_the_same_map(self):
        # A replay whose lookups failed otherwise than the second's, or that lost scans (a
        # busy machine; or a loop's restart cutting its last lookups short), maps other
        # scans, by the rule.
        like_second = [f for f in self.figures[1:] if f['mapped'] == self.figures[1]['mapped']]
        self.assertEqual([f['same'] for f in like_second], [True] * len(like_second))
        self.assertGreater(len(like_second), 0.5 * len(self.figures))

    def test_every_replay_starts_a_fresh_trajectory_along_tf2(self):
        self.assertEqual([f['fresh'] for f in self.figures], [True] * len(self.figures))
        self.assertEqual([f['traced'] for f in self.figures], [True] * len(self.figures))
        # The chain's latest common time moves at 10 Hz (map -> odom): about 31 positions,
        # of which a timer that loses some ticks to a busy machine still catches most.
        self.assertTrue(all(f['trajectory'] > 15 for f in self.figures))

    def test_nodes_alive_and_quiet(self):
        self.assertEqual(self.alive, (True, True))
        for node in (self.laser, self.robot):
            self.assertNotIn(TRACEBACK, node.stderr_text())
        restarts = self.robot.stdout_lines().count(contract.TRAJECTORY_RESTART)
        self.assertGreaterEqual(restarts, 2 * self.replays - 1)

    def test_memory_flat(self):
        # A node's RSS swings by a few MiB with what its publisher still holds and what the
        # allocator keeps: the median of three replays around replay 3 and the last.
        for node, name in enumerate(('laserscan_to_points', 'trajectory_visualization')):
            rss = [figure['rss'][node] for figure in self.figures]
            early, late = np.median(rss[1:4]), np.median(rss[-3:])
            self.assertLessEqual(late, (1.0 + MEMORY_GROWTH) * early,
                                 '%s: %d KiB at replays 2-4, %d KiB at the last three (%s)'
                                 % (name, early, late, rss))


def _split(lines, separator):
    """Split lines into the segments before and after each ``separator`` line."""
    segments = [[]]
    for line in lines:
        if line == separator:
            segments.append([])
        else:
            segments[-1].append(line)
    return segments


def _yes(value):
    return 'yes' if value else 'NO'


if __name__ == '__main__':
    rostest.rosrun(PACKAGE, 'soak', TestSoak)
