#!/usr/bin/env python3
"""rostest: laserscan_to_points.py's extras ~voxel_size and ~max_points, on a bag whose
stamps are far from its record times.

The node accumulates every scan (accumulate_every_n 1) with a 0.5 m grid and a bound of
1500 points. The bag's record times (the clock of the playback) are 5000 s after the
stamps of its messages, as in bags recorded with a sensor clock of its own. The final map
must be what an independent set-of-cells deduplication of the tf2 reference points gives,
cut to the newest 1500 points, with exactly one warning about the bound.
"""
import math
import os
import shutil
import sys
import tempfile
import time
import unittest

import numpy as np
import rospy
import rostest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import laserscan_testing as lt  # noqa: E402

VOXEL = 0.5
MAX_POINTS = 1500


class TestExtras(unittest.TestCase):
    """Grid deduplication and the point bound of the accumulated map."""

    @classmethod
    def setUpClass(cls):
        cls.directory = tempfile.mkdtemp(prefix='laserscan_extras_')
        cls.bag_path = os.path.join(cls.directory, 'chain.bag')
        lt.chain_bag(cls.bag_path, duration=1.5, record_offset=5000.0)
        cls.scans = lt.read_scans(cls.bag_path)
        cls.core = lt.reference_buffer(cls.bag_path)
        cls.expected, _ = lt.expected_accumulation(
            cls.core, 'map', cls.scans, lt.accumulation_schedule(cls.scans, 1))
        cls.collector = lt.MarkerCollector('/points')
        cls.node = lt.NodeUnderTest('laserscan_to_points.py', 'extras_under_test',
                                    ['scan:=/scan_front', '_accumulate_points:=true',
                                     '_accumulate_every_n:=1', '_voxel_size:=%g' % VOXEL,
                                     '_max_points:=%d' % MAX_POINTS])
        lt.wait_for(lambda: lt.subscribed(cls.node.name, ['/scan_front', '/tf', '/tf_static']),
                    20, 'the node to subscribe to /scan_front and tf')
        lt.wait_for(cls.collector.connected, 20, 'the node to publish /points')
        lt.play(cls.bag_path)
        lt.wait_for(lambda: len(cls.collector.markers()) >= len(cls.expected), 20,
                    'a marker per scan')
        time.sleep(0.5)
        cls.markers = cls.collector.markers()

    @classmethod
    def tearDownClass(cls):
        cls.node.stop()
        shutil.rmtree(cls.directory, ignore_errors=True)

    def test_every_scan_processed_despite_the_clock_offset(self):
        self.assertEqual(self.node.stdout_lines(), lt.startup_lines('map', True, 1))
        self.assertEqual([m.header.stamp for m in self.markers],
                         [self.scans[index].header.stamp for index, _ in self.expected])

    def test_final_map_is_deduplicated_and_bounded(self):
        # Independent reference: the first point of each free cell is kept; dropping the
        # oldest points beyond the bound frees their cells.
        kept, cells_in_order, cells, added = [], [], set(), 0
        for _, points in self.expected:
            for x, y in points:
                cell = (math.floor(x / VOXEL), math.floor(y / VOXEL))
                if cell not in cells:
                    cells.add(cell)
                    cells_in_order.append(cell)
                    kept.append((x, y))
                    added += 1
            while len(kept) > MAX_POINTS:
                kept.pop(0)
                cells.discard(cells_in_order.pop(0))
        self.assertGreater(added, MAX_POINTS, 'the bound must bite in this test')
        got = lt.marker_xy(self.markers[-1])
        self.assertEqual(got.shape, (MAX_POINTS, 2))
        np.testing.assert_allclose(got, np.array(kept), rtol=0, atol=1e-6)
        got_cells = {(math.floor(x / VOXEL), math.floor(y / VOXEL)) for x, y in got}
        self.assertEqual(len(got_cells), MAX_POINTS)

    def test_one_warning_for_the_bound(self):
        self.assertEqual(self.node.stderr_text().count('~max_points'), 1,
                         self.node.stderr_text())
        self.assertNotIn('Traceback', self.node.stderr_text())


if __name__ == '__main__':
    rospy.init_node('laserscan_extras_test')
    rostest.rosrun(lt.PACKAGE, 'laserscan_extras', TestExtras)
