"""Waiting for a condition on the wall clock, with a generous deadline, never a fixed sleep."""
import time

# Deadlines are generous: a loaded machine is slow, not wrong. A test that waits this long
# has found a defect (or a machine far too busy to say).
DEFAULT_TIMEOUT = 60.0


def wait_for(condition, what, timeout=DEFAULT_TIMEOUT, interval=0.02):
    """Poll ``condition()`` until it returns something true; return that value.

    Raises:
        AssertionError naming ``what`` when the deadline passes first.
    """
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError('timed out after %.0f s waiting for %s' % (timeout, what))
        time.sleep(interval)
