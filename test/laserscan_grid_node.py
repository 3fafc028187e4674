#!/usr/bin/env python3
"""rostest: the live occupancy grid of laserscan_to_points.py (~grid_resolution).

A short mission through the FER stand-in's floor plan (40 Hz scans, tf at 50 Hz) is written
to a bag and played twice with --clock to the node with accumulate_points true,
accumulate_every_n 10 and grid_resolution 0.05. Checked on what arrives on ``map``:
- the grids are latched nav_msgs/OccupancyGrid in ``map``, values -1 and 0..100, stamped
  with processed scans' stamps, at least 0.5 s (of those stamps) apart;
- the last grid is exactly the grid of the scans the node processed (the Task 4 g) schedule
  and identical-pose rule, placed by tf2 at their stamps) up to its stamp, built here with
  the library's OccupancyGridMap: the node feeds it the right scans and poses;
- it matches the ground truth: >= 95 % of its occupied cells within one cell + 0.1 m of a
  wall, >= 90 % of the walls the scans saw found, the laser's path on free cells (after
  its start, which a single scan saw);
- after the second playback (a restart) the last grid is the same again (it was cleared);
- a node without the parameter prints exactly the assignment's lines and has no ``map``.
"""
import os
import shutil
import tempfile
import unittest

import numpy as np
import rosbag
import rosgraph
import rospy
import rostest
from nav_msgs.msg import OccupancyGrid
from visualization_msgs.msg import Marker

from lab3_0036465831.core.occupancy_grid import GridInfo, OccupancyGridMap, crop_to_known
from lab3_0036465831.reporting import grid_quality
from lab3_0036465831.standins.fer import floorplan, mission
from lab3_testing import bags, contract, graph, references
from lab3_testing.collectors import Collector, RawCollector, SimClock
from lab3_testing.paths import PACKAGE
from lab3_testing.processes import NodeUnderTest
from lab3_testing.waiting import wait_for

EVERY_N = 10
RESOLUTION = 0.05
RATE = 2.0
CLOCK_HZ = 1000.0
WAYPOINTS = ((3.0, 11.5), (20.0, 11.5), (23.0, 13.5), (23.0, 20.0))


def values_of(grid):
    values = np.array(grid.data, dtype=np.int8).reshape(grid.info.height, grid.info.width)
    info = GridInfo(grid.info.resolution, grid.info.origin.position.x,
                    grid.info.origin.position.y, grid.info.height, grid.info.width)
    return values, info


class TestLiveGrid(unittest.TestCase):
    """Two playbacks of one mission bag to a node with ~grid_resolution."""

    @classmethod
    def setUpClass(cls):
        cls.directory = tempfile.mkdtemp(prefix='laserscan_grid_')
        cls.bag_path = os.path.join(cls.directory, 'mission.bag')
        cls.plan = floorplan.ground_floor()
        cls.trajectory = mission.mission(WAYPOINTS, still_start=1.0, still_end=0.5)
        cls.data = mission.simulate(cls.plan, cls.trajectory, seed=11)
        with rosbag.Bag(cls.bag_path, 'w') as bag:
            mission.write_bag(bag, cls.data)
        cls.collector = Collector('/map', OccupancyGrid)
        cls.node = NodeUnderTest(
            'laserscan_to_points.py', 'grid_under_test', remaps={'scan': '/scan_front'},
            params={'accumulate_points': True, 'accumulate_every_n': EVERY_N,
                    'grid_resolution': RESOLUTION})
        cls.plain = NodeUnderTest('laserscan_to_points.py', 'plain_under_test',
                                  params={'accumulate_points': True},
                                  remaps={'scan': '/scan_front', 'points': '/plain/points',
                                          'map': '/plain/map'})
        cls.markers = RawCollector('/points', Marker)
        graph.wait_for_subscriptions([cls.node.name, cls.plain.name], ['/scan_front', '/tf'])
        wait_for(cls.collector.connected, 'the node to advertise map')
        wait_for(cls.markers.connected, 'the node to advertise points')
        cls.scans = bags.read_scans(cls.bag_path)
        cls.core = references.reference_buffer(cls.bag_path)
        clock = SimClock()
        cls.runs = []
        cls.processed = []
        for run in range(2):
            before = len(cls.collector.messages())
            markers_before = len(cls.markers.stamps())
            lines_before = len(cls.node.stdout_lines())
            bags.play(cls.bag_path, '--rate=%g' % RATE, '--hz=%g' % CLOCK_HZ, timeout=240)
            # The scans the node processed are those it published a points marker for;
            # sim time runs on until the last scheduled one is answered (a marker, or a
            # 'Tf exception:' line when its transform came too late).
            last_scan = cls.expected_processed(1 if run else 0)[-1][0].header.stamp

            def answered():
                failed = contract.failed_stamps(cls.node.stdout_lines()[lines_before:],
                                                cls.scans)
                return last_scan in cls.markers.stamps()[markers_before:] or \
                    contract.stamp_in(last_scan, failed)
            clock.run_until(
                answered,
                'the last scheduled scan to be answered', start=bags.bag_span(cls.bag_path)[1])
            placed = set(cls.markers.stamps()[markers_before:])
            cls.processed.append([(scan, pose) for scan, pose
                                  in cls.expected_processed(1 if run else 0)
                                  if scan.header.stamp in placed])
            last_due = cls.due_stamps(run)[-1]
            try:
                wait_for(lambda: any(grid.header.stamp == last_due
                                     for grid in cls.collector.messages()[before:]),
                         'the grid of the last due scan')
            except AssertionError as err:
                got = [grid.header.stamp.to_nsec() for grid in cls.collector.messages()[before:]]
                raise AssertionError('%s %d: got %d grids, last %s; %d due, last %s; node: %s'
                                     % (err, len(cls.runs), len(got), got[-3:],
                                        len(cls.due_stamps(run)),
                                        [d.to_nsec() for d in cls.due_stamps(run)[-3:]],
                                        cls.node.stderr_text()[-2000:])) from None
            cls.runs.append(cls.collector.messages()[before:])

    @classmethod
    def expected_processed(cls, first):
        """[(scan, pose)] the node processes: every n-th scan, identical poses skipped.

        The first scan of a replay only restarts the node (Task 4 e)); counting starts
        with the next one (``first`` = 1).
        """
        processed = []
        previous = None
        for index in contract.accumulation_schedule(len(cls.scans), EVERY_N, first):
            scan = cls.scans[index]
            t = cls.core.lookup_transform_core('map', scan.header.frame_id,
                                               scan.header.stamp).transform
            pose = (t.translation.x, t.translation.y, t.translation.z, t.rotation.x,
                    t.rotation.y, t.rotation.z, t.rotation.w)
            if pose == previous:
                continue
            previous = pose
            processed.append((scan, pose))
        return processed

    @classmethod
    def due_stamps(cls, run):
        """The stamps of the processed scans a grid is due at (0.5 s of stamps apart)."""
        due = []
        for scan, _ in cls.processed[run]:
            if not due or (scan.header.stamp - due[-1]).to_sec() >= 0.5:
                due.append(scan.header.stamp)
        return due

    @classmethod
    def tearDownClass(cls):
        for node in (getattr(cls, 'node', None), getattr(cls, 'plain', None)):
            if node is not None:
                node.stop()
        shutil.rmtree(cls.directory, ignore_errors=True)

    def reference(self, run, until):
        grid = OccupancyGridMap(RESOLUTION)
        for scan, pose in self.processed[run]:
            if scan.header.stamp <= until:
                grid.add_scan(scan.ranges, scan.angle_min, scan.angle_increment,
                              scan.range_min, scan.range_max, pose)
        return crop_to_known(grid.occupancy(), grid.info())

    def test_grids_are_latched_occupancy_grids_at_the_due_stamps(self):
        for run, grids in enumerate(self.runs):
            due = self.due_stamps(run)
            self.assertGreater(len(grids), 5)
            stamps = [grid.header.stamp for grid in grids]
            for grid in grids:
                self.assertEqual(grid.header.frame_id, 'map')
                values, _ = values_of(grid)
                self.assertTrue(np.all((values == -1) | ((values >= 0) & (values <= 100))))
                self.assertEqual(grid.info.origin.orientation.w, 1.0)
            # Only due stamps, in order; one may be dropped from the publisher's queue.
            self.assertEqual(stamps, sorted(set(stamps)))
            for stamp in stamps:
                self.assertIn(stamp, due)
            self.assertGreaterEqual(len(stamps), len(due) - 3)
        self.assertTrue(any('/grid_under_test' in publishers and topic == '/map'
                            for topic, publishers in self.master_publishers()))

    def master_publishers(self):
        publishers, _, _ = rosgraph.Master('/laserscan_grid_test').getSystemState()
        return publishers

    def test_the_last_grid_is_the_grid_of_the_processed_scans(self):
        for run, grids in enumerate(self.runs):
            values, info = values_of(grids[-1])
            expected_values, expected_info = self.reference(run, grids[-1].header.stamp)
            self.assertEqual(info.rows, expected_info.rows)
            self.assertEqual(info.cols, expected_info.cols)
            self.assertAlmostEqual(info.x0, expected_info.x0, places=6)
            self.assertAlmostEqual(info.y0, expected_info.y0, places=6)
            np.testing.assert_array_equal(values, expected_values)

    def test_the_grid_matches_the_floor_plan(self):
        values, info = values_of(self.runs[0][-1])
        until = self.runs[0][-1].header.stamp
        used = [scan for scan, _ in self.processed[0] if scan.header.stamp <= until]
        times = np.array([scan.header.stamp.to_sec() for scan in used]) - mission.START_TIME
        origins, headings = mission.laser_poses(*self.trajectory.at(times))
        ranges = np.array([scan.ranges for scan in used], dtype=np.float64)
        angles = mission.ANGLE_MIN + np.arange(ranges.shape[1]) * mission.ANGLE_INCREMENT
        valid = (ranges > 0) & (ranges >= mission.RANGE_MIN) & (ranges < mission.RANGE_MAX)
        directions = headings[:, None] + angles[None, :]
        end_points = np.column_stack([(origins[:, 0:1] + ranges * np.cos(directions))[valid],
                                      (origins[:, 1:2] + ranges * np.sin(directions))[valid]])
        # The start: the still robot's scans have identical poses, so only one or two scans
        # saw the start cell, and two misses (31 %) do not make a cell free (25 %).
        start_cell = np.floor(origins[0] / info.resolution)
        moved = np.any(np.floor(origins / info.resolution) != start_cell, axis=1)
        quality = grid_quality.evaluate(
            values, info, grid_quality.segment_samples(self.plan.select(), 0.01),
            end_points, origins[moved], sample_slack=0.005)
        print('live grid of %d scans: %s' % (len(used), quality), flush=True)
        self.assertGreater(quality.occupied_cells, 500)
        self.assertGreaterEqual(quality.on_walls, 0.95)
        self.assertGreaterEqual(quality.walls_found, 0.90)
        self.assertEqual(quality.path_free, 1.0)

    def test_a_restart_starts_the_grid_over(self):
        self.assertIn('Timestamp has jumped backwards. Clearing the buffer.',
                      self.node.stdout_lines())
        # The second run's grids hold its own scans only (the first grid: one scan).
        self.assertGreater(len(self.processed[1]), 0.9 * len(self.processed[0]))
        first = self.runs[1][0]
        self.assertEqual(first.header.stamp, self.processed[1][0][0].header.stamp)
        values, info = values_of(first)
        expected_values, expected_info = self.reference(1, first.header.stamp)
        self.assertEqual((info.rows, info.cols), (expected_info.rows, expected_info.cols))
        np.testing.assert_array_equal(values, expected_values)
        self.assertLess(np.count_nonzero(values >= 0),
                        0.5 * np.count_nonzero(values_of(self.runs[0][-1])[0] >= 0))

    def test_without_the_parameter_the_node_is_the_assignment_s(self):
        lines = self.plain.stdout_lines()
        self.assertEqual(lines[:4], contract.laser_startup_lines('map', True, 50))
        self.assertEqual(self.node.stdout_lines()[:4],
                         contract.laser_startup_lines('map', True, EVERY_N))
        self.assertFalse(any('/plain_under_test' in publishers
                             for topic, publishers in self.master_publishers()
                             if topic == '/map'))
        self.assertNotIn('Traceback', self.node.stderr_text())


if __name__ == '__main__':
    rospy.init_node('laserscan_grid_test')
    rostest.rosrun(PACKAGE, 'laserscan_grid', TestLiveGrid)
