"""Publishing that ends before rospy closes its publishers, so that Ctrl-C stays quiet.

When a node shuts down, rospy runs its ``on_shutdown`` hooks, then closes every publisher,
and only after that does ``is_shutdown()`` turn true. A callback that publishes in between
gets ``ROSException: publish() to a closed topic``: rospy prints it with a traceback as a
"bad callback" (a subscriber), or it ends a ``rospy.Timer``'s thread with one. A node
publishes through a :class:`PublishGate` whose :meth:`~PublishGate.close` it registers
with ``rospy.on_shutdown``: closing waits for a publish under way, and every later publish
is dropped, so no publish meets a closed publisher. No rospy here: any object with a
``publish(message)`` method is a publisher.
"""
import threading


class PublishGate:
    """Publish messages until closed; closing waits for a publish under way."""

    def __init__(self) -> None:
        """Create an open gate."""
        self._lock = threading.Lock()
        self._open = True

    def close(self) -> None:
        """Stop publishing; return once no publish is under way (an ``on_shutdown`` hook)."""
        with self._lock:
            self._open = False

    @property
    def is_open(self) -> bool:
        """Whether messages are still published."""
        return self._open

    def publish(self, publisher, message) -> bool:
        """Publish ``message`` with ``publisher`` unless the gate is closed.

        Returns:
            Whether the message was published.
        """
        with self._lock:
            if not self._open:
                return False
            publisher.publish(message)
            return True
