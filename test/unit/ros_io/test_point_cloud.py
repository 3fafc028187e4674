"""ros_io.point_cloud: XYZCloud writes genpy's bytes of the cloud read_points reads back."""
from io import BytesIO

import genpy
import numpy as np
import pytest
from sensor_msgs import point_cloud2
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header

from lab3_0036465831.ros_io.point_cloud import XYZCloud


def _serialized(message):
    buffer = BytesIO()
    message.serialize(buffer)
    return buffer.getvalue()


def _header(frame_id='map', secs=1489148239, nsecs=182371378, seq=7):
    return Header(seq=seq, stamp=genpy.Time(secs, nsecs), frame_id=frame_id)


@pytest.mark.parametrize('count', [0, 1, 1042, 200000])
def test_bytes_equal_genpy_create_cloud_xyz32(count):
    xyz = np.random.default_rng(count).normal(scale=30.0, size=(count, 3))
    header = _header()
    cloud = XYZCloud()
    cloud.set_points(header, xyz)
    cloud.header.seq = header.seq
    reference = point_cloud2.create_cloud_xyz32(header, xyz.astype(np.float32).tolist())
    reference.is_dense = True
    assert _serialized(cloud) == _serialized(reference)


def test_the_cloud_reads_back_as_the_points_in_float32():
    xyz = np.array([[1.5, -2.25, 0.0], [1e6 + 0.1, 3.0, -7.0], [0.0, 0.0, 0.0]])
    cloud = XYZCloud()
    cloud.set_points(_header('odom'), xyz)
    decoded = PointCloud2().deserialize(_serialized(cloud))
    assert type(decoded) is PointCloud2 and XYZCloud._md5sum == PointCloud2._md5sum
    assert decoded.header.frame_id == 'odom' and decoded.header.stamp == genpy.Time(
        1489148239, 182371378)
    assert (decoded.height, decoded.width, decoded.point_step, decoded.row_step) == (1, 3, 12, 36)
    assert [(f.name, f.offset, f.datatype, f.count) for f in decoded.fields] == [
        ('x', 0, PointField.FLOAT32, 1), ('y', 4, PointField.FLOAT32, 1),
        ('z', 8, PointField.FLOAT32, 1)]
    assert not decoded.is_bigendian and decoded.is_dense
    read = list(point_cloud2.read_points(decoded, field_names=('x', 'y', 'z')))
    assert read == [tuple(row) for row in xyz.astype(np.float32).astype(float).tolist()]
    assert decoded == cloud and cloud == decoded


def test_header_is_copied_and_a_nan_makes_the_cloud_not_dense():
    header = _header()
    cloud = XYZCloud()
    cloud.set_points(header, np.array([[float('nan'), 0.0, 0.0]]))
    assert cloud.header is not header and not cloud.is_dense
    cloud.header.seq = 99
    assert header.seq == 7
    cloud.set_points(header, np.zeros((0, 3)))
    assert cloud.width == 0 and cloud.is_dense and len(cloud.data) == 0


def test_a_plain_bytes_data_field_is_written_as_genpy_writes_it():
    cloud = XYZCloud()
    cloud.set_points(_header(), np.ones((2, 3)))
    reference = PointCloud2()
    for name in PointCloud2.__slots__:
        setattr(reference, name, getattr(cloud, name))
    reference.data = cloud.data.tobytes()
    cloud.data = reference.data
    assert _serialized(cloud) == _serialized(reference)


def test_a_bad_field_is_a_serialization_error_as_with_genpy():
    for message in (PointCloud2(), XYZCloud()):
        message.width = -1
        with pytest.raises(genpy.SerializationError):
            _serialized(message)
