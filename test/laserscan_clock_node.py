#!/usr/bin/env python3
"""rostest: laserscan_to_points.py answers a scan whose lookup the clock interrupted.

tf2's lookup waits for the transform on ROS time; when /clock moves backwards during that
wait (a replay that loops, two /clock publishers a few ms apart), rospy ends the wait with
ROSTimeMovedBackwardsException. The node must still answer the scan: its marker or its
'Tf exception:' line, never silence. The test is the only /clock here. First a scan comes
whose transform is not there yet, so its lookup waits (the clock stands still); the clock
steps back 10 ms (tf2_ros's listener empties its buffer then); then the transforms come
again and the clock goes on: the scan gets its marker, equal to tf2's reference. A scan
whose transform is there goes just before it: its marker shows that the node has taken
the waiting scan. Then a scan whose transform never comes while the clock steps back
again and again: it gets one 'Tf exception:' line (naming its stamp, where tf2's message
names one), and the node runs on without a traceback. Last, a jump back of 5 s (a replay
starting over) while a lookup waits: one line at once, naming the scan's stamp.
"""
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker

from lab3_testing import bags, contract, references
from lab3_testing.collectors import Collector, SimClock
from lab3_testing.laser_runs import assert_alive_without_traceback, start_node
from lab3_testing.paths import PACKAGE
from lab3_testing.waiting import wait_for

START = 100.0
RANGES = [1.0, 2.0, float('nan'), 3.5, 0.0, 4.0]
SETTLE_STEPS = 100


def scan_at(stamp):
    return bags.make_scan(stamp, 'laser', RANGES, angle_min=-0.5, angle_increment=0.2)


class TestClockBackwards(unittest.TestCase):
    """A lookup that the clock interrupts is asked again."""

    @classmethod
    def setUpClass(cls):
        cls.clock = rospy.Publisher('/clock', Clock, queue_size=100)
        cls.scan_publisher = rospy.Publisher('/scan_front', LaserScan, queue_size=10)
        cls.tf_publisher = rospy.Publisher('/tf', TFMessage, queue_size=10)
        cls.markers = Collector('/points', Marker)
        cls.node = start_node('clock_backwards')
        wait_for(lambda: (cls.markers.connected()
                          and cls.scan_publisher.get_num_connections() >= 1
                          and cls.tf_publisher.get_num_connections() >= 1
                          and cls.clock.get_num_connections() >= 2),
                 'the node and the test to connect')
        cls.set_clock(START)
        early = [bags.make_transform(stamp, 'map', 'laser', 1.0 + stamp - START, 2.0, 0.0,
                                     0.3 + stamp - START) for stamp in (START, START + 0.04)]
        late = [bags.make_transform(START + 0.1, 'map', 'laser', 1.1, 2.0, 0.0, 0.4)]
        cls.reference = tf2_ros.Buffer(cache_time=rospy.Duration(1e6), debug=False)
        for transform in early + late:
            cls.reference.set_transform(transform, 'reference')
        cls.tf_publisher.publish(TFMessage(transforms=early))
        # 1. One step back while the lookup waits; the transform comes after it.
        cls.first = scan_at(START + 0.05)
        cls.interrupt(scan_at(START + 0.02), cls.first, [START - 0.01])
        # tf2_ros's listener empties its buffer when the clock moves backwards.
        cls.tf_publisher.publish(TFMessage(transforms=early + late))
        # Slowly (1 ms of ROS time a poll): the retried lookup's 0.2 s must leave the
        # transforms, published just now on their own connection, time to arrive.
        SimClock().run_until(lambda: cls.markers.count() >= 2 or cls.lines(),
                             'the first scan answered', start=START, step=0.001)
        cls.first_lines = cls.lines()
        # 2. Steps back again and again, and the transform never comes.
        cls.second = scan_at(START + 1.0)
        back = START + 0.5
        cls.set_clock(back)
        cls.interrupt(scan_at(START + 0.08), cls.second,
                      [back - 0.01 * step for step in range(1, 11)])
        SimClock().run_until(cls.lines, 'the second scan answered', start=back)
        cls.second_lines = cls.lines()
        # 3. A jump back of seconds (a replay starting over) while a lookup waits. (Its
        # scans are later than the second's: an earlier stamp is the node's restart rule.)
        cls.tf_publisher.publish(TFMessage(transforms=[
            bags.make_transform(stamp, 'map', 'laser', 1.5, 2.0, 0.0, 0.5)
            for stamp in (START + 1.5, START + 1.6)]))
        cls.third = scan_at(START + 2.0)
        cls.set_clock(START + 1.6)
        cls.interrupt(scan_at(START + 1.55), cls.third, [START - 3.4])
        SimClock().run_until(lambda: len(cls.lines()) > len(cls.second_lines),
                             'the third scan answered', start=START - 3.4)

    @classmethod
    def set_clock(cls, seconds):
        """Publish the clock and wait until the test's own ROS time shows it."""
        cls.clock.publish(Clock(clock=rospy.Time.from_sec(seconds)))
        wait_for(lambda: abs(rospy.get_rostime().to_sec() - seconds) < 1e-6,
                 'ROS time %.2f' % seconds)

    @classmethod
    def interrupt(cls, ready, waiting, clocks):
        """Publish the scans ``ready`` (its transform is there) and ``waiting`` (its is
        not); once the node has had ample time to take ``waiting`` into its lookup, step
        the clock through ``clocks``.

        The node takes its scans one after the other: once its marker of ``ready`` has
        come, it reads ``waiting`` next and waits in its lookup. The clock creeps on by
        1 ms a poll meanwhile: until that marker comes (a lookup that began before its
        transform came waits for the clock to move: tf2 polls with 2 ms sleeps of ROS
        time), then SETTLE_STEPS more (1 s of wall time or more). That is 0.1 s of ROS
        time, and some ms more while the marker was on its way: within the 0.2 s that
        ``waiting`` may wait, so it still waits after them.
        """
        count = cls.markers.count()
        cls.scan_publisher.publish(ready)
        cls.scan_publisher.publish(waiting)
        now = [rospy.get_rostime()]
        settled = [0]

        def creep(step):
            now[0] += step
            cls.clock.publish(Clock(clock=now[0]))

        def ready_answered():
            if cls.markers.count() > count:
                return True
            creep(rospy.Duration(0, 1000000))
            return False

        def settled_in_lookup():
            settled[0] += 1
            creep(rospy.Duration(0, 1000000))
            return settled[0] >= SETTLE_STEPS
        wait_for(ready_answered, 'the marker of the scan before')
        wait_for(settled_in_lookup, 'the clock to creep on', interval=0.01)
        for seconds in clocks:
            cls.set_clock(seconds)

    @classmethod
    def lines(cls):
        return contract.tf_exception_lines(cls.node.stdout_lines())

    @classmethod
    def tearDownClass(cls):
        cls.node.stop()

    def test_an_interrupted_lookup_is_asked_again(self):
        self.assertEqual(self.first_lines, [])
        markers = self.markers.messages()
        self.assertGreaterEqual(len(markers), 2)
        self.assertEqual(markers[1].header.stamp, self.first.header.stamp)
        reference, _ = references.reference_fixed_points(self.reference, 'map', self.first)
        np.testing.assert_allclose(references.marker_xy(markers[1]), reference, rtol=0,
                                   atol=1e-6)

    def test_a_lookup_interrupted_again_and_again_gets_its_line(self):
        lines = self.second_lines
        self.assertEqual(len(lines), 1, lines)
        # Each step back empties the listener's buffer too: tf2's answer to a lookup that
        # ends after that is "frame does not exist", which names no stamp.
        stamp = contract.requested_stamp(lines[0])
        if stamp is not None:
            self.assertTrue(contract.stamp_in(self.second.header.stamp, [stamp]), lines)
        self.assertEqual(self.markers.count(), 4)
        assert_alive_without_traceback(self, self.node)
        self.assertEqual(contract.output_problems(self.node.stdout_lines(),
                                                  contract.laser_startup_lines(), allowed=()),
                         [])

    def test_a_replay_starting_over_ends_the_lookup_with_a_line_naming_the_scan(self):
        lines = self.lines()[len(self.second_lines):]
        self.assertEqual(len(lines), 1, lines)
        self.assertRegex(lines[0], r'ROS time moved backwards by 5\.\d{3} s \(the replay '
                                   r'restarted\)$')
        self.assertTrue(contract.stamp_in(self.third.header.stamp,
                                          [contract.requested_stamp(lines[0])]), lines)


if __name__ == '__main__':
    rospy.init_node('laserscan_clock_test')
    rostest.rosrun(PACKAGE, 'laserscan_clock', TestClockBackwards)
