#!/usr/bin/env python3
"""rostest: the map of the whole FER bag lies on its ground-truth walls (Task 4 h)).

data/fer-bc-ground-floor.bag (made by `make data`; the suite fails when it is missing) is
played whole with --clock at 20 times real time to laserscan_to_points.py with
accumulate_points true and the default accumulate_every_n of 50. At that rate the
assignment's 0.2 s lookup timeout (sim time) is 10 ms of wall time, so on a busy machine
some lookups time out: the rule is that such a scan prints one 'Tf exception:' line naming
its stamp, adds nothing, and still counts in the every-50 schedule. A node falling behind
would lose scans if its subscriber queue were bounded (rospy drops the oldest), which the
schedule, counting the scans received, would show as gaps of more than 50; the node's
queue is unbounded, so there must be none. The final map must be exactly the scheduled
scans (contract.map_schedule: the 1st, 51st, ...; identical poses of the still start
skipped, the ones the node reported as failed left out) transformed by tf2 at their
stamps, and its points must lie on the floor plan's walls: the share within 5 cm is
printed and must be at least 95 %. The final map decides: an intermediate marker (each
holds the whole map) may be dropped from the node's publisher queue when the machine is
busy.
"""
import time
import unittest

import numpy as np
import rospy
import rostest
from visualization_msgs.msg import Marker

from lab3_0036465831.standins.fer import floorplan
from lab3_testing import bags, contract, graph, paths, references
from lab3_testing.collectors import RawCollector, SimClock
from lab3_testing.processes import TRACEBACK, NodeUnderTest
from lab3_testing.waiting import wait_for

EVERY_N = 50
RATE = 20.0
# rosbag play's clock ticks at this wall rate: 10 ms of sim time apart at 20x, below the
# 0.2 s (sim) lookup timeout (at the default 100 Hz a tick would be 0.2 s of sim time).
CLOCK_HZ = 2000.0
NEAR_WALL = 0.05  # m
MIN_SHARE_NEAR_WALL = 0.95


class TestFerMap(unittest.TestCase):
    """The accumulated map of the FER stand-in bag."""

    @classmethod
    def setUpClass(cls):
        cls.bag_path = paths.fer_bag()
        cls.plan = floorplan.load_floorplan(cls.bag_path)
        cls.scans = bags.read_scans(cls.bag_path)
        cls.references = contract.ScanReferences(references.reference_buffer(cls.bag_path),
                                                 'map', cls.scans)
        cls.collector = RawCollector('/points', Marker)
        cls.clock = SimClock()
        cls.node = NodeUnderTest('laserscan_to_points.py', 'fer_under_test',
                                 params={'accumulate_points': True},
                                 remaps={'scan': '/scan_front'})
        graph.wait_for_subscriptions([cls.node.name], ['/scan_front', '/tf', '/tf_static'])
        wait_for(cls.collector.connected, 'the node to publish /points')
        started = time.monotonic()
        bags.play(cls.bag_path, '--rate=%g' % RATE, '--hz=%g' % CLOCK_HZ)
        cls.play_seconds = time.monotonic() - started
        # Sim time runs on until the node has mapped the last scan it will map.
        cls.clock.run_until(cls.done, 'the node to map its last scan',
                            start=bags.bag_span(cls.bag_path)[1])
        cls.stamps = cls.collector.stamps()
        cls.final_map = cls.collector.last_points()
        cls.stdout = cls.node.stdout_lines()
        cls.failed = contract.failed_stamps(cls.stdout, cls.scans)
        cls.mapped, cls.losses = contract.map_schedule(
            cls.references, EVERY_N, cls.final_map, cls.failed)

    @classmethod
    def done(cls):
        failed = contract.failed_stamps(cls.node.stdout_lines(), cls.scans)
        return contract.schedule_finished(cls.references, EVERY_N, cls.collector.stamps(),
                                          failed)

    @classmethod
    def tearDownClass(cls):
        if hasattr(cls, 'node'):
            cls.node.stop()

    def test_map_is_exactly_the_scheduled_scans(self):
        self.assertEqual(contract.output_problems(
            self.stdout, contract.laser_startup_lines('map', True, EVERY_N), allowed=()), [])
        # Each marker holds the whole map, so the final one decides (map_schedule read it
        # scan by scan); every marker received is one step of it, in order.
        self.assertEqual(self.stamps[-1], self.scans[self.mapped[-1]].header.stamp)
        mapped_stamps = [self.scans[index].header.stamp for index in self.mapped]
        position = {stamp: place for place, stamp in enumerate(mapped_stamps)}
        self.assertTrue(all(stamp in position for stamp in self.stamps))
        places = [position[stamp] for stamp in self.stamps]
        self.assertEqual(places, sorted(set(places)))
        # The schedule itself, from the first scan: the 1st, 51st, ... (no scan lost).
        self.assertEqual(self.losses, [], 'scheduled scans not 50 apart')
        self.assertTrue(all(index % EVERY_N == 0 for index in self.mapped))
        # The rule leaves scans out only where the node said so. On this complete bag a
        # lookup fails only by timing out before the transform after the scan's stamp came
        # (tf2: extrapolation into the future, or at the very start a frame not known yet),
        # never into the past (a wrong stamp or a short cache). How many time out depends
        # on the machine's load, not on the rule: no count is asserted here; the map's size
        # (test_map_lies_on_the_ground_truth_walls) fails a node whose lookups all fail.
        past = [line for line in contract.tf_exception_lines(self.stdout)
                if 'into the past' in line]
        self.assertEqual(past, [])

    def test_map_lies_on_the_ground_truth_walls(self):
        points = self.final_map
        distances = self.plan.distance_to_walls(points)
        share = float(np.mean(distances <= NEAR_WALL))
        print('FER map: %d points from %d scans (%d in the bag; %d lookups timed out, scans '
              'lost before the node in %d places; played at %gx in %.1f s, %d map markers '
              'received); %.2f %% within %.0f cm of the walls, median distance %.1f mm'
              % (points.shape[0], len(self.mapped), len(self.scans), len(self.failed),
                 len(self.losses), RATE, self.play_seconds, len(self.stamps), 100 * share,
                 100 * NEAR_WALL, 1000 * float(np.median(distances))), flush=True)
        self.assertGreater(points.shape[0], 100000)
        self.assertGreaterEqual(share, MIN_SHARE_NEAR_WALL)

    def test_node_alive_without_traceback(self):
        self.assertTrue(self.node.alive(), self.node.stderr_text())
        self.assertNotIn(TRACEBACK, self.node.stderr_text())


if __name__ == '__main__':
    rospy.init_node('laserscan_fer_test')
    rostest.rosrun(paths.PACKAGE, 'laserscan_fer', TestFerMap)
