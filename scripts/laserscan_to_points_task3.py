#!/usr/bin/env python3
"""Task 3: laser scans as a POINTS marker in the laser frame (the saved Task 3 state)."""
import rospy
from sensor_msgs.msg import LaserScan
from visualization_msgs.msg import Marker

from lab3_0036465831.ros_io.markers import make_points_marker
from lab3_0036465831.ros_io.publish_gate import PublishGate
from lab3_0036465831.core.scan_geometry import ScanProjector

POINT_SCALE = 0.04  # m
POINT_COLOR = (1.0, 0.55, 0.0, 1.0)  # orange, opaque


class LaserScanToPoints:
    """Publish the Cartesian points of every received laser scan (Task 3 f)).

    A beam becomes a point when its range is finite, not 0, at least range_min and below
    range_max: exactly what RViz's LaserScan display draws (the assignment grades by it).

    Subscribes:
        scan (sensor_msgs/LaserScan): remap it to the sensor's topic.

    Publishes:
        points (visualization_msgs/Marker): a POINTS marker with the scan's whole header,
            one per scan, from the scan callback.
    """

    def __init__(self):
        """Set up the marker and the publisher, then subscribe."""
        self.projector = ScanProjector()
        self.points_marker = make_points_marker(POINT_SCALE, POINT_COLOR)
        # rospy closes its publishers on shutdown before is_shutdown() turns true; publishing
        # through the gate, closed first by this hook, keeps Ctrl-C free of tracebacks.
        self.publish_gate = PublishGate()
        rospy.on_shutdown(self.publish_gate.close)
        # One scan per marker: room for bursts (a busy RViz).
        self.points_publisher = rospy.Publisher('points', Marker, queue_size=100)
        self.scan_subscriber = rospy.Subscriber('scan', LaserScan, self.scan_callback,
                                                queue_size=100)

    def scan_callback(self, scan):
        """Project the scan's valid beams and publish them as the points marker."""
        x, y = self.projector.project(scan.ranges, scan.angle_min, scan.angle_increment,
                                      scan.range_min, scan.range_max)
        # Task 3 f): the frame id and the stamp come from the scan: copy its whole header.
        self.points_marker.header = scan.header
        self.points_marker.points.clear()
        self.points_marker.points.extend_xy(x, y)
        self.publish_gate.publish(self.points_publisher, self.points_marker)


if __name__ == '__main__':
    rospy.init_node('laserscan_to_points')
    node = LaserScanToPoints()
    rospy.spin()
