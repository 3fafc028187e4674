"""sensor_msgs/PointCloud2 of x, y, z points held as one numpy block (no rospy needed).

The layout is the one RViz's PointCloud2 display, pcl_ros (``pcl::PointXYZ``) and
octomap_server read without conversion: fields x, y, z as float32 at offsets 0, 4, 8, a
12-byte point step, one row (height 1), little-endian. ``sensor_msgs.point_cloud2``'s
``create_cloud_xyz32`` packs such a cloud one point at a time, and genpy copies the data
twice more when it serialises; ``XYZCloud`` casts the points once and writes the block
in one call, in exactly genpy's bytes.
"""
import struct

import numpy as np
from sensor_msgs.msg import PointCloud2, PointField

from lab3_0036465831.ros_io.wire import (BOOL, LENGTH, check_fields, write_block, write_header,
                                         write_string)

_FLOAT32 = np.dtype('<f4')
POINT_STEP = 12  # bytes: three float32
XYZ_FIELDS = [PointField(name=name, offset=4 * index, datatype=PointField.FLOAT32, count=1)
              for index, name in enumerate('xyz')]
# The wire layout of the fixed parts of sensor_msgs/PointCloud2, as genpy writes them.
_SIZE = struct.Struct('<2I')  # height, width
_FIELD = struct.Struct('<IBI')  # offset, datatype, count
_LAYOUT = struct.Struct('<B2I')  # is_bigendian, point_step, row_step


class XYZCloud(PointCloud2):
    """An unordered PointCloud2 of x, y, z float32 points whose data is a numpy array.

    ``set_points`` fills it; ``data`` is then the uint8 view of the float32 block, and
    ``serialize`` writes it in one call. Subscribers and bags receive a normal
    PointCloud2 (same type, md5sum and bytes).
    """

    # No __slots__ of its own: genpy reads the fields from ``self.__slots__``.

    def __init__(self) -> None:
        """Create an empty cloud with the x, y, z float32 layout."""
        super().__init__(height=1, fields=list(XYZ_FIELDS), is_bigendian=False,
                         point_step=POINT_STEP)
        self.set_points(self.header, np.empty((0, 3)))

    def set_points(self, header, xyz: np.ndarray) -> None:
        """Make the cloud hold ``xyz`` (N, 3) with the stamp and frame of ``header``.

        The header's values are copied, not the object: rospy sets ``seq`` when it
        publishes, which must not change the caller's message.
        """
        block = np.ascontiguousarray(np.asarray(xyz).reshape(-1, 3), dtype=_FLOAT32)
        self.header.stamp = header.stamp
        self.header.frame_id = header.frame_id
        self.width = len(block)
        self.row_step = POINT_STEP * len(block)
        self.data = block.reshape(-1).view(np.uint8)
        self.is_dense = bool(np.isfinite(block).all())

    def __eq__(self, other) -> bool:
        """Return whether ``other`` is a PointCloud2 with equal fields (data as bytes)."""
        if not isinstance(other, PointCloud2):
            return False
        return all(bytes(self.data) == bytes(other.data) if name == 'data'
                   else getattr(self, name) == getattr(other, name)
                   for name in PointCloud2.__slots__)

    __hash__ = None  # mutable, like every genpy message

    def serialize(self, buff) -> None:
        """Write the message into ``buff`` exactly as genpy's PointCloud2.serialize would."""
        try:
            write_header(buff, self.header)
            buff.write(_SIZE.pack(self.height, self.width))
            buff.write(LENGTH.pack(len(self.fields)))
            for field in self.fields:
                write_string(buff, field.name)
                buff.write(_FIELD.pack(field.offset, field.datatype, field.count))
            buff.write(_LAYOUT.pack(self.is_bigendian, self.point_step, self.row_step))
            data = self.data
            if isinstance(data, np.ndarray):
                write_block(buff, data, data.size)  # every point in one write
            else:
                buff.write(LENGTH.pack(len(data)))
                buff.write(bytes(data))
            buff.write(BOOL.pack(self.is_dense))
        except (struct.error, TypeError) as err:
            self._check_types(err)

    def _check_types(self, exc=None) -> None:
        """Diagnose a serialisation error field by field (genpy's check, data as bytes)."""
        data = self.data
        check_fields(self, exc, {'data': data.tobytes() if isinstance(data, np.ndarray)
                                 else data})
