"""Parts 1 and 2 of the laser benchmark (bench_laserscan.py): per-scan cost, map publishing.

Everything compared is measured side by side in one run, on the same scans and the same
tf2 transforms; bench_laserscan.py's docstring says what each row is.
"""
import math
import os
import time
import warnings
from io import BytesIO

SCAN_TOPIC = '/scan_front'
FIXED_FRAME = 'map'
# Per-scan cost target of the node: at most this many times the numpy floor.
TARGET_FLOOR_RATIO = 1.5


def _load(bag_path, count, skip_seconds):
    """Return ``count`` scans after ``skip_seconds`` and the map <- laser transform of each."""
    import rospy
    from lab3_0036465831.ros_io import bagio
    import tf2_py
    core = tf2_py.BufferCore(rospy.Duration(3600.0))
    # Transforms read from a bag are classes built from its definitions; tf2 warns but reads
    # them right.
    warnings.filterwarnings('ignore', message='(translation|rotation) should be of type')
    scans = []
    with bagio.open_bag(bag_path) as bag:
        start = bag.get_start_time() + skip_seconds
        for topic, message, _ in bag.read_messages(topics=['/tf', '/tf_static', SCAN_TOPIC]):
            if topic == SCAN_TOPIC:
                if message.header.stamp.to_sec() >= start and len(scans) < count:
                    scans.append(message)
                continue
            for transform in message.transforms:
                if topic == '/tf_static':
                    core.set_transform_static(transform, 'bench')
                else:
                    core.set_transform(transform, 'bench')
            if len(scans) >= count and message.transforms[0].header.stamp > scans[-1].header.stamp:
                break
    transforms = [core.lookup_transform_core(FIXED_FRAME, scan.header.frame_id,
                                             scan.header.stamp)
                  for scan in scans]
    return core, scans, transforms


def _as_the_node_receives(scan):
    """Return the scan as the node's subscription delivers it: numpy_msg(LaserScan)."""
    from rospy.numpy_msg import numpy_msg
    from sensor_msgs.msg import LaserScan
    buffer = BytesIO()
    scan.serialize(buffer)
    return numpy_msg(LaserScan)().deserialize(buffer.getvalue())


def _interleaved_best(functions, scans, transforms, repeats, chunk=50):
    """Return each function's seconds per scan: the best time of each chunk of scans over
    ``repeats`` rounds, the functions taking turns chunk by chunk (fair under a busy CPU)."""
    chunks = [(scans[i:i + chunk], transforms[i:i + chunk]) for i in range(0, len(scans), chunk)]
    best = [[math.inf] * len(chunks) for _ in functions]
    for _ in range(repeats):
        for chunk_index, (chunk_scans, chunk_transforms) in enumerate(chunks):
            for function_index, function in enumerate(functions):
                started = time.perf_counter()
                for scan, transform in zip(chunk_scans, chunk_transforms):
                    function(scan, transform)
                elapsed = time.perf_counter() - started
                if elapsed < best[function_index][chunk_index]:
                    best[function_index][chunk_index] = elapsed
    return [sum(row) / len(scans) for row in best]


def _best_of(function, repeats):
    """Return the best wall time of ``repeats`` calls of ``function``, after one untimed."""
    function()  # the allocator's first large blocks fault their pages in
    best = math.inf
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - started)
    return best


class _PublishBytes:
    """What rospy's Publisher.publish does before the socket: serialize_message, getvalue."""

    def __init__(self):
        self.buffer = BytesIO()
        self.seq = 0

    def __call__(self, message):
        from rospy.msg import serialize_message
        self.seq += 1
        serialize_message(self.buffer, self.seq, message)
        data = self.buffer.getvalue()
        self.buffer.seek(0)
        self.buffer.truncate(0)
        return data


def _genpy_marker_like(marker, points):
    """Return a genpy Marker with the fields of ``marker`` and the given Point list."""
    from visualization_msgs.msg import Marker
    reference = Marker()
    for name in Marker.__slots__:
        if name != 'points':
            setattr(reference, name, getattr(marker, name))
    reference.points = points
    return reference


def bench_per_scan(bag_path, count, repeats):
    """Time the ways of turning a scan into a published marker; print a table."""
    import tf2_geometry_msgs
    import tf2_sensor_msgs
    from geometry_msgs.msg import Point, PointStamped
    from laser_geometry import LaserProjection
    from sensor_msgs import point_cloud2

    from lab3_0036465831.ros_io.markers import make_points_marker, xy_from_points
    from lab3_0036465831.ros_io.point_cloud import XYZCloud
    from lab3_0036465831.core.planar import pose_from_transform, transform_points
    from lab3_0036465831.core.scan_geometry import ScanProjector

    core, plain_scans, transforms = _load(bag_path, count, 30.0)
    # Each function gets (the scan as the node receives it, the scan as genpy gives it):
    # the node subscribes with numpy ranges, the others take the default tuples.
    scans = [(_as_the_node_receives(scan), scan) for scan in plain_scans]
    projector = ScanProjector()
    laser_projection = LaserProjection()
    marker = make_points_marker(0.08, (0.0, 0.8, 0.3, 1.0))
    marker.header.frame_id = FIXED_FRAME
    cloud = XYZCloud()
    publish_node, publish_cloud, publish_genpy = _PublishBytes(), _PublishBytes(), _PublishBytes()

    def numpy_floor(scans, transform):
        scan = scans[0]
        x, y = projector.project(scan.ranges, scan.angle_min, scan.angle_increment,
                                 scan.range_min, scan.range_max)
        return transform_points(x, y, pose_from_transform(transform.transform))

    def node(scans, transform):
        x, y = numpy_floor(scans, transform)
        marker.header.stamp = scans[0].header.stamp
        marker.points.clear()
        marker.points.extend_xy(x, y)
        return publish_node(marker)

    def node_with_cloud(scans, transform):
        data = node(scans, transform)
        cloud.set_points(marker.header, marker.points.xyz)
        publish_cloud(cloud)
        return data

    def genpy_marker(scans, transform):
        x, y = numpy_floor(scans, transform)
        marker.header.stamp = scans[0].header.stamp
        points = [Point(px, py, 0.0) for px, py in zip(x.tolist(), y.tolist())]
        return publish_genpy(_genpy_marker_like(marker, points))

    def laser_geometry_tf2(scans, transform):
        cloud = laser_projection.projectLaser(scans[1])
        cloud = tf2_sensor_msgs.do_transform_cloud(cloud, transform)
        return [Point(x, y, z) for x, y, z in
                point_cloud2.read_points(cloud, field_names=('x', 'y', 'z'))]

    def per_point(scans, transform):
        scan = scans[1]
        points = []
        angle = scan.angle_min
        for value in scan.ranges:
            if math.isfinite(value) and value != 0.0 and scan.range_min <= value < scan.range_max:
                stamped = PointStamped()
                stamped.header = scan.header
                stamped.point.x = value * math.cos(angle)
                stamped.point.y = value * math.sin(angle)
                result = tf2_geometry_msgs.do_transform_point(stamped, transform).point
                points.append(Point(result.x, result.y, 0.0))
            angle += scan.angle_increment
        return points

    def lookup(scans, transform):
        header = scans[1].header
        return core.lookup_transform_core(FIXED_FRAME, header.frame_id, header.stamp)

    # The same points from all of them, the same bytes as genpy (a benchmark of wrong
    # code would mean nothing).
    for scan, transform in zip(scans[:5], transforms[:5]):
        reference = [(p.x, p.y) for p in per_point(scan, transform)]
        publish_genpy.seq = publish_node.seq
        node_bytes = node(scan, transform)
        assert node_bytes == genpy_marker(scan, transform), 'node bytes differ from genpy'
        for got in (xy_from_points(marker.points).tolist(),
                    [(p.x, p.y) for p in laser_geometry_tf2(scan, transform)]):
            assert len(got) == len(reference) and all(
                abs(a[0] - b[0]) < 1e-4 and abs(a[1] - b[1]) < 1e-4
                for a, b in zip(got, reference))
    valid = sum(len(numpy_floor(scan, t)[0]) for scan, t in zip(scans, transforms)) / len(scans)
    rows = [
        ('numpy floor: projection + transform', numpy_floor),
        ('node: floor + ArrayMarker + serialize', node),
        ('node with ~publish_cloud (+ PointCloud2)', node_with_cloud),
        ('floor + genpy Point list + genpy Marker', genpy_marker),
        ('laser_geometry + tf2_sensor_msgs', laser_geometry_tf2),
        ('per point tf2_geometry_msgs loop', per_point),
        ('tf2 lookup at the scan stamp (all)', lookup),
    ]
    print('Per-scan cost on %d scans of %s (%d beams, %.0f valid points per scan), best of %d '
          'interleaved rounds, load average %.1f:'
          % (len(scans), os.path.basename(bag_path), len(plain_scans[0].ranges), valid, repeats,
             os.getloadavg()[0]))
    times = _interleaved_best([function for _, function in rows], scans, transforms, repeats)
    for (label, _), seconds in zip(rows, times):
        print('  %-42s %8.4f ms/scan  %6.2fx the floor'
              % (label, 1e3 * seconds, seconds / times[0]))
    ratio = times[1] / times[0]
    print('  node / numpy floor: %.2f (target <= %.1f: %s); genpy Marker / node: %.1f; '
          'laser_geometry / node: %.1f; per point / node: %.1f'
          % (ratio, TARGET_FLOOR_RATIO, 'met' if ratio <= TARGET_FLOOR_RATIO else 'NOT met',
             times[3] / times[1], times[4] / times[1], times[5] / times[1]))
    return scans, transforms, numpy_floor


def bench_map_publish(scans, transforms, numpy_floor, map_points, repeats=7):
    """Time publishing an accumulated map: ArrayMarker, PointCloud2, genpy; ms per 100k."""
    from geometry_msgs.msg import Point

    from lab3_0036465831.ros_io.markers import make_points_marker
    from lab3_0036465831.ros_io.point_cloud import XYZCloud

    marker = make_points_marker(0.08, (0.0, 0.8, 0.3, 1.0))
    marker.header.frame_id = FIXED_FRAME
    index = 0
    append_seconds = 0.0
    while len(marker.points) < map_points:
        x, y = numpy_floor(scans[index % len(scans)], transforms[index % len(transforms)])
        take = min(len(x), map_points - len(marker.points))
        started = time.perf_counter()
        marker.points.extend_xy(x[:take], y[:take])
        append_seconds += time.perf_counter() - started
        index += 1
    publish = _PublishBytes()
    cloud = XYZCloud()

    def publish_cloud():
        cloud.set_points(marker.header, marker.points.xyz)
        publish(cloud)
    marker_seconds = _best_of(lambda: publish(marker), repeats)
    cloud_seconds = _best_of(publish_cloud, repeats)
    sample = min(100000, map_points)
    points = [Point(*row) for row in marker.points.xyz[:sample].tolist()]
    reference = _genpy_marker_like(marker, points)
    genpy_seconds = _best_of(lambda: publish(reference), repeats)
    assert _serialized(reference) == _serialized(_sample_marker(marker, sample))
    per = 100000.0
    print('Publishing an accumulated map (serialize as rospy does), load average %.1f:'
          % os.getloadavg()[0])
    print('  ArrayMarker of %7d points:  %7.1f ms, %6.2f ms per 100k points of map'
          % (len(marker.points), 1e3 * marker_seconds, 1e3 * marker_seconds * per / map_points))
    print('  XYZCloud of the same points:    %7.1f ms, %6.2f ms per 100k points (cast included)'
          % (1e3 * cloud_seconds, 1e3 * cloud_seconds * per / map_points))
    print('  genpy Marker of %7d points: %7.1f ms, %6.2f ms per 100k points, %.0fx the '
          'ArrayMarker' % (sample, 1e3 * genpy_seconds, 1e3 * genpy_seconds * per / sample,
                           (genpy_seconds / sample) / (marker_seconds / map_points)))
    print('  appending %d scans to the map: %.4f ms per scan (amortised growth)'
          % (index, 1e3 * append_seconds / index))


def _serialized(message):
    """Return the bytes of ``message`` as its serialize writes them."""
    buffer = BytesIO()
    message.serialize(buffer)
    return buffer.getvalue()


def _sample_marker(marker, count):
    """Return an ArrayMarker with the header and fields of ``marker`` and its first points."""
    from lab3_0036465831.ros_io.markers import ArrayMarker, PointArray
    sample = ArrayMarker()
    for name in ArrayMarker.__slots__:
        if name != 'points':
            setattr(sample, name, getattr(marker, name))
    sample.points = PointArray()
    sample.points.extend_xyz(marker.points.xyz[:count])
    return sample
