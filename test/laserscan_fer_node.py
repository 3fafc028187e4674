#!/usr/bin/env python3
"""rostest: the map of the whole FER bag lies on its ground-truth walls (Task 4 h)).

data/fer-bc-ground-floor.bag (made by `make data`) is played whole with --clock
at a high rate to laserscan_to_points.py with accumulate_points true and the default
accumulate_every_n of 50. The final map must be exactly the scheduled scans (identical
poses of the still start skipped) transformed by tf2 at their stamps, and its points must
lie on the floor plan's walls: the share within 5 cm is printed and must be at least 95 %.
The final map decides: an intermediate marker (each holds the whole map) may be dropped
from the node's publisher queue when the machine is busy.
"""
import os
import shutil
import sys
import tempfile
import time
import unittest

import numpy as np
import rospkg
import rospy
import rostest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import laserscan_testing as lt  # noqa: E402

EVERY_N = 50
RATE = 20.0
# rosbag play's clock ticks at this wall rate: 10 ms of sim time apart at 20x, far below the
# 0.2 s (sim) lookup timeout (at the default 100 Hz a tick would be 0.2 s of sim time).
CLOCK_HZ = 2000.0
NEAR_WALL = 0.05  # m
MIN_SHARE_NEAR_WALL = 0.95


def _fer_bag():
    return os.path.join(rospkg.RosPack().get_path(lt.PACKAGE), 'data',
                        'fer-bc-ground-floor.bag')


class TestFerMap(unittest.TestCase):
    """The accumulated map of the FER stand-in bag."""

    @classmethod
    def setUpClass(cls):
        cls.bag_path = _fer_bag()
        if not os.path.exists(cls.bag_path):
            raise unittest.SkipTest('%s is missing: run `make data` first' % cls.bag_path)
        from lab3_0036465831.standins.fer import floorplan
        cls.plan = floorplan.load_floorplan(cls.bag_path)
        cls.directory = tempfile.mkdtemp(prefix='laserscan_fer_')
        cls.collector = lt.RawMarkerCollector('/points')
        cls.node = lt.NodeUnderTest('laserscan_to_points.py', 'fer_under_test',
                                    ['scan:=/scan_front', '_accumulate_points:=true'])
        lt.wait_for(lambda: lt.subscribed(cls.node.name, ['/scan_front', '/tf', '/tf_static']),
                    20, 'the node to subscribe to /scan_front and tf')
        lt.wait_for(cls.collector.connected, 20, 'the node to publish /points')
        started = time.monotonic()
        lt.play(cls.bag_path, '--rate=%g' % RATE, '--hz=%g' % CLOCK_HZ)
        cls.play_seconds = time.monotonic() - started
        time.sleep(1.0)  # wall clock: the last markers arrive
        cls.stamps = cls.collector.stamps()
        cls.final_map = cls.collector.last()
        cls.scans = lt.read_scans(cls.bag_path)
        cls.core = lt.reference_buffer(cls.bag_path)
        cls.expected, _ = lt.expected_accumulation(
            cls.core, 'map', cls.scans, lt.accumulation_schedule(cls.scans, EVERY_N))

    @classmethod
    def tearDownClass(cls):
        if hasattr(cls, 'node'):
            cls.node.stop()
            shutil.rmtree(cls.directory, ignore_errors=True)

    def test_map_is_exactly_the_scheduled_scans(self):
        self.assertEqual(self.node.stdout_lines(), lt.startup_lines('map', True, EVERY_N))
        # Each marker holds the whole map, so the final one decides. On a busy machine an
        # intermediate marker may be dropped from the publisher's queue; none may be extra
        # or out of order.
        expected_stamps = [self.scans[index].header.stamp for index, _ in self.expected]
        self.assertEqual(self.stamps[-1], expected_stamps[-1])
        index_of = {stamp: index for index, stamp in enumerate(expected_stamps)}
        for stamp in self.stamps:
            self.assertIn(stamp, index_of)
        positions = [index_of[stamp] for stamp in self.stamps]
        self.assertEqual(positions, sorted(set(positions)))
        self.assertGreater(len(self.stamps), 0.9 * len(expected_stamps))
        expected = np.vstack([points for _, points in self.expected])
        got = lt.marker_xy(self.final_map)
        self.assertEqual(got.shape, expected.shape)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6)

    def test_map_lies_on_the_ground_truth_walls(self):
        points = lt.marker_xy(self.final_map)
        distances = self.plan.distance_to_walls(points)
        share = float(np.mean(distances <= NEAR_WALL))
        print('FER map: %d points from %d scans (%d in the bag, played at %gx in %.1f s, '
              '%d map markers received); %.2f %% within %.0f cm of the walls, median '
              'distance %.1f mm'
              % (points.shape[0], len(self.expected), len(self.scans), RATE, self.play_seconds,
                 len(self.stamps),
                 100 * share, 100 * NEAR_WALL, 1000 * float(np.median(distances))),
              flush=True)
        self.assertGreater(points.shape[0], 100000)
        self.assertGreaterEqual(share, MIN_SHARE_NEAR_WALL)


if __name__ == '__main__':
    rospy.init_node('laserscan_fer_test')
    rostest.rosrun(lt.PACKAGE, 'laserscan_fer', TestFerMap)
