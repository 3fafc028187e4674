"""Decisions of the trajectory visualization node (Task 2), free of rospy.

The node looks up the robot's pose 30 times a second and keeps the trajectory as the
points of a persistent marker. These functions decide, from plain values, what a lookup
does to that trajectory, so the rules can be tested without a ROS master.
"""
from typing import Dict, NamedTuple, Optional, Sequence, Tuple

Position = Tuple[float, float, float]

# The latched nav_msgs/Path is republished after this many new poses (and whenever the
# robot comes to rest or the trajectory restarts), not on every one: serialising a
# path of thousands of PoseStamped takes milliseconds, too much to repeat at 30 Hz.
PATH_PUBLISH_EVERY = 10
# A frame's transforms whose stamps go back by more than this (s) start a new run (a
# recording whose stamps start over, a second play without --clock).
STAMP_RESTART_JUMP = 1.0


class TrajectoryStep(NamedTuple):
    """What one pose lookup does to the trajectory."""

    clear: bool
    """The time jumped backwards: drop the trajectory so far (Task 2 i)."""
    append: bool
    """Append the position as a new point, then publish (Task 2 g, h)."""


def plan_trajectory_step(stamp, last_marker_stamp, position: Sequence[float],
                         last_position: Optional[Sequence[float]]) -> TrajectoryStep:
    """Decide whether a looked-up pose clears the trajectory and whether it adds a point.

    Args:
        stamp: the looked-up transform's stamp (any ordered time type, e.g. rospy.Time).
        last_marker_stamp: the stamp of the last published marker (rospy.Time(0) at first).
        position: the robot position (x, y, z) of the lookup.
        last_position: the last point of the trajectory, None when it has none.

    Returns:
        ``clear`` when ``stamp`` is older than ``last_marker_stamp`` (the bag or the
        simulation restarted); ``append`` when the position differs from the trajectory's
        last point, which is always the case for an empty or just cleared trajectory.
    """
    clear = stamp < last_marker_stamp
    if clear or last_position is None:
        return TrajectoryStep(clear=clear, append=True)
    return TrajectoryStep(clear=False, append=tuple(position) != tuple(last_position))


def path_publish_due(unpublished_poses: int, step: TrajectoryStep,
                     every: int = PATH_PUBLISH_EVERY) -> bool:
    """Decide whether to republish the latched Path after a step.

    Args:
        unpublished_poses: poses in the trajectory that the last published Path lacks,
            counting the one this step appended.
        step: the step just taken.
        every: publish at the latest after this many new poses.

    Returns:
        True after a restart, once ``every`` poses are pending, or when the robot is at
        rest (no point appended) while some poses are still unpublished.
    """
    if step.clear:
        return True
    if not step.append:
        return unpublished_poses > 0
    return unpublished_poses >= every


def stamps_restart(latest: Dict[str, float], child_stamps: Sequence[Tuple[str, float]],
                   jump: float = STAMP_RESTART_JUMP) -> bool:
    """Decide whether transforms that just came start their frames' stamps over.

    Args:
        latest: the newest stamp (s) seen so far for each child frame.
        child_stamps: (child frame, stamp in s) of the transforms that just came.
        jump: how far back (s) a frame's stamp must go to count as a restart; less is
            jitter between publishers, not a recording that starts over.

    Returns:
        True when some child frame's stamp is more than ``jump`` older than its newest.
    """
    return any(child in latest and stamp < latest[child] - jump
               for child, stamp in child_stamps)
