#!/usr/bin/env python3
"""Task 4: laser scans transformed into the fixed frame, optionally accumulated into a map."""
import rospy
import tf2_ros
from nav_msgs.msg import OccupancyGrid
from rospy.numpy_msg import numpy_msg
from sensor_msgs.msg import LaserScan, PointCloud2
from visualization_msgs.msg import Marker

from lab3_0036465831.ros_io.frames import normalize_frame_id
from lab3_0036465831.ros_io.markers import make_points_marker
from lab3_0036465831.ros_io.memory import keep_large_blocks_mapped
from lab3_0036465831.ros_io.point_cloud import XYZCloud
from lab3_0036465831.ros_io.publish_gate import PublishGate
from lab3_0036465831.core.planar import pose_from_transform, poses_equal, transform_points
from lab3_0036465831.core.point_map import PointMap
from lab3_0036465831.core.scan_geometry import ScanProjector
from lab3_0036465831.core.occupancy_grid import optional_resolution
from lab3_0036465831.ros_io.msgs import LiveGrid

POINT_SCALE = 0.08  # m: visible when a whole floor is in view (Task 4 h)
POINT_COLOR = (0.0, 0.8, 0.3, 1.0)  # green, opaque
LOOKUP_TIMEOUT = rospy.Duration(0.2)  # Task 4 c)
LOOKUP_ATTEMPTS = 3  # lookups of one scan when ROS time moves backwards during them
RESTART_JUMP = 1.0  # s: a bigger jump back of ROS time is a replay starting over
# tf2's default cache keeps 10 s. A node that falls behind a fast replay (a busy machine,
# a -r 40 playback) still has its scans waiting in the socket, and looks each one up at its
# own stamp: with 10 s, those lookups fail as "extrapolation into the past" although the
# transforms came. A socket holds tens of MB (a minute and more of a 40 Hz laser's scans);
# two minutes of transforms cost a few MB. Lookups, timeout and restart rule are unchanged.
TF_CACHE_TIME = rospy.Duration(120.0)


def _as_bool(value):
    """Return a parameter as a bool, accepting the strings 'true'/'false' too."""
    if isinstance(value, str):
        return value.strip().lower() in ('true', '1', 'yes', 'on')
    return bool(value)


def _number_param(name, default, convert):
    """Return a private number parameter; warn and use the default when it is not one."""
    value = rospy.get_param(name, default)
    try:
        return convert(value)
    except (TypeError, ValueError):
        rospy.logwarn('%s must be a number, not %r; using %r', name, value, default)
        return default


class LaserScanToPoints:
    """Publish laser scan points in the fixed frame; with accumulation, a map (Task 4).

    Parameters:
        ~fixed_frame_id (str, 'map'): the frame the points are expressed in.
        ~accumulate_points (bool, False): keep the points of processed scans (a map)
            instead of showing only the latest scan.
        ~accumulate_every_n (int, 50): when accumulating, process only the 1st, (n+1)-th,
            (2n+1)-th ... scan since the start or the last restart of the playback.
        ~voxel_size (float, 0.0): beyond the assignment; when > 0, keep at most one
            accumulated point per grid cell of this size (m).
        ~max_points (int, 0): beyond the assignment; when > 0, bound the accumulated
            points, dropping the oldest (with one warning).
        ~publish_cloud (bool, False): beyond the assignment; also publish the marker's
            points as a sensor_msgs/PointCloud2 on points_cloud.
        ~grid_resolution (float, 0.0): beyond the assignment; when > 0 and accumulating,
            also map the processed scans into an occupancy grid with cells of this size (m).

    Subscribes:
        scan (sensor_msgs/LaserScan): remap it to the sensor's topic.
        /tf, /tf_static (through tf2_ros.TransformListener).

    Publishes:
        points (visualization_msgs/Marker): a POINTS marker in the fixed frame, from the
            scan callback.
        points_cloud (sensor_msgs/PointCloud2): with ~publish_cloud, the same points
            (x, y, z float32) with the marker's header, after each marker.
        map (nav_msgs/OccupancyGrid): with ~grid_resolution, latched, in the fixed frame,
            at most every 0.5 s of the scans' stamps.

    Without accumulation every scan is shown, even one from an unchanged pose: the
    identical-pose rule of Task 4 g) belongs to the accumulation.
    """

    def __init__(self):
        """Read and print the parameters, set up tf2 and the marker, then subscribe."""
        # A map marker serialised per scan, replay after replay: resident memory stays flat.
        keep_large_blocks_mapped()
        # Task 4 a), g)
        self.fixed_frame_id = rospy.get_param('~fixed_frame_id', 'map')
        # tf2 rejects ids with a leading '/' in lookups, though tf1-era bags use them.
        self.lookup_fixed_frame = normalize_frame_id(self.fixed_frame_id)
        self.accumulate_points = _as_bool(rospy.get_param('~accumulate_points', False))
        self.accumulate_every_n = _number_param('~accumulate_every_n', 50, int)
        if self.accumulate_every_n < 1:
            rospy.logwarn('~accumulate_every_n must be at least 1, not %d; using 1',
                          self.accumulate_every_n)
            self.accumulate_every_n = 1
        self.point_map = PointMap(_number_param('~voxel_size', 0.0, float),
                                  _number_param('~max_points', 0, int))
        self.publish_cloud = _as_bool(rospy.get_param('~publish_cloud', False))
        print('Starting the LaserScan to points node.', flush=True)
        print('fixed_frame_id: %s' % self.fixed_frame_id, flush=True)
        print('accumulate_points: %s' % self.accumulate_points, flush=True)
        print('accumulate_every_n: %d' % self.accumulate_every_n, flush=True)
        # Task 4 b)
        self.tf_buffer = tf2_ros.Buffer(cache_time=TF_CACHE_TIME)
        # tcp_nodelay: a transform message is small, and Nagle's algorithm may hold it back
        # for tens of ms while the scan that needs it waits out its 0.2 s of sim time (10 ms
        # of wall time in a -r 20 replay).
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer, tcp_nodelay=True)
        self.projector = ScanProjector()
        # rospy closes its publishers on shutdown before is_shutdown() turns true; publishing
        # through the gate, closed first by this hook, keeps Ctrl-C free of tracebacks.
        self.publish_gate = PublishGate()
        rospy.on_shutdown(self.publish_gate.close)
        # Task 4 e): persistent; its stamp starts at 0, earlier than any scan. Its points
        # are used as the list of Points (cleared, appended to), held as one numpy array
        # that is published in one write (ros_io.markers.ArrayMarker).
        self.points_marker = make_points_marker(POINT_SCALE, POINT_COLOR)
        self.points_marker.header.frame_id = self.lookup_fixed_frame
        self.scans_since_start = 0
        self.previous_pose = None
        self.max_points_warned = False
        # One scan per marker: room for bursts of a fast replay or a busy subscriber; a map
        # marker can be megabytes, and each one replaces the previous.
        queue_size = 10 if self.accumulate_points else 1000
        self.points_publisher = rospy.Publisher('points', Marker, queue_size=queue_size)
        self.points_cloud = XYZCloud() if self.publish_cloud else None
        self.cloud_publisher = None
        if self.publish_cloud:
            self.cloud_publisher = rospy.Publisher('points_cloud', PointCloud2,
                                                   queue_size=queue_size)
        self.live_grid, self.map_publisher = self._make_live_grid()
        # The ranges arrive as numpy arrays (genpy's deserialize_numpy), not a Python float
        # per beam. No queue bound: rospy would drop all but the newest scans of each read
        # from the socket whenever the node lags, and every scan counts for the map (and
        # for the every-n schedule). What waits stays in the socket; one read is at most
        # buff_size bytes.
        self.scan_subscriber = rospy.Subscriber('scan', numpy_msg(LaserScan), self.scan_callback,
                                                queue_size=None, buff_size=1 << 22)

    def scan_callback(self, scan):
        """Transform the scan's points into the fixed frame and publish the marker."""
        # Task 4 e): the playback was restarted.
        if scan.header.stamp < self.points_marker.header.stamp:
            print('Timestamp has jumped backwards. Clearing the buffer.', flush=True)
            self.points_marker.header.stamp = scan.header.stamp
            self.points_marker.points.clear()
            self.tf_buffer.clear()
            self._restart_map()
            return
        # Task 4 g): with accumulation, only every n-th scan is processed.
        self.scans_since_start += 1
        if self.accumulate_points and (self.scans_since_start - 1) % self.accumulate_every_n:
            return
        self.points_marker.header.stamp = scan.header.stamp
        laser_pose = self._lookup_laser_pose(scan)
        if laser_pose is None:
            return
        pose = pose_from_transform(laser_pose.transform)
        if self.accumulate_points:
            # Task 4 g): the same pose as the previously processed scan: nothing new.
            if poses_equal(pose, self.previous_pose):
                return
            self.previous_pose = pose
        x, y = self.projector.project(scan.ranges, scan.angle_min, scan.angle_increment,
                                      scan.range_min, scan.range_max)
        # Task 4 d): into the fixed frame: rotated by the yaw 2 * atan2(z, w) of the
        # looked-up quaternion, then translated (planar.transform_points).
        x, y = transform_points(x, y, pose)
        if self.accumulate_points:
            self._accumulate(x, y)
            self._add_to_grid(scan, pose)
        else:
            # Task 4 e): only the latest scan is shown.
            self.points_marker.points.clear()
            self.points_marker.points.extend_xy(x, y)
        self.publish_gate.publish(self.points_publisher, self.points_marker)
        if self.cloud_publisher is not None and self.publish_gate.is_open:
            self.points_cloud.set_points(self.points_marker.header, self.points_marker.points.xyz)
            self.publish_gate.publish(self.cloud_publisher, self.points_cloud)

    def _lookup_laser_pose(self, scan):
        """Return the laser's transform in the fixed frame at the scan's own stamp (Task 4
        c)), or None once the 'Tf exception:' line is printed.

        tf2 waits for the transform on ROS time, and a clock that moves backwards ends that
        wait early (rospy's ROSTimeMovedBackwardsException). A small step back (two /clock
        publishers a few ms apart) does not end the scan's chances: the lookup is asked
        again, at most LOOKUP_ATTEMPTS times. A jump back of more than RESTART_JUMP is a
        replay starting over: the scan belongs to the run that ended, and its line says so.
        Either way every scan gets its marker or its line.
        """
        frame = normalize_frame_id(scan.header.frame_id)
        for _ in range(LOOKUP_ATTEMPTS):
            try:
                return self.tf_buffer.lookup_transform(self.lookup_fixed_frame, frame,
                                                       scan.header.stamp, LOOKUP_TIMEOUT)
            except tf2_ros.TransformException as err:
                print('Tf exception: %s' % err, flush=True)
                return None
            except rospy.ROSTimeMovedBackwardsException as err:
                if err.time > RESTART_JUMP:
                    reason = 'ROS time moved backwards by %.3f s (the replay restarted)' % (
                        err.time)
                    break
                reason = 'ROS time moved backwards during each of %d lookups' % (
                    LOOKUP_ATTEMPTS)
        print('Tf exception: no transform from [%s] to frame [%s] at requested time %d.%09d: '
              '%s' % (frame, self.lookup_fixed_frame, scan.header.stamp.secs,
                      scan.header.stamp.nsecs, reason), flush=True)
        return None

    def _accumulate(self, x, y):
        """Append the new points to the map marker, within the optional extras' bounds."""
        keep, drop_oldest = self.point_map.add(x, y)
        # Task 4 g): keep the points of earlier scans; append the new ones to the marker.
        self.points_marker.points.extend_xy(x[keep], y[keep])
        if drop_oldest:
            del self.points_marker.points[:drop_oldest]
            if not self.max_points_warned:
                rospy.logwarn('The map reached ~max_points (%d); dropping the oldest points.',
                              self.point_map.max_points)
                self.max_points_warned = True

    def _restart_map(self):
        """Start the map and the scan count over, after a restart of the playback."""
        self.point_map.clear()
        if self.live_grid is not None:
            self.live_grid.clear()
        self.scans_since_start = 0
        self.previous_pose = None

    def _make_live_grid(self):
        """Return (LiveGrid, its latched map publisher) for ~grid_resolution, or Nones."""
        resolution = optional_resolution(_number_param('~grid_resolution', 0.0, float))
        if resolution is None:
            return None, None
        if not self.accumulate_points:
            rospy.logwarn('~grid_resolution needs ~accumulate_points; no map is published')
            return None, None
        map_class = numpy_msg(OccupancyGrid)
        publisher = rospy.Publisher('map', map_class, queue_size=1, latch=True)
        return LiveGrid(resolution, self.lookup_fixed_frame, map_class), publisher

    def _add_to_grid(self, scan, pose):
        """Map a processed scan into the occupancy grid; publish the grid when due."""
        if self.live_grid is not None:
            grid = self.live_grid.add(scan, pose)
            if grid is not None:
                self.publish_gate.publish(self.map_publisher, grid)


if __name__ == '__main__':
    rospy.init_node('laserscan_to_points')
    node = LaserScanToPoints()
    rospy.spin()
