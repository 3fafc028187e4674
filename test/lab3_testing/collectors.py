"""The messages of a topic, in arrival order, and a /clock that the test itself drives."""
import threading

import rospy
from rosgraph_msgs.msg import Clock

from lab3_0036465831.ros_io.msgs import header_stamp, marker_points
from lab3_testing import graph
from lab3_testing.bags import as_time
from lab3_testing.waiting import DEFAULT_TIMEOUT, wait_for


class Collector:
    """Every message received on a topic, kept in arrival order (no queue drops)."""

    def __init__(self, topic, message_class):
        """Subscribe to ``topic`` with an unbounded queue."""
        self._lock = threading.Lock()
        self._messages = []
        self.subscriber = rospy.Subscriber(topic, message_class, self._callback,
                                           queue_size=None, buff_size=1 << 26)

    def _callback(self, message):
        with self._lock:
            self._messages.append(message)

    def messages(self):
        """Return a copy of the list of messages received so far."""
        with self._lock:
            return list(self._messages)

    def count(self):
        """Return how many messages came so far."""
        with self._lock:
            return len(self._messages)

    def last(self):
        """Return the last message received (None before any)."""
        with self._lock:
            return self._messages[-1] if self._messages else None

    def stamps(self):
        """Return the header stamps of the messages so far."""
        return [message.header.stamp for message in self.messages()]

    def clear(self):
        """Forget the messages received so far."""
        with self._lock:
            self._messages = []

    def connected(self):
        """Return whether some publisher is connected."""
        return self.subscriber.get_num_connections() > 0

    def unregister(self):
        """Stop receiving."""
        self.subscriber.unregister()


class RawCollector(Collector):
    """Messages kept serialised (rospy.AnyMsg), with header stamps read from the bytes: a
    collector that does not compete for the CPU with a node publishing megabyte maps.

    With ``keep_all`` false only the stamps, the last message and the last message of each
    finished run are kept (a long run of big maps would not fit in memory); a run ends
    where a stamp goes back (the playback restarted).
    """

    def __init__(self, topic, message_class, keep_all=True):
        """Subscribe to ``topic``; ``message_class`` (with a Header first) decodes."""
        self.message_class = message_class
        self.keep_all = keep_all
        self._stamps = []
        self._finished = []  # (stamps, last message) of each run that a restart ended
        super().__init__(topic, rospy.AnyMsg)

    def _callback(self, message):
        buff = bytes(message._buff)
        stamp = rospy.Time(*header_stamp(buff))
        with self._lock:
            if not self.keep_all and self._stamps and stamp < self._stamps[-1]:
                self._finished.append((self._stamps, self._messages[-1]))
                self._stamps, self._messages = [], []
            self._stamps.append(stamp)
            if self.keep_all or not self._messages:
                self._messages.append(buff)
            else:
                self._messages[-1] = buff

    def stamps(self):
        """Return the header stamps of the messages received so far."""
        with self._lock:
            return list(self._stamps)

    def count(self):
        """Return how many messages came so far."""
        with self._lock:
            return len(self._stamps)

    def clear(self):
        """Forget the messages received so far."""
        with self._lock:
            self._messages, self._stamps, self._finished = [], [], []

    def finished_runs(self):
        """Return [(stamps, last message deserialised)] of the runs a restart ended."""
        with self._lock:
            finished = list(self._finished)
        return [(stamps, self.message_class().deserialize(buff)) for stamps, buff in finished]

    def messages(self):
        """Return every message kept so far, deserialised."""
        with self._lock:
            raw = list(self._messages)
        return [self.message_class().deserialize(buff) for buff in raw]

    def last(self):
        """Return the last message received, deserialised (None before any)."""
        with self._lock:
            buff = self._messages[-1] if self._messages else None
        return None if buff is None else self.message_class().deserialize(buff)

    def last_points(self):
        """Return the (N, 2) x, y of the last Marker received, read from its bytes."""
        with self._lock:
            buff = self._messages[-1] if self._messages else None
        return None if buff is None else marker_points(buff)[:, :2].copy()


class SimClock:
    """A /clock the test publishes once a bag has played: sim time that goes on.

    After ``rosbag play`` ends, sim time stands still, and a node waiting in a lookup with
    a sim-time timeout waits for good. Letting the clock run on, in small steps, lets
    every such lookup end the way the assignment's rule says (a 'Tf exception:' line),
    and lets a timer tick on the last transforms. It never runs backwards from ``start``.
    """

    def __init__(self):
        """Advertise /clock."""
        self.publisher = rospy.Publisher('/clock', Clock, queue_size=100)
        self.run_on = 0.0  # sim seconds published past the starts, over every run

    def seconds_run_on(self):
        """Return the sim seconds this clock has run on past its starts, in all."""
        return self.run_on

    def run_until(self, condition, what, start, step=0.02, interval=0.01,
                  timeout=DEFAULT_TIMEOUT):
        """Publish start, start + step, ... every ``interval`` wall s until ``condition()``.

        Returns:
            The condition's value, or raises AssertionError naming ``what`` at the deadline.
        """
        now = [as_time(start)]
        # A player's last /clock messages must be read first: read after this clock's,
        # they would move the nodes' ROS time backwards (and tf2_ros's listener empties
        # its buffer when that happens).
        # Twice in a row: a node may drop such a connection while its last batch of
        # messages is still being handed to the callbacks.
        quiet = [0]

        def players_read():
            quiet[0] = 0 if graph.clock_from_gone_publishers() else quiet[0] + 1
            return quiet[0] >= 2
        wait_for(players_read, "every node to read a finished player's /clock to its end",
                 timeout)

        def ticked():
            value = condition()
            if not value:
                self.publisher.publish(Clock(clock=now[0]))
                now[0] += rospy.Duration.from_sec(step)
                self.run_on += step
            return value
        return wait_for(ticked, '%s (sim time run on from %.2f s)' % (what, now[0].to_sec()),
                        timeout, interval)
