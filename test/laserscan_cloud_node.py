#!/usr/bin/env python3
"""rostest: laserscan_to_points.py's ~publish_cloud, the points as a PointCloud2.

Three nodes run on one playback of the tf chain bag: one per scan with ~publish_cloud,
one accumulating every scan with ~publish_cloud (its topics remapped), and one with the
defaults. Each cloud must carry its marker's header and, read with
sensor_msgs.point_cloud2.read_points, the marker's points as float32 (x, y, z fields, as
RViz and pcl read them), which are tf2's reference points of the scan; the accumulated
cloud the whole map (a subscriber that falls behind may miss some of the growing maps,
each of which replaces the one before, but never the last). The default node must not
advertise points_cloud at all. A scan whose transform came too late for the 0.2 s lookup
timeout (a busy machine) gives one 'Tf exception:' line and no marker or cloud, by the
rule.
"""
import os
import shutil
import tempfile
import unittest

import numpy as np
import rosgraph
import rospy
import rostest
from sensor_msgs import point_cloud2
from sensor_msgs.msg import PointCloud2, PointField
from visualization_msgs.msg import Marker

from lab3_testing import bags, contract, graph, references, scenarios
from lab3_testing.collectors import Collector, RawCollector, SimClock
from lab3_testing.laser_runs import answered
from lab3_testing.paths import PACKAGE
from lab3_testing.processes import NodeUnderTest
from lab3_testing.waiting import wait_for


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
        scenarios.chain_bag(cls.bag_path, duration=2.0)
        cls.scans = bags.read_scans(cls.bag_path)
        cls.core = references.reference_buffer(cls.bag_path)
        cls.schedule = contract.ScheduledScans(cls.core, 'map', cls.scans,
                                               range(len(cls.scans)))
        cls.markers = Collector('/points', Marker)
        cls.clouds = Collector('/points_cloud', PointCloud2)
        # Serialised: deserialising a growing map per marker would make this test the
        # slow subscriber the map's short publisher queue drops markers for.
        cls.map_markers = RawCollector('/map_points', Marker)
        cls.map_clouds = Collector('/map_cloud', PointCloud2)
        remaps = {'scan': '/scan_front'}
        cls.nodes = [
            NodeUnderTest('laserscan_to_points.py', 'cloud_per_scan', remaps=remaps,
                          params={'publish_cloud': True}),
            NodeUnderTest('laserscan_to_points.py', 'cloud_map',
                          remaps=dict(remaps, points='/map_points', points_cloud='/map_cloud'),
                          params={'publish_cloud': True, 'accumulate_points': True,
                                  'accumulate_every_n': 1}),
            NodeUnderTest('laserscan_to_points.py', 'cloud_default',
                          remaps=dict(remaps, points='/default_points')),
        ]
        graph.wait_for_subscriptions([node.name for node in cls.nodes],
                                     ['/scan_front', '/tf', '/tf_static'])
        for collector in (cls.markers, cls.clouds, cls.map_markers, cls.map_clouds):
            wait_for(collector.connected, 'the nodes to publish')
        bags.play(cls.bag_path)
        # Sim time runs on until every scan is answered by each node: a cloud, or a 'Tf
        # exception:' line.
        SimClock().run_until(cls.answered, 'a cloud or a Tf exception per scan, each node',
                             start=bags.bag_span(cls.bag_path)[1])
        cls.failed = contract.failed_stamps(cls.nodes[0].stdout_lines(), cls.scans)
        cls.expected_map = cls.schedule.expected(
            contract.failed_stamps(cls.nodes[1].stdout_lines(), cls.scans))

    @classmethod
    def answered(cls):
        """Every scan has its cloud or its line from the per-scan node; from the
        accumulating one, which may drop earlier maps for a subscriber that falls behind,
        the last scan has its line or its map, and the last map it made has come."""
        per_scan = cls.clouds.count() + len(
            contract.tf_exception_lines(cls.nodes[0].stdout_lines()))
        lines = cls.nodes[1].stdout_lines()
        if per_scan < len(cls.scans) or not answered(cls.map_clouds, lines,
                                                     cls.scans[-1].header.stamp, cls.scans):
            return False
        processed = cls.schedule.expected(contract.failed_stamps(lines, cls.scans))
        if not processed:
            return True  # every lookup failed: no map to wait for (the tests say so)
        last = cls.scans[processed[-1][0]].header.stamp
        return all(collector.stamps()[-1:] == [last]
                   for collector in (cls.map_clouds, cls.map_markers))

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
        markers, clouds = self.markers.messages(), self.clouds.messages()
        placed = [scan for scan in self.scans
                  if not contract.stamp_in(scan.header.stamp, self.failed)]
        self.assertEqual(len(clouds), len(placed))
        self.assertEqual(len(markers), len(clouds))
        for scan, marker, cloud in zip(placed, markers, clouds):
            self.assert_cloud_is_marker(cloud, marker)
            reference, _ = references.reference_fixed_points(self.core, 'map', scan)
            np.testing.assert_allclose(cloud_xyz(cloud)[:, :2], reference, rtol=0, atol=1e-4)
            self.assertEqual(cloud.header.stamp, scan.header.stamp)

    def test_the_accumulated_cloud_is_the_map(self):
        clouds = self.map_clouds.messages()
        expected_stamps = [self.scans[index].header.stamp for index, _ in self.expected_map]
        positions = contract.map_positions([cloud.header.stamp for cloud in clouds],
                                           expected_stamps)
        contract.map_positions(self.map_markers.stamps(), expected_stamps)
        print('%d of %d map clouds came' % (len(clouds), len(expected_stamps)))
        self.assert_cloud_is_marker(clouds[-1], self.map_markers.last())
        sizes = np.cumsum([len(points) for _, points in self.expected_map])
        self.assertEqual([cloud.width for cloud in clouds], [sizes[i] for i in positions])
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
        self.assertEqual(contract.output_problems(self.nodes[2].stdout_lines(),
                                                  contract.laser_startup_lines(), allowed=()),
                         [])


if __name__ == '__main__':
    rospy.init_node('laserscan_cloud_test')
    rostest.rosrun(PACKAGE, 'laserscan_cloud', TestPublishCloud)
