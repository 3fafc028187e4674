#!/usr/bin/env python3
"""rostest: laserscan_to_points.py accumulates a map as Task 4 e) and g) describe.

The node runs with accumulate_points true, accumulate_every_n 3 and the fixed frame
given as '/map' (tf1 style). The bag written here has the tf chain of the Task 4 test,
its /tf in the old tf/tfMessage type, and a robot that stands still for its first second
(identical poses). Asserted: the 1st, 4th, 7th ... scans are processed, except those whose
pose equals the previously processed scan's; each marker is the previous one plus exactly
the new scan's points (tf2 reference, 1e-6 m). The bag is then played again: the restart
message is printed once and the map starts over from the second scan of the new playback.
"""
import os
import shutil
import sys
import tempfile
import time
import unittest

import numpy as np
import rospy
import rostest
import tf.msg

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import laserscan_testing as lt  # noqa: E402

EVERY_N = 3
RESTART_LINE = 'Timestamp has jumped backwards. Clearing the buffer.'


class TestAccumulation(unittest.TestCase):
    """Accumulation, identical-pose skipping and the restart of the playback."""

    @classmethod
    def setUpClass(cls):
        cls.directory = tempfile.mkdtemp(prefix='laserscan_accumulate_')
        cls.bag_path = os.path.join(cls.directory, 'chain.bag')
        lt.chain_bag(cls.bag_path, duration=2.5, still=1.0, tf_class=tf.msg.tfMessage)
        cls.scans = lt.read_scans(cls.bag_path)
        cls.core = lt.reference_buffer(cls.bag_path)
        cls.expected, cls.poses = lt.expected_accumulation(
            cls.core, 'map', cls.scans, lt.accumulation_schedule(cls.scans, EVERY_N))
        cls.collector = lt.MarkerCollector('/points')
        cls.node = lt.NodeUnderTest('laserscan_to_points.py', 'accumulate_under_test',
                                    ['scan:=/scan_front', '_accumulate_points:=true',
                                     '_accumulate_every_n:=%d' % EVERY_N,
                                     '_fixed_frame_id:=/map'])
        lt.wait_for(lambda: lt.subscribed(cls.node.name, ['/scan_front', '/tf', '/tf_static']),
                    20, 'the node to subscribe to /scan_front and tf')
        lt.wait_for(cls.collector.connected, 20, 'the node to publish /points')
        lt.play(cls.bag_path)
        lt.wait_for(lambda: len(cls.collector.markers()) >= len(cls.expected), 20,
                    'a marker per processed scan')
        time.sleep(0.5)  # wall clock: let late extra markers (a defect) arrive too
        cls.first_play = cls.collector.markers()
        cls.first_stdout = cls.node.stdout_lines()
        cls.collector.clear()
        lt.play(cls.bag_path)
        lt.wait_for(lambda: any(m.header.stamp == cls.scans[-1].header.stamp
                                for m in cls.collector.markers())
                    or len(cls.collector.markers()) >= len(cls.expected), 20,
                    'the second playback to be mapped')
        time.sleep(0.5)
        cls.second_play = cls.collector.markers()
        cls.second_stdout = cls.node.stdout_lines()[len(cls.first_stdout):]

    @classmethod
    def tearDownClass(cls):
        cls.node.stop()
        shutil.rmtree(cls.directory, ignore_errors=True)

    def assert_map_grows_by_one_scan(self, markers, expected):
        """Each marker is the previous one plus the next expected scan's points."""
        self.assertEqual([m.header.stamp for m in markers],
                         [self.scans[index].header.stamp for index, _ in expected])
        points = np.empty((0, 2))
        for marker, (index, scan_points) in zip(markers, expected):
            points = np.vstack((points, scan_points))
            self.assertEqual(marker.header.frame_id, 'map')
            got = lt.marker_xy(marker)
            self.assertEqual(got.shape, points.shape, 'scan %d' % index)
            np.testing.assert_allclose(got, points, rtol=0, atol=1e-6,
                                       err_msg='scan %d' % index)

    def test_startup_lines(self):
        self.assertEqual(self.first_stdout, lt.startup_lines('/map', True, EVERY_N))

    def test_every_nth_scan_is_accumulated(self):
        self.assert_map_grows_by_one_scan(self.first_play, self.expected)

    def test_identical_poses_are_skipped(self):
        schedule = lt.accumulation_schedule(self.scans, EVERY_N)
        skipped = [i for i in schedule if i not in dict(self.expected)]
        # The robot stands still for 1 s: 1 processed, then about 11 skipped.
        self.assertGreaterEqual(len(skipped), 8)
        self.assertTrue(all(self.poses[i] == self.poses[0] for i in skipped))
        self.assertEqual(len(self.first_play), len(schedule) - len(skipped))

    def test_restart_prints_and_starts_the_map_over(self):
        self.assertEqual(self.second_stdout[:1], [RESTART_LINE])
        self.assertNotIn(RESTART_LINE, self.second_stdout[1:])
        tf_errors = [line for line in self.second_stdout[1:] if line.startswith('Tf exception: ')]
        self.assertEqual(len(tf_errors), len(self.second_stdout) - 1, self.second_stdout)
        # The first scan of the new playback is the one that reveals the jump; counting
        # starts over with the next one. Right after tf_buffer.clear() a lookup may lack
        # the transform just before its stamp: such scans print 'Tf exception:'.
        stamps = [m.header.stamp for m in self.second_play]
        processed, previous, unexplained = [], None, 0
        for index in lt.accumulation_schedule(self.scans, EVERY_N, first=1):
            points, pose = lt.reference_fixed_points(self.core, 'map', self.scans[index])
            if self.scans[index].header.stamp in stamps:
                self.assertNotEqual(pose, previous)
                processed.append((index, points))
                previous = pose
            elif pose != previous:
                unexplained += 1
        self.assertEqual(unexplained, len(tf_errors))
        self.assertGreater(len(processed), len(self.expected) - 3)
        self.assert_map_grows_by_one_scan(self.second_play, processed)

    def test_node_alive_without_traceback(self):
        self.assertTrue(self.node.alive(), self.node.stderr_text())
        self.assertNotIn('Traceback', self.node.stderr_text())


if __name__ == '__main__':
    rospy.init_node('laserscan_accumulate_test')
    rostest.rosrun(lt.PACKAGE, 'laserscan_accumulate', TestAccumulation)
