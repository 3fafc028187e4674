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


class StampWatch:
    """Whether /tf transforms that just came start their frames' stamps over.

    For each child frame it keeps the newest stamp, who sent it and when (wall s). A
    transform more than ``jump`` seconds older than its frame's newest starts a new run
    when it comes from the same publisher (a recording whose stamps start over), or when
    that publisher has not sent the frame for ``jump`` wall seconds (a second replay, a
    new publisher). Two publishers both sending the frame, one behind the other, are
    not a restart: clearing on each switch between them would empty tf over and over.
    """

    def __init__(self, jump: float = STAMP_RESTART_JUMP):
        """``jump``: seconds of stamp (and of wall time) that make a restart."""
        self.jump = jump
        self.latest: Dict[str, Tuple[float, str, float]] = {}

    def restarts(self, publisher: str, wall: float,
                 child_stamps: Sequence[Tuple[str, float]]) -> bool:
        """Return whether (child frame, stamp s) from ``publisher``, heard at ``wall`` s,
        start a new run."""
        for child, stamp in child_stamps:
            seen = self.latest.get(child)
            if seen is None:
                continue
            newest, sender, heard = seen
            if stamp < newest - self.jump and (sender == publisher
                                               or wall - heard > self.jump):
                return True
        return False

    def note(self, publisher: str, wall: float,
             child_stamps: Sequence[Tuple[str, float]]) -> None:
        """Remember transforms that came (after ``restarts`` was asked about them)."""
        for child, stamp in child_stamps:
            seen = self.latest.get(child)
            if seen is None or stamp >= seen[0]:
                self.latest[child] = (stamp, publisher, wall)
            elif seen[1] == publisher:
                self.latest[child] = (seen[0], publisher, wall)  # still sending

    def clear(self) -> None:
        """Forget every frame (a new run begins)."""
        self.latest.clear()
