#!/usr/bin/env python3
"""rostest: stage_sim.py takes the world file as its argument, as stageros does.

``rosrun stage_ros stageros my.world`` is how the course runs Stage; the stand-in given the
same command line must simulate my.world, not its default world. Checked on a written
world whose laser (271 beams, 8 m) differs from the default's, with stageros's -g option,
and a ~world parameter naming another world (the argument wins). A bad option ends the
simulator with one line and a non-zero status.
"""
import os
import signal
import subprocess
import sys
import tempfile
import time
import unittest

import rospy
import rostest
from sensor_msgs.msg import LaserScan

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import stage_testworld  # noqa: E402

SIMULATOR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                         'scripts', 'stage_sim.py')


class TestWorldArgument(unittest.TestCase):
    """The world file on the command line is the world simulated."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('robustness_stage_world_arg_test')
        cls.workdir = tempfile.TemporaryDirectory(prefix='lab3_stage_arg_')
        cls.world_path = stage_testworld.write_test_world(cls.workdir.name, samples=271)
        other = os.path.join(cls.workdir.name, 'other')
        os.mkdir(other)
        cls.other_world = stage_testworld.write_test_world(other, range_max=4.0, samples=91)
        cls.scans = []
        cls.subscriber = rospy.Subscriber('base_scan', LaserScan, cls.scans.append)
        cls.sim = subprocess.Popen(
            [sys.executable, SIMULATOR, '-g', cls.world_path, '_world:=%s' % cls.other_world,
             '_speedup:=5'], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 30.0
        while not cls.scans and time.monotonic() < deadline and cls.sim.poll() is None:
            time.sleep(0.1)

    @classmethod
    def tearDownClass(cls):
        cls.sim.send_signal(signal.SIGINT)
        try:
            cls.sim.wait(10.0)
        except subprocess.TimeoutExpired:
            cls.sim.kill()
        cls.workdir.cleanup()

    def test_the_argument_world_is_simulated(self):
        self.assertTrue(self.scans, 'no scan from stage_sim.py within 30 s (exit status %r)'
                        % self.sim.poll())
        scan = self.scans[0]
        self.assertEqual(len(scan.ranges), 271)
        self.assertAlmostEqual(scan.range_max, 8.0)

    def test_an_unknown_option_is_one_line_and_a_failure(self):
        result = subprocess.run([sys.executable, SIMULATOR, '--bogus', self.world_path,
                                 '__name:=stage_bad'],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=30,
                                universal_newlines=True)
        self.assertNotEqual(result.returncode, 0)
        self.assertIn('unknown option --bogus', result.stderr)
        self.assertNotIn('Traceback', result.stderr)


if __name__ == '__main__':
    rostest.rosrun('lab3_0036465831', 'robustness_stage_world_arg', TestWorldArgument)
