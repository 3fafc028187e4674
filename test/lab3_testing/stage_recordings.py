"""The recordings of the real stageros the Stage tests compare with, and their cmd_vel script.

Stage 4.3.0 with stage_ros 1.8.0, recorded by others in the shared real data beside the
repository (tests skip when it is absent): three worlds, each driven with one cmd_vel per
/clock. With t = sim seconds since the driver's first clock: 0 <= t < 8: (0.3, 0.2);
< 16: (0.5, -0.3); < 20: (0.0, 0.6); < 22: (0.4, 0.0); then nothing, reset_positions at
t = 26. A command sent on clock c moves the robot in step c + 0.1.
"""
import os
from typing import NamedTuple, Optional, Tuple

from lab3_testing.paths import REAL_DATA as REAL, REPO

REFERENCE = os.path.join(REAL, 'stage_reference')
RESET_AFTER = 26.0
END_AFTER = 30.0


class Run(NamedTuple):
    world: str
    bag: str
    first_clock: float     # the driver's first clock in the recording
    lost_first: bool       # its first command never reached stageros (a start-up race)
    first_scan: Optional[str]


RUNS = {
    'willow': Run(os.path.join(REAL, 'stage_world', 'willow-erratic.world'),
                  os.path.join(REFERENCE, 'willow_scripted.bag'), 0.1, False,
                  os.path.join(REFERENCE, 'first_scan_willow-erratic.json')),
    'simple_rps': Run(os.path.join(REPO, 'worlds', 'simple_rps.world'),
                      os.path.join(REFERENCE, 'simple_rps_scripted.bag'), 0.1, True,
                      os.path.join(REFERENCE, 'first_scan_simple_rps.json')),
    'open_field': Run(os.path.join(REFERENCE, 'open_field.world'),
                      os.path.join(REFERENCE, 'open_field_scripted.bag'), 0.2, False, None),
}
# The sha256 of worlds/simple_rps.world when its recording was made.
SIMPLE_RPS_SHA256 = '0179aba2720ae9e9e926d5a247d2ed1241d83803d916fe692beb6373b44a6a75'


def available(name: str) -> bool:
    """Whether the recording and the world of a run are here."""
    run = RUNS[name]
    return os.path.isfile(run.bag) and os.path.isfile(run.world)


def script(t: float) -> Optional[Tuple[float, float]]:
    """The (linear.x, angular.z) commanded t seconds after the first clock, or None."""
    for end, command in ((8.0, (0.3, 0.2)), (16.0, (0.5, -0.3)), (20.0, (0.0, 0.6)),
                         (22.0, (0.4, 0.0))):
        if t < end - 1e-9:
            return command
    return None


def step_number(seconds: float) -> int:
    """The world step of a stamp (steps of 0.1 s: stamp 0.1 is step 1)."""
    return int(round(seconds * 10))


def read_recording(name: str) -> dict:
    """Return a recording's messages by (topic, step): /odom, /base_pose_ground_truth,
    /base_scan, and 'tf' for the odom -> base_footprint transforms."""
    from lab3_0036465831.ros_io.bagio import open_bag
    messages = {}
    with open_bag(RUNS[name].bag) as bag:
        for topic, msg, _ in bag.read_messages(
                topics=['/odom', '/base_pose_ground_truth', '/base_scan', '/tf']):
            if topic == '/tf':
                transform = msg.transforms[0]
                if transform.child_frame_id == 'base_footprint':
                    messages[('tf', step_number(transform.header.stamp.to_sec()))] = transform
            else:
                messages[(topic, step_number(msg.header.stamp.to_sec()))] = msg
    return messages
