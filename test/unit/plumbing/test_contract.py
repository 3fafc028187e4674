"""The test plumbing's reading of a node's 'Tf exception:' lines (lab3_testing.contract)."""
import pytest
import rospy
from sensor_msgs.msg import LaserScan

from lab3_testing.compiled_ros import module

# The rostests' plumbing: its references place points with tf2_geometry_msgs.
contract = module('lab3_testing.contract')

NOT_THERE = ('Tf exception: "map" passed to lookupTransform argument target_frame does not '
             'exist. ')


def scan(seconds):
    message = LaserScan()
    message.header.stamp = rospy.Time.from_sec(seconds)
    return message


def extrapolation(seconds):
    return ('Tf exception: Lookup would require extrapolation 0.087240696s into the future.  '
            'Requested time %.9f but the latest data is at time 1.0, when looking up '
            'transform from frame [laser] to frame [map]' % seconds)


SCANS = [scan(1.0 + 0.025 * index) for index in range(8)]


def test_named_failures_are_their_stamps():
    lines = ['Starting the LaserScan to points node.', extrapolation(1.05)]
    assert contract.failed_stamps(lines) == [rospy.Time.from_sec(1.05)]


def test_frame_not_there_yet_is_the_first_scans_of_the_run():
    lines = [NOT_THERE, NOT_THERE, extrapolation(1.1), contract.LASER_RESTART, NOT_THERE]
    assert contract.failed_stamps(lines, SCANS) == [
        rospy.Time.from_sec(1.1), SCANS[0].header.stamp, SCANS[1].header.stamp,
        SCANS[0].header.stamp]


@pytest.mark.parametrize('lines, scans', [
    ([NOT_THERE], None),                        # which scan it was is unknown
    ([extrapolation(1.1), NOT_THERE], SCANS),   # a frame once there stays until a restart
])
def test_an_unnamed_failure_the_rule_cannot_place_is_refused(lines, scans):
    with pytest.raises(AssertionError, match='naming no scan stamp'):
        contract.failed_stamps(lines, scans)
