"""A one-line progress bar for the command-line scripts (on stderr, only on a terminal)."""
import time


class ProgressBar:
    """Call it with the fraction done; ``close`` erases it. Silent when not on a terminal."""

    WIDTH = 30

    def __init__(self, stream, label: str = 'reading') -> None:
        """Draw on ``stream`` (e.g. sys.stderr), each line starting with ``label``."""
        self._stream = stream
        self._label = label
        self._enabled = stream.isatty()
        self._last_draw = 0.0
        self._drawn = False

    def __call__(self, fraction: float) -> None:
        """Show the fraction done (0..1), at most ten times a second."""
        now = time.monotonic()
        if not self._enabled or (now - self._last_draw < 0.1 and fraction < 1.0):
            return
        self._last_draw = now
        filled = int(round(fraction * self.WIDTH))
        self._stream.write('\r%s [%s%s] %3d%%' % (self._label, '#' * filled,
                                                  '-' * (self.WIDTH - filled),
                                                  int(fraction * 100)))
        self._stream.flush()
        self._drawn = True

    def close(self) -> None:
        """Erase the bar so the terminal shows only the results."""
        if self._drawn:
            self._stream.write('\r' + ' ' * (len(self._label) + self.WIDTH + 8) + '\r')
            self._stream.flush()
            self._drawn = False
