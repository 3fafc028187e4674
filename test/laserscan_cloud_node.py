#!/usr/bin/env python3
"""rostest: laserscan_to_points.py's ~publish_cloud, the points as a PointCloud2.

Three nodes run on one playback of the tf chain bag: one per scan with ~publish_cloud,
one accumulating every scan with ~publish_cloud (its topics remapped), and one with the
defaults. Each cloud must carry its marker's header and, read with
sensor_msgs.point_cloud2.read_points, the marker's points as float32 (x, y, z fields, as
RViz and pcl read them), which are tf2's reference points of the scan; the accumulated
cloud the whole map. The default node must not advertise points_cloud at all.
"""
import os
import shutil
import sys
import tempfile
import threading
import time
import unittest

import numpy as np
import rosgraph
import rospy
import rostest
from sensor_msgs import point_cloud2
from sensor_msgs.msg import PointCloud2, PointField

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import laserscan_testing as lt  # noqa: E402


class CloudCollector:
    """Every PointCloud2 received on a topic, in arrival order."""

    def __init__(self, topic):
        self._lock = threading.Lock()
        self._clouds = []
        self.subscriber = rospy.Subscriber(topic, PointCloud2, self._callback,
                                           queue_size=None, buff_size=1 << 24)

    def _callback(self, cloud):
        with self._lock:
            self._clouds.append(cloud)

    def clouds(self):
        with self._lock:
            return list(self._clouds)

    def connected(self):
        return self.subscriber.get_num_connections() > 0


def cloud_xyz(cloud):
    """Return the (N, 3) points of a cloud as read_points reads them."""
    return np.array(list(point_cloud2.read_points(cloud, field_names=('x', 'y', 'z'))),
                    dtype=np.float64).reshape(-1, 3)


class TestPublishCloud(unittest.TestCase):
    """The clouds are the markers' points, in the layout every PointCloud2 reader takes."""

    @classmethod
    def setUpClass(cls):
        cls.directory = tempfile.mkdtemp(prefix='laserscan_cloud_')
        cls.bag_path = os.path.join(cls.directory, 'chain.bag')
        lt.chain_bag(cls.bag_path, duration=2.0)
        cls.scans = lt.read_scans(cls.bag_path)
        cls.core = lt.reference_buffer(cls.bag_path)
        cls.expected_map, _ = lt.expected_accumulation(
            cls.core, 'map', cls.scans, lt.accumulation_schedule(cls.scans, 1))
        cls.markers = lt.MarkerCollector('/points')
        cls.clouds = CloudCollector('/points_cloud')
        # Serialised: deserialising a growing map per marker would make this test the
        # slow subscriber the map's short publisher queue drops markers for.
        cls.map_markers = lt.RawMarkerCollector('/map_points')
        cls.map_clouds = CloudCollector('/map_cloud')
        cls.nodes = [
            lt.NodeUnderTest('laserscan_to_points.py', 'cloud_per_scan',
                             ['scan:=/scan_front', '_publish_cloud:=true']),
            lt.NodeUnderTest('laserscan_to_points.py', 'cloud_map',
                             ['scan:=/scan_front', 'points:=/map_points',
                              'points_cloud:=/map_cloud', '_publish_cloud:=true',
                              '_accumulate_points:=true', '_accumulate_every_n:=1']),
            lt.NodeUnderTest('laserscan_to_points.py', 'cloud_default',
                             ['scan:=/scan_front', 'points:=/default_points']),
        ]
        for node in cls.nodes:
            lt.wait_for(lambda: lt.subscribed(node.name, ['/scan_front', '/tf', '/tf_static']),
                        20, '%s to subscribe to /scan_front and tf' % node.name)
        for collector in (cls.markers, cls.clouds, cls.map_markers, cls.map_clouds):
            lt.wait_for(collector.connected, 20, 'the nodes to publish')
        lt.play(cls.bag_path)
        lt.wait_for(lambda: len(cls.clouds.clouds()) >= len(cls.scans)
                    and len(cls.map_clouds.clouds()) >= len(cls.expected_map), 30,
                    'a cloud per scan from both nodes')
        time.sleep(0.5)  # wall clock: let late extra messages (a defect) arrive too

    @classmethod
    def tearDownClass(cls):
        for node in cls.nodes:
            node.stop()
        shutil.rmtree(cls.directory, ignore_errors=True)

    def assert_cloud_is_marker(self, cloud, marker):
        self.assertEqual(cloud.header.stamp, marker.header.stamp)
        self.assertEqual(cloud.header.frame_id, marker.header.frame_id)
        self.assertEqual((cloud.height, cloud.width), (1, len(marker.points)))
        self.assertEqual([(f.name, f.offset, f.datatype, f.count) for f in cloud.fields],
                         [(axis, 4 * index, PointField.FLOAT32, 1)
                          for index, axis in enumerate('xyz')])
        self.assertEqual((cloud.point_step, cloud.row_step), (12, 12 * len(marker.points)))
        self.assertFalse(cloud.is_bigendian)
        self.assertTrue(cloud.is_dense)
        marker_xyz = np.array([(p.x, p.y, p.z) for p in marker.points]).reshape(-1, 3)
        np.testing.assert_array_equal(cloud_xyz(cloud),
                                      marker_xyz.astype(np.float32).astype(np.float64))

    def test_a_cloud_per_scan_with_the_markers_header_and_points(self):
        markers, clouds = self.markers.markers(), self.clouds.clouds()
        self.assertEqual(len(clouds), len(self.scans))
        self.assertEqual(len(markers), len(clouds))
        for scan, marker, cloud in zip(self.scans, markers, clouds):
            self.assert_cloud_is_marker(cloud, marker)
            reference, _ = lt.reference_fixed_points(self.core, 'map', scan)
            np.testing.assert_allclose(cloud_xyz(cloud)[:, :2], reference, rtol=0, atol=1e-4)
            self.assertEqual(cloud.header.stamp, scan.header.stamp)

    def test_the_accumulated_cloud_is_the_map(self):
        clouds = self.map_clouds.clouds()
        expected_stamps = [self.scans[index].header.stamp for index, _ in self.expected_map]
        self.assertEqual([cloud.header.stamp for cloud in clouds], expected_stamps)
        self.assertEqual(self.map_markers.stamps(), expected_stamps)
        self.assert_cloud_is_marker(clouds[-1], self.map_markers.last())
        sizes = [cloud.width for cloud in clouds]
        self.assertEqual(sizes, list(np.cumsum([len(points) for _, points in self.expected_map])))
        reference = np.vstack([points for _, points in self.expected_map])
        np.testing.assert_allclose(cloud_xyz(clouds[-1])[:, :2], reference, rtol=0, atol=1e-4)

    def test_off_by_default(self):
        publishers, _, _ = rosgraph.Master('/laserscan_cloud_test').getSystemState()
        published_by = {}
        for topic, nodes in publishers:
            for node in nodes:
                published_by.setdefault(node, set()).add(topic)
        self.assertIn('/points_cloud', published_by['/cloud_per_scan'])
        self.assertEqual(published_by['/cloud_default'], {'/default_points', '/rosout'})
        self.assertEqual(self.nodes[2].stdout_lines(), lt.startup_lines())


if __name__ == '__main__':
    rospy.init_node('laserscan_cloud_test')
    rostest.rosrun(lt.PACKAGE, 'laserscan_cloud', TestPublishCloud)
