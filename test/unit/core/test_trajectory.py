"""Tests of lab3_0036465831.core.trajectory: what a pose lookup does to the trajectory."""
import pytest
import rospy

from lab3_0036465831.core.trajectory import (PATH_PUBLISH_EVERY, TrajectoryStep, path_publish_due,
                                             plan_trajectory_step, StampWatch)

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


def test_stamps_that_start_over_from_the_same_publisher_are_a_restart():
    watch = StampWatch()
    watch.note('/play', 0.0, [('base_link', 12.0), ('odom', 12.0)])
    assert watch.restarts('/play', 0.1, [('base_link', 10.0)])
    assert watch.restarts('/play', 0.1, [('odom', 12.0), ('base_link', 10.9)])


def test_jitter_new_frames_and_forward_stamps_are_not_a_restart():
    watch = StampWatch()
    watch.note('/play', 0.0, [('base_link', 12.0)])
    assert not watch.restarts('/play', 0.1, [('base_link', 11.5)])   # 0.5 s back: jitter
    assert not watch.restarts('/play', 0.1, [('base_link', 11.0)])   # exactly the jump
    assert not watch.restarts('/play', 0.1, [('laser', 0.0)])        # a frame not seen yet
    assert not watch.restarts('/play', 0.1, [('base_link', 12.5)])
    assert not StampWatch().restarts('/play', 0.1, [('base_link', 0.0)])
    assert StampWatch(jump=0.25).restarts('/x', 0.0, []) is False


def test_a_second_publisher_behind_the_first_is_no_restart_while_the_first_sends():
    watch = StampWatch()
    for tick in range(5):
        wall = 0.1 * tick
        assert not watch.restarts('/live', wall, [('base_link', 100.0 + wall)])
        watch.note('/live', wall, [('base_link', 100.0 + wall)])
        assert not watch.restarts('/bag', wall, [('base_link', 10.0 + wall)])
        watch.note('/bag', wall, [('base_link', 10.0 + wall)])
    assert watch.latest['base_link'][:2] == (100.4, '/live')


def test_a_new_publisher_once_the_old_one_is_silent_is_a_restart():
    watch = StampWatch()
    watch.note('/play_1', 5.0, [('base_link', 40.0)])
    assert not watch.restarts('/play_2', 5.5, [('base_link', 10.0)])  # the old one may go on
    assert watch.restarts('/play_2', 6.5, [('base_link', 10.0)])      # silent for 1.5 s


def test_an_old_stamp_from_the_same_publisher_keeps_it_heard():
    watch = StampWatch()
    watch.note('/a', 0.0, [('base_link', 20.0)])
    watch.note('/a', 3.0, [('base_link', 19.5)])                        # jitter, still sending
    assert watch.latest['base_link'] == (20.0, '/a', 3.0)
    assert not watch.restarts('/b', 3.5, [('base_link', 5.0)])
    watch.clear()
    assert watch.latest == {}
