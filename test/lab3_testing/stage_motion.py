"""Stage (the library's StageSimulation) without its laser, for tests of motion alone.

A step's motion (the command, the watchdog, the stall, the reset) never reads the laser,
and the ray tracing is most of a step's time: tests that check poses, velocities and
stalls only step this one. Its scans are empty.
"""
import numpy as np

from lab3_0036465831.standins.stage.sim import StageSimulation

_NO_RANGES = np.zeros(0, dtype=np.float32)


class Unscanned(StageSimulation):
    """A StageSimulation whose laser sees nothing (its steps' ranges are empty)."""

    def scan(self, pose):
        return _NO_RANGES, _NO_RANGES
