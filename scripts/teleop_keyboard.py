#!/usr/bin/env python3
"""Drive a robot from the keyboard: teleop_twist_keyboard's keys, parameters and topic."""
import select
import sys
import termios
import time
import tty

import rospy
from geometry_msgs.msg import Twist

from lab3_0036465831.standins.stage.teleop import USAGE, TeleopState, handle_key, speeds_line, \
    twist_components
from lab3_0036465831.standins.stage.wall_timer import WallTimer

POLL_PERIOD = 0.01  # seconds between looks at the keyboard


class TeleopKeyboard:
    """Publish a Twist on cmd_vel for each key, as teleop_twist_keyboard does.

    The keyboard is polled on a wall-clock timer (``WallTimer``), so the key timeout and
    the repeat rate hold in real time even when ``/use_sim_time`` is set.

    ROS parameters:
        ~speed (float, default 0.5): linear speed, m/s.
        ~turn (float, default 1.0): turn rate, rad/s.
        ~speed_limit (float, default 1000): the largest speed the q/w keys reach.
        ~turn_limit (float, default 1000): the largest turn rate the q/e keys reach.
        ~repeat_rate (float, default 0.0): republish the last Twist at this rate, Hz
            (0: only on key presses).
        ~key_timeout (float, default 0.5): stop when no key comes for this long, seconds
            (0: never).

    Publishes:
        cmd_vel (geometry_msgs/Twist). A zero Twist on exit.
    """

    def __init__(self):
        self.state = TeleopState(float(rospy.get_param('~speed', 0.5)),
                                 float(rospy.get_param('~turn', 1.0)))
        self.speed_limit = float(rospy.get_param('~speed_limit', 1000.0))
        self.turn_limit = float(rospy.get_param('~turn_limit', 1000.0))
        self.repeat_rate = float(rospy.get_param('~repeat_rate', 0.0))
        self.key_timeout = float(rospy.get_param('~key_timeout', 0.5))
        self.status_count = 0
        self.terminal_settings = None
        if sys.stdin.isatty():
            self.terminal_settings = termios.tcgetattr(sys.stdin)
            tty.setraw(sys.stdin.fileno())
        self.publisher = rospy.Publisher('cmd_vel', Twist, queue_size=1)
        self._write(USAGE)
        self._write(speeds_line(self.state))
        self.last_key_time = time.monotonic()
        self.last_publish_time = time.monotonic()
        rospy.on_shutdown(self.shutdown)
        self.timer = WallTimer(POLL_PERIOD, self.poll, name='teleop_keyboard')

    def poll(self):
        """Read a key if one is waiting; apply it, the key timeout or the repeat rate."""
        now = time.monotonic()
        key = None
        readable, _, _ = select.select([sys.stdin], [], [], 0.0)
        if readable:
            key = sys.stdin.read(1)
            if key == '':  # end of input (a pipe): stop, as Ctrl-C would
                key = '\x03'
            self.last_key_time = now
        elif self.key_timeout > 0.0 and now - self.last_key_time >= self.key_timeout:
            self.last_key_time = now
        else:
            if self.repeat_rate > 0.0 and now - self.last_publish_time >= 1.0 / self.repeat_rate:
                self.publish()
            return
        result = handle_key(self.state, key, self.speed_limit, self.turn_limit)
        self.state = result.state
        if result.speeds_changed:
            if self.status_count == 0:
                self._write(USAGE)
            self.status_count = (self.status_count + 1) % 15
            self._write(speeds_line(self.state))
        if result.publish:
            self.publish()
        if result.quit:
            rospy.signal_shutdown('teleop: quit')

    def publish(self):
        """Publish the Twist for the current state."""
        twist = Twist()
        (twist.linear.x, twist.linear.y, twist.linear.z,
         twist.angular.z) = twist_components(self.state)
        self.publisher.publish(twist)
        self.last_publish_time = time.monotonic()

    def shutdown(self):
        """Stop the robot and give the terminal back."""
        self.timer.shutdown()
        try:
            self.publisher.publish(Twist())
        except rospy.ROSException:
            pass
        if self.terminal_settings is not None:
            termios.tcsetattr(sys.stdin, termios.TCSADRAIN, self.terminal_settings)

    @staticmethod
    def _write(text):
        # In raw mode a newline does not return the carriage.
        sys.stdout.write(text.replace('\n', '\r\n') + '\r\n')
        sys.stdout.flush()


if __name__ == '__main__':
    rospy.init_node('teleop_twist_keyboard')
    node = TeleopKeyboard()
    rospy.spin()
