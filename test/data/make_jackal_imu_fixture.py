"""Rebuild test/data/jackal_imu_rosbag2 from the public robot_localization test2.bag.

1. Copy the first SLICE_S seconds of /imu/data (sensor_msgs/Imu, 50 Hz) from the ROS 1 bag into
   a temporary ROS 1 bag, messages byte for byte (rosbags.rosbag1 Writer, same msgdef/md5).
2. Convert that with rosbags' own converter (``rosbags.convert.convert``, the library behind
   ``rosbags-convert``) into a rosbag2 directory, sqlite3 storage, version 8.

Run: .venv/bin/python test/data/make_jackal_imu_fixture.py SRC.bag
"""
import sys
import tempfile
from pathlib import Path

from rosbags.convert import convert
from rosbags.rosbag1 import Reader as Reader1, Writer as Writer1

SLICE_S = 12.0
TOPIC = '/imu/data'
DST = Path(__file__).resolve().parent / 'jackal_imu_rosbag2'


def main(src: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        sliced = Path(tmp) / 'slice.bag'
        with Reader1(src) as reader, Writer1(sliced) as writer:
            conns = [c for c in reader.connections if c.topic == TOPIC]
            c = conns[0]
            out = writer.add_connection(TOPIC, c.msgtype, msgdef=c.msgdef.data,
                                        md5sum=c.digest)
            t_end = reader.start_time + int(SLICE_S * 1e9)
            for _conn, t, raw in reader.messages(connections=conns, stop=t_end):
                writer.write(out, t, raw)
        convert([sliced], DST, dst_storage='sqlite3', dst_version=8, compress=None,
                compress_mode='file', default_typestore=None, typestore=None,
                exclude_topics=[], include_topics=[], exclude_msgtypes=[], include_msgtypes=[])


if __name__ == '__main__':
    main(sys.argv[1])
