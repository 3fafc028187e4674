"""ros_io.publish_gate: no publish after close, and close waits for one under way."""
import threading
import time

from lab3_0036465831.ros_io.publish_gate import PublishGate


class _Publisher:
    """A publisher that takes its time and refuses messages once closed (as rospy's)."""

    def __init__(self, seconds=0.0):
        self.seconds = seconds
        self.closed = False
        self.messages = []
        self.started = threading.Event()

    def publish(self, message):
        self.started.set()
        time.sleep(self.seconds)
        if self.closed:
            raise RuntimeError('publish() to a closed topic')
        self.messages.append(message)


def test_messages_pass_until_closed():
    gate, publisher = PublishGate(), _Publisher()
    assert gate.is_open and gate.publish(publisher, 1)
    gate.close()
    assert not gate.is_open
    assert not gate.publish(publisher, 2)
    assert publisher.messages == [1]


def test_close_waits_for_a_publish_under_way():
    """rospy closes its publishers right after the on_shutdown hooks return."""
    gate, publisher = PublishGate(), _Publisher(seconds=0.3)
    errors = []

    def publish_in_a_callback():
        try:
            gate.publish(publisher, 'scan')
        except RuntimeError as err:
            errors.append(err)

    thread = threading.Thread(target=publish_in_a_callback)
    thread.start()
    assert publisher.started.wait(10)
    gate.close()              # the on_shutdown hook
    publisher.closed = True   # then rospy closes the publishers
    thread.join(10)
    assert errors == [] and publisher.messages == ['scan']
