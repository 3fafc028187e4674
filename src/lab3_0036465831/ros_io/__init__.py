"""ROS message and bag I/O: frame ids, marker building, reading and writing bags."""
