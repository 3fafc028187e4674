"""How the package's commands end when they are stopped: one line, nothing half-written."""
import signal
import sys
from typing import Callable


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where the command is, as Ctrl-C raises KeyboardInterrupt."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _terminate(signum, _frame) -> None:
    raise Terminated(signum)


def interrupted_status(err: KeyboardInterrupt) -> int:
    """The exit status of a command stopped by a signal: 128 + its number (130 for Ctrl-C)."""
    return 128 + getattr(err, 'signum', signal.SIGINT)


def run_command(main: Callable[[], int], prog: str) -> int:
    """Run a command's ``main()`` and return its exit status; call it from ``__main__``.

    Python's default for SIGTERM and SIGHUP (``kill``, ``timeout``, a closed terminal) ends
    the process on the spot, leaving a half-written output's temporary file behind. Here
    they raise :class:`Terminated` instead, so the ``with`` blocks that write files remove
    their temporary files as on Ctrl-C. A signal that is ignored (``nohup``) stays ignored.
    An interrupt that ``main`` does not handle itself ends the command with one line.
    """
    for signum in (signal.SIGTERM, signal.SIGHUP):
        if signal.getsignal(signum) is signal.SIG_DFL:
            signal.signal(signum, _terminate)
    try:
        return main()
    except KeyboardInterrupt as err:
        print('%s: interrupted; nothing written' % prog, file=sys.stderr)
        return interrupted_status(err)
