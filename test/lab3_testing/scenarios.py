"""What the tests' bags hold: robots in tf chains with scans, and scans of every awkward kind."""
import math
import os
import tempfile

import numpy as np
import rospy
from tf2_msgs.msg import TFMessage

from lab3_testing.bags import make_scan, make_transform, write_bag
from lab3_testing.references import reference_buffer

CHAIN_START = 1000.0  # s, stamps and record times of chain_bag


def chain_bag(path, duration=3.0, still=0.0, scan_frame='laser', tf_class=TFMessage,
              seed=5, record_offset=0.0, same_still_scans=False):
    """Write a bag of a robot in a tf chain map -> odom -> base_link -> laser; return scans.

    map -> odom drifts on /tf at 10 Hz, odom -> base_link moves on /tf at 50 Hz,
    base_link -> laser is a latched /tf_static (mounted backwards, off-centre and raised).
    Scans come at 40 Hz with stamps between the tf ticks; tf runs 0.5 s past the last
    scan. For the first ``still`` seconds nothing moves (identical poses), and with
    ``same_still_scans`` the scans of that time are identical too.

    Returns:
        The scans as written (read them back with bags.read_scans for float32 values).
    """
    def moved(stamp):
        return max(0.0, stamp - CHAIN_START - still)

    tf_messages = []
    end = CHAIN_START + duration + 0.5
    for tick in range(int(round((end - CHAIN_START) / 0.02)) + 1):
        stamp = CHAIN_START + 0.02 * tick
        s = moved(stamp)
        base = make_transform(stamp, 'odom', 'base_link', 1.0 + 1.5 * math.sin(0.4 * s),
                              0.5 * s, 0.0, -0.4 + 0.6 * s)
        transforms = [base]
        if tick % 5 == 0:
            transforms.insert(0, make_transform(stamp, 'map', 'odom', 0.5 + 0.02 * s, -0.3,
                                                0.0, 0.2 + 0.01 * s))
        tf_messages.append(transforms)
    static = [make_transform(CHAIN_START, 'base_link', 'laser', 0.25, -0.05, 0.3, 3.0)]
    rng = np.random.default_rng(seed)
    scans = []
    stamp = CHAIN_START + 0.107
    while stamp <= CHAIN_START + duration:
        ranges = rng.uniform(0.2, 25.0, 1081)
        ranges[rng.integers(0, 11):: 11] = 0.0
        ranges[rng.integers(0, 37):: 37] = float('nan')
        ranges[rng.integers(0, 23):: 23] = 31.0
        if same_still_scans and scans and moved(stamp) == 0.0:
            ranges = scans[0].ranges
        scans.append(make_scan(stamp, scan_frame, ranges))
        stamp += 0.025
    write_bag(path, tf_messages, static, scans, tf_class=tf_class,
              record_offset=record_offset)
    return scans


def awkward_scans():
    """Return scans of every awkward kind, 0.05 s apart from t = 100 s."""
    rng = np.random.default_rng(11)
    fer_like = rng.uniform(0.0, 34.0, 1081)
    fer_like[::13] = 0.0
    fer_like[::41] = float('nan')
    fer_like[5::43] = float('inf')
    fer_like[7::47] = -float('inf')
    fer_like[9::53] = 30.0
    fer_like[11::59] = 0.04
    fer_like[3::61] = -2.0
    stage_like = rng.uniform(0.3, 8.0, 361)
    stage_like[::5] = 8.0  # Stage: no return is exactly range_max
    kinds = [
        dict(frame_id='laser', ranges=fer_like),
        dict(frame_id='laser', ranges=fer_like[::-1], angle_min=3 * math.pi / 4,
             angle_increment=-math.radians(0.25)),
        dict(frame_id='laser', ranges=fer_like, range_min=0.0),
        dict(frame_id='base_laser_link', ranges=stage_like, angle_min=-math.pi / 2,
             angle_increment=math.pi / 360, range_min=0.0, range_max=8.0),
        dict(frame_id='/laser', ranges=fer_like[:100]),  # shorter than angle_max says
        dict(frame_id='laser', ranges=[]),
        dict(frame_id='laser', ranges=fer_like[:50], angle_increment=float('nan')),
        dict(frame_id='laser', ranges=fer_like[:50], angle_min=float('inf')),
        dict(frame_id='laser', ranges=[float('nan')] * 20 + [float('inf')] * 20),
    ]
    scans = []
    for index, kind in enumerate(kinds):
        ranges = kind.pop('ranges')
        scan = make_scan(100.0 + 0.05 * index, ranges=ranges, **kind)
        if index == 4:
            scan.angle_max = scan.angle_min + 1080 * scan.angle_increment
        scans.append(scan)
    return scans


class ChainScenario:
    """A robot under a tf chain /map -> /odom -> /base_footprint -> base_link -> laser.

    Written the way tf1-era robots did: some ids carry a leading '/'. The robot frames
    appear only ``APPEAR`` seconds in (before that only map -> odom is known), the robot
    stands still until ``MOVE_START``, drives along a circle until ``MOVE_END`` and stands
    still again until ``DURATION``. /tf at 50 Hz, one message per link.
    """

    START = rospy.Time(1700000000, 250000000)
    TF_PERIOD = 0.02
    APPEAR = 1.0
    MOVE_START = 3.0
    MOVE_END = 7.0
    DURATION = 8.0
    RADIUS = 1.5
    TURN_RATE = 0.5  # rad/s, so 0.75 m/s along the circle

    def robot_in_odom(self, elapsed):
        """Return (x, y, yaw) of base_footprint in odom, ``elapsed`` s after START."""
        moving = min(max(elapsed, self.MOVE_START), self.MOVE_END) - self.MOVE_START
        angle = self.TURN_RATE * moving
        return (2.0 + self.RADIUS * math.sin(angle),
                -1.0 + self.RADIUS * (1.0 - math.cos(angle)), angle)

    def tf_messages(self):
        """Return the /tf messages, each a list of transforms."""
        messages = []
        count = int(round(self.DURATION / self.TF_PERIOD)) + 1
        for index in range(count):
            elapsed = index * self.TF_PERIOD
            stamp = self.at(elapsed)
            messages.append([make_transform(stamp, '/map', '/odom', 1.5, -2.0, 0.0, 0.4)])
            if elapsed >= self.APPEAR - 1e-9:
                x, y, yaw = self.robot_in_odom(elapsed)
                messages.append([make_transform(stamp, 'odom', '/base_footprint',
                                                x, y, 0.0, yaw)])
                messages.append([make_transform(stamp, '/base_footprint', 'base_link',
                                                0.0, 0.0, 0.1, 0.0)])
        return messages

    def static_transforms(self):
        """Return the /tf_static transforms (the laser mount)."""
        return [make_transform(self.START, 'base_link', 'laser', 0.2, 0.0, 0.15, 0.0)]

    def write(self, path):
        """Write the scenario's bag to ``path``."""
        write_bag(path, self.tf_messages(), self.static_transforms())

    def write_in_folder(self, name):
        """Write the bag as ``name`` in a fresh temporary folder.

        Returns:
            (the folder, a tempfile.TemporaryDirectory; the bag's path; a tf2 Buffer fed
            with every transform of the bag, the reference).
        """
        folder = tempfile.TemporaryDirectory(prefix='lab3_trajectory_')
        path = os.path.join(folder.name, name)
        self.write(path)
        return folder, path, reference_buffer(path)

    def at(self, seconds):
        """Return the stamp ``seconds`` after START."""
        return self.START + rospy.Duration.from_sec(seconds)

    def end(self):
        """Return the stamp of the last transforms."""
        return self.at(self.DURATION)


class DirectScenario(ChainScenario):
    """A short bag with the robot straight under the world frame: /map -> /base_link.

    Still for the first half second, a straight drive, still for the last half second.
    """

    APPEAR = 0.0
    MOVE_START = 0.5
    MOVE_END = 2.5
    DURATION = 3.0
    SPEED = 0.8

    def robot_in_map(self, elapsed):
        """Return (x, y, yaw) of base_link in map, ``elapsed`` s after START."""
        moving = min(max(elapsed, self.MOVE_START), self.MOVE_END) - self.MOVE_START
        return (-3.0 + self.SPEED * moving, 4.0 - 0.5 * self.SPEED * moving, -0.46)

    def tf_messages(self):
        """Return the /tf messages, each a list of transforms."""
        messages = []
        for index in range(int(round(self.DURATION / self.TF_PERIOD)) + 1):
            elapsed = index * self.TF_PERIOD
            x, y, yaw = self.robot_in_map(elapsed)
            messages.append([make_transform(self.at(elapsed), '/map', '/base_link',
                                            x, y, 0.0, yaw)])
        return messages
