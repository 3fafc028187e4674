#!/usr/bin/env python3
"""rostest: scripts/stage_sim.py driven like the real stageros was, against its recordings.

For each reference world (willow-erratic, simple_rps, open_field: see
test/lab3_testing/stage_recordings.py) the test starts the simulator headless and in
lockstep with its driver (``~lockstep``: each step waits for the driver's answer to the
last /clock and for the commands it counted), waits until the simulator has connected to
every subscription of the test and to its cmd_vel, then sends one Twist per /clock from the
recordings' script (leaving out the first one where the recording lost it), calls
reset_positions at t = 26 s and stops at t = 30 s. It answers a /clock once every message
of that step has arrived, so no step is lost, and no command is late however busy the
machine (the recordings' own driver kept up with a paced 1x Stage). Its run starts on
another clock than the recording's; its step s is compared with the recording's step
s - shift.

Checked, per world: the start pose (the world file's, in odom = Stage's world frame), the
poses and twists along the script at every step against the recording (within 5 cm and
0.02 rad; the commanded twists equal), and every step against Stage (the library, whose
runs equal the recordings) fed the commands the run received; odometry and tf one step
behind the ground truth, the watchdog stopping the robot after the last command, the stall
(no motion while /odom's twist shows a command), the pose after reset, header.seq, the scan
fields and the first scan's ranges against the real first scan (at least 97 % within 5 cm).
"""
import json
import math
import sys
import threading
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from std_msgs.msg import UInt32
from std_srvs.srv import Empty
from tf2_msgs.msg import TFMessage

from lab3_0036465831.geometry import yaw_from_quaternion
from lab3_0036465831.standins.stage.world import load_world

from lab3_testing import paths
from lab3_testing.processes import ChildProcess
from lab3_testing.stage_motion import Unscanned
from lab3_testing.stage_recordings import (END_AFTER, RESET_AFTER, RUNS, available,
                                           read_recording, script, step_number)
from lab3_testing.waiting import DEFAULT_TIMEOUT, wait_for

PACKAGE = 'lab3_0036465831'
SIMULATOR = paths.script('stage_sim.py')
DEADLINE = 400.0   # wall seconds a run may take on a loaded machine
# The topics (and the last of a step's three transforms) a step publishes before its clock.
STEP_MESSAGES = ('/odom', '/base_pose_ground_truth', '/base_scan', 'base_footprint')


def pose_of(msg):
    pose = msg.pose.pose
    return (pose.position.x, pose.position.y,
            yaw_from_quaternion(pose.orientation.z, pose.orientation.w))


class ScriptedRun:
    """One simulator run on a world: the driver, and every message it published."""

    def __init__(self, name):
        self.name = name
        self.run = RUNS[name]
        self.changed = threading.Condition()
        self.messages = {}
        self.first_clock = None
        self.clocks = 0
        self.sent = []
        self.reset_clock = None
        self.failure = None
        self.subscribers = [
            rospy.Subscriber('odom', Odometry, self.keep, callback_args='/odom',
                             queue_size=1000),
            rospy.Subscriber('base_pose_ground_truth', Odometry, self.keep,
                             callback_args='/base_pose_ground_truth', queue_size=1000),
            rospy.Subscriber('base_scan', LaserScan, self.keep, callback_args='/base_scan',
                             queue_size=1000),
            rospy.Subscriber('/tf', TFMessage, self.keep_tf, queue_size=3000),
            rospy.Subscriber('/clock', Clock, self.drive, queue_size=10)]
        self.publisher = rospy.Publisher('cmd_vel', Twist, queue_size=10)
        # Latched: the ready answer reaches the simulator however late it connects.
        self.answers = rospy.Publisher('lockstep_ack', UInt32, queue_size=10, latch=True)
        self.process = ChildProcess([sys.executable, SIMULATOR, '-g', self.run.world,
                                     '_lockstep:=true'])
        try:
            wait_for(self.connected, 'the simulator to connect to the test', DEADLINE)
            self.answers.publish(UInt32(0))   # ready: the first step may come
            wait_for(lambda: self.done or self.failure,
                     'the run to reach t = %g s' % END_AFTER, DEADLINE)
        except AssertionError as err:
            self.failure = self.failure or str(err)
        for subscriber in self.subscribers:
            subscriber.unregister()
        self.process.stop()
        self.publisher.unregister()
        self.answers.unregister()
        if self.failure:
            self.failure += '\n' + self.process.describe()

    @property
    def finished(self):
        return self.done and not self.failure

    def connected(self):
        """Whether the simulator publishes to every subscription and listens to cmd_vel."""
        return all(subscriber.get_num_connections() for subscriber in self.subscribers) \
            and self.publisher.get_num_connections()

    @property
    def done(self):
        with self.changed:
            return self.first_clock is not None and \
                self.clocks > step_number(END_AFTER) and self.reset_clock is not None

    def keep(self, msg, topic):
        with self.changed:
            self.messages[(topic, step_number(msg.header.stamp.to_sec()))] = msg
            self.changed.notify_all()

    def keep_tf(self, msg):
        with self.changed:
            for transform in msg.transforms:
                key = (transform.child_frame_id, step_number(transform.header.stamp.to_sec()))
                self.messages.setdefault(key, []).append(transform)
            self.changed.notify_all()

    def drive(self, msg):
        """One Twist per /clock, as the recordings' driver; the reset at t = 26 s; then the
        answer that lets the simulator take its next step."""
        clock = step_number(msg.clock.to_sec())
        with self.changed:
            if self.first_clock is None:
                self.first_clock = clock
            since = clock - self.first_clock
            self.clocks = since
        command = script(since / 10.0)
        if command is not None and not (self.run.lost_first and since == 0):
            twist = Twist()
            twist.linear.x, twist.angular.z = command
            self.publisher.publish(twist)
            self.sent.append(clock)
        if since == step_number(RESET_AFTER) and self.reset_clock is None:
            rospy.ServiceProxy('reset_positions', Empty)()
            with self.changed:
                self.reset_clock = clock
        if self.done:
            return   # the simulator waits until it is stopped
        # Every message of the step first: the simulator's publishers then never queue
        # more than one step, and the run holds every step.
        with self.changed:
            arrived = self.changed.wait_for(
                lambda: all((key, clock) in self.messages for key in STEP_MESSAGES),
                DEFAULT_TIMEOUT)
            if not arrived:
                self.failure = 'step %d: only %s of its messages arrived' % (clock, [
                    key for key in STEP_MESSAGES if (key, clock) in self.messages])
                return
        self.answers.publish(UInt32(len(self.sent)))

    def topic(self, name):
        return {step: msg for (topic, step), msg in self.messages.items() if topic == name}


class TestStageAgainstRecordings(unittest.TestCase):
    """One scripted run per world; each test reads a part of what they published."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('stage_reference_test')
        cls.runs = {name: ScriptedRun(name) for name in sorted(RUNS) if available(name)}
        cls.recordings = {name: read_recording(name) for name in cls.runs}

    def check(self, name, check):
        """Run ``check(name, run, recording)`` on one world's run."""
        if name not in self.runs:
            self.skipTest('the reference recording of %s (../shared/data/real) is absent'
                          % name)
        run = self.runs[name]
        self.assertTrue(run.finished, '%s: the run did not reach t = 30 s: %s'
                        % (name, run.failure))
        check(name, run, self.recordings[name])

    def shift(self, name, run):
        """Our step number minus the recording's for the same moment of the script."""
        return run.first_clock - step_number(RUNS[name].first_clock)

    def _start_pose_is_the_world_pose_in_odom(self, name, run, recorded):
        start = load_world(RUNS[name].world).robot.pose
        odoms = run.topic('/odom')
        first = odoms[min(odoms)]
        self.assertEqual(pose_of(first)[:2], (start.x, start.y), name)
        self.assertAlmostEqual(pose_of(first)[2] % (2 * math.pi),
                               start.yaw % (2 * math.pi), places=9)
        self.assertEqual(first.header.frame_id, 'odom')

    def _poses_and_twists_along_the_script_are_the_recordings(self, name, run, recorded):
        shift = self.shift(name, run)
        ours_odom, ours_truth = run.topic('/odom'), run.topic('/base_pose_ground_truth')
        theirs_odom = {s: m for (t, s), m in recorded.items() if t == '/odom'}
        theirs_truth = {s: m for (t, s), m in recorded.items()
                        if t == '/base_pose_ground_truth'}
        reset = step_number(RUNS[name].first_clock + RESET_AFTER)
        compared = 0
        for step in range(1, reset + 1):   # the reset is checked on its own
            if step not in theirs_truth or step + shift < 1:
                continue   # the recording lacks it, or the run has not begun
            self.assertIn(step + shift, ours_truth, step)   # the run holds every step
            if step in theirs_odom:
                ours_twist = ours_odom[step + shift].twist.twist
                theirs_twist = theirs_odom[step].twist.twist
                self.assertEqual((ours_twist.linear.x, ours_twist.angular.z),
                                 (theirs_twist.linear.x, theirs_twist.angular.z), step)
            ours, theirs = pose_of(ours_truth[step + shift]), pose_of(theirs_truth[step])
            self.assertLessEqual(math.hypot(ours[0] - theirs[0], ours[1] - theirs[1]),
                                 0.05, step)
            self.assertLessEqual(abs(math.remainder(ours[2] - theirs[2], 2 * math.pi)),
                                 0.02, step)
            compared += 1
        print('%s: %d steps as the recording' % (name, compared))
        self.assertGreater(compared, 250)
        self.assert_stage_replays_the_run(name, run, reset + shift)

    def assert_stage_replays_the_run(self, name, run, last):
        """The run's poses are Stage's (the library; its motion only) for the commands the
        run received."""
        odoms, truths = run.topic('/odom'), run.topic('/base_pose_ground_truth')
        sim = Unscanned(load_world(RUNS[name].world))
        compared = 0
        for step in range(1, last + 1):
            # Every subscription was connected before the first step: the run holds all.
            self.assertIn(step, odoms, step)
            self.assertIn(step, truths, step)
            twist = odoms[step].twist.twist
            sim.command(twist.linear.x, twist.angular.z)   # the velocity of step `step`
            replayed = sim.step()
            self.assertEqual((replayed.linear, replayed.angular),
                             (twist.linear.x, twist.angular.z), step)
            ours = pose_of(truths[step])
            self.assertEqual(ours[:2], (replayed.pose.x, replayed.pose.y), step)
            compared += 1
        self.assertGreater(compared, 250)

    def _odometry_and_tf_are_one_step_behind_the_ground_truth(self, name, run, recorded):
        odoms, truths = run.topic('/odom'), run.topic('/base_pose_ground_truth')
        compared = with_tf = 0
        for step, odom in odoms.items():
            if step - 1 not in truths or run.reset_clock < step <= run.reset_clock + 5:
                continue  # the reset moves them all at once, in the step it lands in
            self.assertEqual(pose_of(odom)[:2], pose_of(truths[step - 1])[:2],
                             (name, step))
            self.assertAlmostEqual(math.remainder(
                pose_of(odom)[2] - pose_of(truths[step - 1])[2], 2 * math.pi), 0.0, places=9)
            compared += 1
            for transform in run.messages.get(('base_footprint', step), []):
                self.assertEqual((transform.transform.translation.x,
                                  transform.transform.translation.y), pose_of(odom)[:2])
                with_tf += 1
        self.assertGreater(compared, 250, name)
        self.assertGreater(with_tf, 250, name)

    def _three_transforms_a_step_and_header_seq_from_zero(self, name, run, recorded):
        for child in ('base_laser_link', 'base_link', 'base_footprint'):
            steps = [step for (key, step) in run.messages if key == child]
            self.assertGreater(len(steps), 250)
            self.assertTrue(all(len(run.messages[(child, s)]) == 1 for s in steps))
        for topic in ('/odom', '/base_pose_ground_truth', '/base_scan'):
            for step, msg in run.topic(topic).items():
                self.assertEqual(msg.header.seq, step - 1, (name, topic))

    def _watchdog_stall_and_reset(self, name, run, recorded):
        odoms, truths = run.topic('/odom'), run.topic('/base_pose_ground_truth')
        last_sent = run.sent[-1]
        # A command holds at least until 0.2 s after its clock; then nothing moves.
        moving = [s for s, m in odoms.items() if m.twist.twist.linear.x
                  or m.twist.twist.angular.z]
        self.assertGreaterEqual(max(moving), last_sent + 2, name)
        still = [s for s in odoms if max(moving) < s <= run.reset_clock]
        self.assertGreater(len(still), 20)
        for step in still:
            self.assertEqual(pose_of(truths[step]), pose_of(truths[still[0]]))
        # The reset puts the robot back at the world pose, in all three at once.
        start = load_world(RUNS[name].world).robot.pose
        after = [s for s in truths if s > run.reset_clock + 5]
        self.assertGreater(len(after), 20)
        for step in after:
            for msg in (truths[step], odoms[step]):
                self.assertEqual(pose_of(msg)[:2], (start.x, start.y), (name, step))
        # Stalls: a robot pressed against a wall shows the command but does not move.
        stalled = [s for s in moving if s in truths and s - 1 in truths
                   and pose_of(truths[s]) == pose_of(truths[s - 1])]
        if name == 'open_field':
            self.assertEqual(stalled, [], name)
        else:
            self.assertGreater(len(stalled), 50, name)

    def _scan_fields_and_first_scan(self, name, run, recorded):
        theirs = next(m for (t, _), m in recorded.items() if t == '/base_scan')
        scans = run.topic('/base_scan')
        for scan in scans.values():
            for field in ('angle_min', 'angle_max', 'angle_increment', 'range_min',
                          'range_max', 'time_increment', 'scan_time'):
                self.assertEqual(getattr(scan, field), getattr(theirs, field), field)
            self.assertEqual(scan.header.frame_id, 'base_laser_link')
            self.assertEqual(len(scan.ranges), len(theirs.ranges))
        if RUNS[name].first_scan is None:
            return
        with open(RUNS[name].first_scan) as handle:
            first = np.array(json.load(handle)['ranges'], dtype=np.float32)
        # Every scan before the first command moved the robot is the start pose's.
        ours = np.array(scans[min(scans)].ranges, dtype=np.float32)
        within = np.mean(np.abs(ours - first) <= 0.05)
        print('%s: first scan %.1f %% within 5 cm of the real one, %.1f %% to the bit'
              % (name, 100 * within, 100 * np.mean(ours == first)))
        self.assertGreaterEqual(within, 0.97)


def _add_tests():
    """One test per check and world, so that each reports on its own."""
    checks = ('_start_pose_is_the_world_pose_in_odom',
              '_poses_and_twists_along_the_script_are_the_recordings',
              '_odometry_and_tf_are_one_step_behind_the_ground_truth',
              '_three_transforms_a_step_and_header_seq_from_zero',
              '_watchdog_stall_and_reset', '_scan_fields_and_first_scan')
    for check in checks:
        for world in sorted(RUNS):
            def test(self, check=check, world=world):
                self.check(world, getattr(self, check))
            setattr(TestStageAgainstRecordings, 'test%s_%s' % (check, world), test)


_add_tests()

if __name__ == '__main__':
    rostest.rosrun(PACKAGE, 'stage_reference', TestStageAgainstRecordings)
