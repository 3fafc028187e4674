#!/usr/bin/env python3
"""rostest: laserscan_to_points_task3.py draws exactly the points of each scan (Task 3).

A bag written here holds scans of every awkward kind (no-return zeros, NaN and +-inf,
ranges at and beyond range_max or below range_min, a negative angle_increment, ranges
that disagree with angle_max, an empty scan, non-finite angles, a frame id with a leading
'/'). It is played with --clock to the node under test, remapped scan:=/scan_front. Each
scan must give one POINTS marker on /points with the scan's header and exactly the points
of an independent per-beam projection, which are also the points laser_geometry (the
rule of RViz's LaserScan display) makes.
"""
import math
import os
import shutil
import tempfile
import unittest

import numpy as np
import rospy
import rostest
from visualization_msgs.msg import Marker

from lab3_testing import bags, graph, references, scenarios
from lab3_testing.collectors import Collector
from lab3_testing.paths import PACKAGE
from lab3_testing.processes import TRACEBACK, NodeUnderTest
from lab3_testing.waiting import wait_for


class TestTask3Node(unittest.TestCase):
    """The Task 3 node against independent projections."""

    @classmethod
    def setUpClass(cls):
        cls.directory = tempfile.mkdtemp(prefix='laserscan_task3_')
        cls.bag_path = os.path.join(cls.directory, 'scans.bag')
        bags.write_bag(cls.bag_path, scans=scenarios.awkward_scans())
        cls.scans = bags.read_scans(cls.bag_path)
        cls.collector = Collector('/points', Marker)
        cls.node = NodeUnderTest('laserscan_to_points_task3.py', 'task3_under_test',
                                 remaps={'scan': '/scan_front'})
        graph.wait_for_subscriptions([cls.node.name], ['/scan_front'])
        wait_for(cls.collector.connected, 'the node to publish /points')
        bags.play(cls.bag_path)
        # The node answers scans in order: once the last scan's marker is here, every
        # marker of the earlier scans (and any extra one, a defect) is here too.
        last = cls.scans[-1].header.stamp
        wait_for(lambda: last in cls.collector.stamps(), 'the marker of the last scan')
        cls.markers = cls.collector.messages()

    @classmethod
    def tearDownClass(cls):
        cls.alive_at_end = cls.node.alive()
        cls.node.stop()
        shutil.rmtree(cls.directory, ignore_errors=True)

    def test_one_marker_per_scan_with_the_scan_header(self):
        self.assertEqual(len(self.markers), len(self.scans))
        for marker, scan in zip(self.markers, self.scans):
            self.assertEqual(marker.header.frame_id, scan.header.frame_id)
            self.assertEqual(marker.header.stamp, scan.header.stamp)
            self.assertEqual(marker.type, Marker.POINTS)
            self.assertEqual(marker.action, Marker.ADD)
            self.assertEqual(marker.pose.orientation.w, 1.0)
            self.assertEqual(marker.color.a, 1.0)
            self.assertGreater(marker.scale.x, 0.0)
            self.assertGreater(marker.scale.y, 0.0)

    def test_points_equal_an_independent_projection(self):
        for index, (marker, scan) in enumerate(zip(self.markers, self.scans)):
            expected = references.reference_projection(scan)
            got = references.marker_xy(marker)
            self.assertEqual(got.shape, expected.shape, 'scan %d' % index)
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9,
                                       err_msg='scan %d' % index)
            self.assertTrue(all(p.z == 0.0 for p in marker.points))

    def test_points_equal_what_rviz_laserscan_display_draws(self):
        compared = 0
        for index, (marker, scan) in enumerate(zip(self.markers, self.scans)):
            if not (math.isfinite(scan.angle_min) and math.isfinite(scan.angle_increment)):
                self.assertEqual(len(marker.points), 0, 'scan %d' % index)
                continue
            drawn = references.laser_geometry_projection(scan)
            if scan.range_min == 0.0:
                # laser_geometry keeps r == 0 when range_min is 0 (a point on the laser);
                # the assignment drops no-return zeros (Task 4 c)).
                drawn = drawn[np.hypot(drawn[:, 0], drawn[:, 1]) > 0.0]
            got = references.marker_xy(marker)
            self.assertEqual(got.shape, drawn.shape, 'scan %d' % index)
            np.testing.assert_allclose(got, drawn, rtol=0, atol=1e-5,
                                       err_msg='scan %d' % index)
            compared += got.shape[0]
        self.assertGreater(compared, 2000)

    def test_node_survives_every_scan(self):
        self.assertTrue(self.node.alive(), 'the node died; stderr:\n%s'
                        % self.node.stderr_text())
        self.assertNotIn(TRACEBACK, self.node.stderr_text())
        self.assertNotIn(TRACEBACK, self.node.stdout_text())


if __name__ == '__main__':
    rospy.init_node('laserscan_task3_test')
    rostest.rosrun(PACKAGE, 'laserscan_task3', TestTask3Node)
