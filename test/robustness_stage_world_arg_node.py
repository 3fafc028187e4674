#!/usr/bin/env python3
"""rostest: stage_sim.py takes the world file as its argument, as stageros does.

``rosrun stage_ros stageros my.world`` is how the course runs Stage; the stand-in given the
same command line must simulate my.world, not its default world. Checked on a written
world whose laser (271 beams, 8 m) differs from the default's, with stageros's -g option,
and a ~world parameter naming another world (the argument wins). A bad option ends the
simulator with one line and a non-zero status.
"""
import os
import subprocess
import sys
import tempfile
import unittest

import rospy
import rostest
from sensor_msgs.msg import LaserScan

from lab3_testing import paths, stage_world
from lab3_testing.collectors import Collector
from lab3_testing.processes import TRACEBACK, ChildProcess
from lab3_testing.waiting import wait_for

SIMULATOR = paths.script('stage_sim.py')


class TestWorldArgument(unittest.TestCase):
    """The world file on the command line is the world simulated."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('robustness_stage_world_arg_test')
        cls.workdir = tempfile.TemporaryDirectory(prefix='lab3_stage_arg_')
        cls.world_path = stage_world.write_test_world(cls.workdir.name, samples=271)
        other = os.path.join(cls.workdir.name, 'other')
        os.mkdir(other)
        cls.other_world = stage_world.write_test_world(other, range_max=4.0, samples=91)
        cls.scans = Collector('base_scan', LaserScan)
        cls.sim = ChildProcess([sys.executable, SIMULATOR, '-g', cls.world_path,
                                '_world:=%s' % cls.other_world, '_speedup:=5'])
        wait_for(lambda: cls.scans.count() or not cls.sim.alive(),
                 'a scan from stage_sim.py')

    @classmethod
    def tearDownClass(cls):
        cls.sim.stop()
        cls.workdir.cleanup()

    def test_the_argument_world_is_simulated(self):
        self.assertTrue(self.scans.count(), 'no scan from stage_sim.py:\n' + self.sim.describe())
        scan = self.scans.messages()[0]
        self.assertEqual(len(scan.ranges), 271)
        self.assertAlmostEqual(scan.range_max, 8.0)

    def test_an_unknown_option_is_one_line_and_a_failure(self):
        result = subprocess.run([sys.executable, SIMULATOR, '--bogus', self.world_path,
                                 '__name:=stage_bad'],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=30,
                                universal_newlines=True)
        self.assertNotEqual(result.returncode, 0)
        self.assertIn('unknown option --bogus', result.stderr)
        self.assertNotIn(TRACEBACK, result.stderr)


if __name__ == '__main__':
    rostest.rosrun(paths.PACKAGE, 'robustness_stage_world_arg', TestWorldArgument)
