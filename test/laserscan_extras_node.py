#!/usr/bin/env python3
"""rostest: laserscan_to_points.py's extras ~voxel_size and ~max_points, on a bag whose
stamps are far from its record times.

The node accumulates every scan (accumulate_every_n 1) with a 0.5 m grid and a bound of
1500 points. The bag's record times (the clock of the playback) are 5000 s after the
stamps of its messages, as in bags recorded with a sensor clock of its own. The final map
must be what an independent set-of-cells deduplication of the tf2 reference points gives
(of every scan but those whose lookup timed out, each with its 'Tf exception:' line), cut
to the newest 1500 points, with exactly one warning about the bound.
"""
import math
import unittest

import numpy as np
import rospy
import rostest

from lab3_testing import bags, contract, references
from lab3_testing.laser_runs import ChainBagRun, answered
from lab3_testing.paths import PACKAGE
from lab3_testing.processes import TRACEBACK

VOXEL = 0.5
MAX_POINTS = 1500


class TestExtras(ChainBagRun, unittest.TestCase):
    """Grid deduplication and the point bound of the accumulated map."""

    @classmethod
    def setUpClass(cls):
        cls.set_up('laserscan_extras_', 'extras_under_test',
                   {'accumulate_points': True, 'accumulate_every_n': 1, 'voxel_size': VOXEL,
                    'max_points': MAX_POINTS},
                   duration=1.5, record_offset=5000.0)
        bags.play(cls.bag_path)
        last = cls.scans[-1].header.stamp
        cls.clock.run_until(
            lambda: answered(cls.collector, cls.node.stdout_lines(), last, cls.scans),
            'the last scan to be answered', start=bags.bag_span(cls.bag_path)[1])
        cls.markers = cls.collector.messages()
        schedule = contract.ScheduledScans(cls.reference, 'map', cls.scans,
                                           range(len(cls.scans)))
        cls.processed, cls.failed = schedule.account(
            [m.header.stamp for m in cls.markers],
            contract.tf_exception_lines(cls.node.stdout_lines()))

    def test_every_scan_processed_despite_the_clock_offset(self):
        startup = contract.laser_startup_lines('map', True, 1)
        self.assertEqual(contract.output_problems(self.node.stdout_lines(), startup,
                                                  allowed=()), [])
        print('%d scans mapped, %d lookups timed out' % (len(self.processed), len(self.failed)))
        self.assertEqual([m.header.stamp for m in self.markers],
                         [self.scans[index].header.stamp for index, _ in self.processed])
        self.assertGreater(len(self.processed), 0.8 * len(self.scans))

    def test_final_map_is_deduplicated_and_bounded(self):
        # Independent reference: the first point of each free cell is kept; dropping the
        # oldest points beyond the bound frees their cells.
        kept, cells_in_order, cells, added = [], [], set(), 0
        for _, points in self.processed:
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
        got = references.marker_xy(self.markers[-1])
        self.assertEqual(got.shape, (MAX_POINTS, 2))
        np.testing.assert_allclose(got, np.array(kept), rtol=0, atol=1e-6)
        got_cells = {(math.floor(x / VOXEL), math.floor(y / VOXEL)) for x, y in got}
        self.assertEqual(len(got_cells), MAX_POINTS)

    def test_one_warning_for_the_bound(self):
        self.assertEqual(self.node.stderr_text().count('~max_points'), 1,
                         self.node.stderr_text())
        self.assertNotIn(TRACEBACK, self.node.stderr_text())


if __name__ == '__main__':
    rospy.init_node('laserscan_extras_test')
    rostest.rosrun(PACKAGE, 'laserscan_extras', TestExtras)
