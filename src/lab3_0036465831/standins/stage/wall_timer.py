"""A periodic timer on the wall clock, for nodes that must not follow /use_sim_time.

rospy.Timer sleeps on ROS time. Once ``/use_sim_time`` is true, ROS time is whatever
``/clock`` says, so a node that itself publishes ``/clock`` (a simulator) or that should
react at human pace whatever the sim does (keyboard teleoperation) cannot be paced by it:
the simulator would wait for a clock that only it advances. This timer is rospy.Timer's
shape on ``time.monotonic``: a daemon thread calls the callback every period, keeps to a
fixed schedule (no drift from the callback's own run time) and, when it falls behind by
more than a period, starts the schedule afresh instead of bursting to catch up. A period of
0 runs the callback back to back, as fast as it returns (headless Stage's unpaced world).
"""
import threading
import time
from typing import Callable


class WallTimer:
    """Call ``callback()`` every ``period`` wall-clock seconds until :meth:`shutdown`."""

    def __init__(self, period: float, callback: Callable[[], None], name: str = 'wall_timer'):
        if not period >= 0.0:
            raise ValueError('period must not be negative, got %r' % period)
        self.period = float(period)
        self._callback = callback
        self._stopped = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def shutdown(self) -> None:
        """Stop calling the callback (a call in progress finishes)."""
        self._stopped.set()

    def join(self, timeout: float = None) -> None:
        """Wait for the timer thread to end (after :meth:`shutdown`)."""
        self._thread.join(timeout)

    def _run(self) -> None:
        deadline = time.monotonic()
        while not self._stopped.is_set():
            deadline += self.period
            self._callback()
            now = time.monotonic()
            if now - deadline > self.period:
                deadline = now  # far behind: do not burst to catch up
            if self.period > 0.0:
                self._stopped.wait(max(0.0, deadline - now))
