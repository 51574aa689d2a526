"""Recordings as bags: reading, writing, synthesised field recordings (ROS-free, rosbags).

- :mod:`seat_twin.bags.io`     read/write rosbag2 (MCAP, sqlite3), bare MCAP and ROS 1 bags
- :mod:`seat_twin.bags.synth`  signal generators and the bundled bags built from the paper

Nothing here imports rclpy.
"""
from seat_twin.bags.io import (
    ACCEL_STAMPED,
    IMU,
    SUPPORTED_TYPES,
    VECTOR3_STAMPED,
    WRENCH_STAMPED,
    Series,
    bag_info,
    read_many,
    read_metadata,
    read_series,
    write_bag,
    write_series,
)

__all__ = ['ACCEL_STAMPED', 'IMU', 'VECTOR3_STAMPED', 'WRENCH_STAMPED', 'SUPPORTED_TYPES',
           'Series', 'read_series', 'read_many', 'read_metadata', 'bag_info', 'write_bag',
           'write_series']
