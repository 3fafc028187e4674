"""Tests of lab3_0036465831.core.trajectory: what a pose lookup does to the trajectory."""
import pytest
import rospy

from lab3_0036465831.core.trajectory import (PATH_PUBLISH_EVERY, TrajectoryStep, path_publish_due,
                                             plan_trajectory_step, stamps_restart)

EARLY = rospy.Time(100, 0)
LATE = rospy.Time(100, 500000000)
HERE = (1.0, 2.0, 0.0)
THERE = (1.0, 2.0 + 1e-12, 0.0)


def test_first_lookup_appends_since_initial_stamp_is_zero():
    assert plan_trajectory_step(EARLY, rospy.Time(), HERE, None) == TrajectoryStep(False, True)


@pytest.mark.parametrize('stamp', [EARLY, LATE])
def test_same_position_adds_no_point(stamp):
    assert plan_trajectory_step(stamp, EARLY, HERE, HERE) == TrajectoryStep(False, False)


def test_any_change_of_position_adds_a_point():
    assert plan_trajectory_step(LATE, EARLY, THERE, HERE) == TrajectoryStep(False, True)


def test_a_point_equal_in_value_but_of_another_type_counts_as_unchanged():
    assert not plan_trajectory_step(LATE, EARLY, list(HERE), HERE).append


@pytest.mark.parametrize('position', [HERE, THERE])
def test_older_stamp_clears_and_restarts_with_the_position(position):
    # Task 2 i): after a restart the trajectory starts over even at the same position.
    assert plan_trajectory_step(EARLY, LATE, position, HERE) == TrajectoryStep(True, True)


def test_equal_stamp_is_not_a_jump_backwards():
    assert not plan_trajectory_step(LATE, LATE, HERE, HERE).clear


def test_plain_numbers_work_as_stamps():
    assert plan_trajectory_step(3.0, 4.0, HERE, HERE).clear
    assert not plan_trajectory_step(4.0, 3.0, HERE, HERE).clear


@pytest.mark.parametrize('unpublished, step, due', [
    (1, TrajectoryStep(clear=True, append=True), True),
    (1, TrajectoryStep(clear=False, append=True), False),
    (PATH_PUBLISH_EVERY - 1, TrajectoryStep(clear=False, append=True), False),
    (PATH_PUBLISH_EVERY, TrajectoryStep(clear=False, append=True), True),
    (3, TrajectoryStep(clear=False, append=False), True),
    (0, TrajectoryStep(clear=False, append=False), False),
])
def test_path_publish_due(unpublished, step, due):
    assert path_publish_due(unpublished, step) is due


def test_path_publishes_every_n_poses_while_moving_and_once_at_rest():
    published, unpublished = [], 0
    moves = [True] * 25 + [False] * 5
    for index, moved in enumerate(moves):
        step = TrajectoryStep(clear=False, append=moved)
        unpublished += int(moved)
        if path_publish_due(unpublished, step, every=10):
            published.append(index)
            unpublished = 0
    assert published == [9, 19, 25]


def test_stamps_that_start_over_are_a_restart():
    latest = {'base_link': 12.0, 'odom': 12.0}
    assert stamps_restart(latest, [('base_link', 10.0)])
    assert stamps_restart(latest, [('odom', 12.0), ('base_link', 10.9)])


def test_jitter_new_frames_and_forward_stamps_are_not_a_restart():
    latest = {'base_link': 12.0}
    assert not stamps_restart(latest, [('base_link', 11.5)])       # 0.5 s back: jitter
    assert not stamps_restart(latest, [('base_link', 11.0)])       # exactly the jump
    assert not stamps_restart(latest, [('laser', 0.0)])            # a frame not seen yet
    assert not stamps_restart(latest, [('base_link', 12.5)])
    assert not stamps_restart({}, [('base_link', 0.0)])
    assert stamps_restart(latest, [('base_link', 11.5)], jump=0.25)
