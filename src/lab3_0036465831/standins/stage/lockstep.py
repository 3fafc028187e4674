"""Lockstep: a world that steps only once its driver has answered the last /clock.

Headless Stage does not pace itself, so a driver that commands once per /clock falls behind
whenever its machine is busy: its command for clock c reaches the world some steps after
c + 0.1, and what the run shows depends on the load. In lockstep the stand-in waits
instead: the driver answers each /clock, after its cmd_vel for that clock (if any), with
the number of cmd_vel messages it has sent so far, and the next step waits for that answer
and for every one of those commands. The count, not the answer alone, orders the two:
cmd_vel and the answers travel on different connections, and either may arrive first.

The driver's first answer (0 commands) says it is ready; the world waits for it before its
first step. Stage itself has no such mode: this is the stand-in's, for tests and scripted
drivers that must see every step.
"""
import threading


class Lockstep:
    """The bookkeeping of a world in lockstep with one driver (thread-safe)."""

    def __init__(self):
        self._changed = threading.Condition()
        self._steps = 0           # steps taken
        self._answers = 0         # answers received (the ready answer first)
        self._commands_sent = 0   # the count in the latest answer
        self._commands = 0        # cmd_vel messages received
        self._closed = False

    def command_received(self) -> None:
        """Count one cmd_vel message that has arrived."""
        with self._changed:
            self._commands += 1
            self._changed.notify_all()

    def answered(self, commands_sent: int) -> None:
        """Take an answer: the driver has sent ``commands_sent`` cmd_vel messages so far."""
        with self._changed:
            self._answers += 1
            self._commands_sent = max(self._commands_sent, int(commands_sent))
            self._changed.notify_all()

    def may_step(self) -> bool:
        """Return whether the next step may be taken now."""
        with self._changed:
            return self._may_step()

    def _may_step(self) -> bool:
        return self._answers > self._steps and self._commands >= self._commands_sent

    def wait_turn(self, timeout: float) -> bool:
        """Wait up to ``timeout`` s for the next step's turn; return whether it has come.

        Returns False at once after :meth:`close`.
        """
        with self._changed:
            self._changed.wait_for(lambda: self._closed or self._may_step(), timeout)
            return not self._closed and self._may_step()

    def stepped(self) -> None:
        """Count a step taken (its /clock published)."""
        with self._changed:
            self._steps += 1

    def close(self) -> None:
        """Stop waiting (the node shuts down)."""
        with self._changed:
            self._closed = True
            self._changed.notify_all()
