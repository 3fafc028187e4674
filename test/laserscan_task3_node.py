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
import sys
import tempfile
import time
import unittest

import numpy as np
import rospy
import rostest
from visualization_msgs.msg import Marker

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import laserscan_testing as lt  # noqa: E402

NAN = float('nan')
INF = float('inf')


def _scans():
    """Return the test scans, 0.05 s apart."""
    rng = np.random.default_rng(11)
    fer_like = rng.uniform(0.0, 34.0, 1081)
    fer_like[::13] = 0.0
    fer_like[::41] = NAN
    fer_like[5::43] = INF
    fer_like[7::47] = -INF
    fer_like[9::53] = 30.0
    fer_like[11::59] = 0.04
    fer_like[3::61] = -2.0
    stage_like = rng.uniform(0.3, 8.0, 361)
    stage_like[::5] = 8.0  # Stage: no return is exactly range_max
    kinds = [
        dict(frame_id='laser', ranges=fer_like),
        dict(frame_id='laser', ranges=fer_like[::-1], angle_min=3 * math.pi / 4,
             angle_increment=-math.radians(0.25)),
        dict(frame_id='laser', ranges=fer_like, range_min=0.0),
        dict(frame_id='base_laser_link', ranges=stage_like, angle_min=-math.pi / 2,
             angle_increment=math.pi / 360, range_min=0.0, range_max=8.0),
        dict(frame_id='/laser', ranges=fer_like[:100]),  # shorter than angle_max says
        dict(frame_id='laser', ranges=[]),
        dict(frame_id='laser', ranges=fer_like[:50], angle_increment=NAN),
        dict(frame_id='laser', ranges=fer_like[:50], angle_min=INF),
        dict(frame_id='laser', ranges=[NAN] * 20 + [INF] * 20),
    ]
    scans = []
    for index, kind in enumerate(kinds):
        ranges = kind.pop('ranges')
        scan = lt.make_scan(100.0 + 0.05 * index, ranges=ranges, **kind)
        if index == 4:
            scan.angle_max = scan.angle_min + 1080 * scan.angle_increment
        scans.append(scan)
    return scans


class TestTask3Node(unittest.TestCase):
    """The Task 3 node against independent projections."""

    @classmethod
    def setUpClass(cls):
        cls.directory = tempfile.mkdtemp(prefix='laserscan_task3_')
        cls.bag_path = os.path.join(cls.directory, 'scans.bag')
        lt.write_bag(cls.bag_path, [], [], _scans())
        cls.scans = lt.read_scans(cls.bag_path)
        cls.collector = lt.MarkerCollector('/points')
        cls.node = lt.NodeUnderTest('laserscan_to_points_task3.py', 'task3_under_test',
                                    ['scan:=/scan_front'])
        lt.wait_for(lambda: lt.subscribed(cls.node.name, ['/scan_front']), 20,
                    'the node to subscribe to /scan_front')
        lt.wait_for(cls.collector.connected, 20, 'the node to publish /points')
        lt.play(cls.bag_path)
        lt.wait_for(lambda: len(cls.collector.markers()) >= len(cls.scans), 20,
                    'one marker per scan')
        time.sleep(0.5)  # wall clock: let late extra markers (a defect) arrive too
        cls.markers = cls.collector.markers()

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
            expected = lt.reference_projection(scan)
            got = lt.marker_xy(marker)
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
            drawn = lt.laser_geometry_projection(scan)
            if scan.range_min == 0.0:
                # laser_geometry keeps r == 0 when range_min is 0 (a point on the laser);
                # the assignment drops no-return zeros (Task 4 c), SPEC_NOTES.md).
                drawn = drawn[np.hypot(drawn[:, 0], drawn[:, 1]) > 0.0]
            got = lt.marker_xy(marker)
            self.assertEqual(got.shape, drawn.shape, 'scan %d' % index)
            np.testing.assert_allclose(got, drawn, rtol=0, atol=1e-5,
                                       err_msg='scan %d' % index)
            compared += got.shape[0]
        self.assertGreater(compared, 2000)

    def test_node_survives_every_scan(self):
        self.assertTrue(self.node.alive(), 'the node died; stderr:\n%s'
                        % self.node.stderr_text())
        self.assertNotIn('Traceback', self.node.stderr_text())
        self.assertNotIn('Traceback', '\n'.join(self.node.stdout_lines()))


if __name__ == '__main__':
    rospy.init_node('laserscan_task3_test')
    rostest.rosrun(lt.PACKAGE, 'laserscan_task3', TestTask3Node)
