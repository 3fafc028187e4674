"""ros_io.msgs: the scans, planar transforms and connection headers written into bags."""
import math

import genpy
import numpy as np
import pytest
import rosbag
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage

from lab3_0036465831.ros_io.msgs import connection_header, laser_scan, planar_transform
from lab3_testing.compiled_ros import module


@pytest.mark.parametrize('yaw', [0.0, 0.7, -2.0, math.pi, 3 * math.pi + 0.2, -7.0])
def test_planar_transform_is_tf_s_rotation_with_a_non_negative_w(yaw):
    transformations = module('tf.transformations')
    transform = planar_transform(genpy.Time(5, 10), 'map', 'base_link', 1.0, -2.0, 0.25, yaw)
    assert transform.header.frame_id == 'map' and transform.child_frame_id == 'base_link'
    assert transform.header.stamp == genpy.Time(5, 10)
    t = transform.transform.translation
    assert (t.x, t.y, t.z) == (1.0, -2.0, 0.25)
    q = transform.transform.rotation
    assert q.w >= 0.0
    np.testing.assert_allclose(transformations.quaternion_matrix((q.x, q.y, q.z, q.w)),
                               transformations.euler_matrix(0.0, 0.0, yaw), atol=1e-12)


def test_laser_scan_keeps_the_readings_and_derives_angle_max():
    ranges = np.array([1.0, np.nan, np.inf, 0.0, 2.5], dtype=np.float32)
    scan = laser_scan(genpy.Time(3), 'laser', ranges, -1.0, 0.5, 0.1, 30.0,
                      time_increment=0.001, scan_time=0.025, seq=7)
    assert scan.header.seq == 7 and scan.header.frame_id == 'laser'
    assert scan.angle_max == pytest.approx(1.0)
    assert (scan.time_increment, scan.scan_time) == (0.001, 0.025)
    assert (scan.range_min, scan.range_max) == (0.1, 30.0)
    assert scan.ranges[0] == 1.0 and math.isnan(scan.ranges[1]) and scan.ranges[2] == math.inf
    assert scan.ranges[3:] == [0.0, 2.5]


def test_a_latched_header_survives_the_bag_and_a_plain_one_stays_unlatched(tmp_path):
    path = str(tmp_path / 'latched.bag')
    static = TFMessage([planar_transform(genpy.Time(1), 'base_link', 'laser', 0.3, 0, 0, 0)])
    with rosbag.Bag(path, 'w') as bag:
        bag.write('/tf_static', static, genpy.Time(1),
                  connection_header=connection_header('/tf_static', TFMessage, '/writer',
                                                      latching=True))
        bag.write('/scan', laser_scan(genpy.Time(1), 'laser', [1.0], 0.0, 0.1, 0.0, 5.0),
                  genpy.Time(1), connection_header=connection_header('/scan', LaserScan,
                                                                     '/laser_driver'))
    with rosbag.Bag(path) as bag:
        headers = {c.topic: c.header for c in bag._get_connections()}
    assert headers['/tf_static']['latching'] == b'1'
    assert headers['/tf_static']['callerid'] == b'/writer'
    assert headers['/tf_static']['message_definition'] == TFMessage._full_text.encode()
    assert headers['/scan']['latching'] == b'0'
    assert headers['/scan']['type'] == b'sensor_msgs/LaserScan'


def test_marker_points_and_stamp_are_read_from_the_serialized_bytes():
    from io import BytesIO

    from geometry_msgs.msg import Point
    from visualization_msgs.msg import Marker

    from lab3_0036465831.ros_io.msgs import header_stamp, marker_points
    marker = Marker(type=Marker.POINTS, ns='points', text='', mesh_resource='')
    marker.header.frame_id = 'map'
    marker.header.stamp = genpy.Time(12, 345)
    marker.points = [Point(x=i * 0.5, y=-i, z=0.25) for i in range(7)]
    buff = BytesIO()
    marker.serialize(buff)
    points = marker_points(buff.getvalue())
    assert points.shape == (7, 3)
    assert points[:, 0] == pytest.approx([i * 0.5 for i in range(7)])
    assert points[:, 1] == pytest.approx([-i for i in range(7)])
    assert points[:, 2] == pytest.approx([0.25] * 7)
    assert header_stamp(buff.getvalue()) == (12, 345)
