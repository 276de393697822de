#!/usr/bin/python3
"""Writes the ROS 1 bag fixtures of tests/bag with Debian's python3-rosbag (the real writer).

usage: /usr/bin/python3 scripts/bag_fixtures/make_ros1.py OUT_DIR
Needs python3-rosbag, python3-sensor-msgs, python3-nav-msgs, python3-tf2-msgs (scripts/install_deps.sh).
Writes ros1_none.bag, ros1_bz2.bag, ros1_lz4.bag (the same messages, chunks of 4 KiB so that there
are several) and ros1_v12.bag (a '#ROSRECORD V1.2' header only). The content follows the formulas
tests/bag/test_fixtures.cpp checks:
  /scan   sensor_msgs/LaserScan  k = 0..9, stamp 100 + k/10 s, frame_id 'abcdefg'[:k % 8],
          ranges[i] = k + i/4 (i < 5 + k), intensities empty for odd k, else ranges * 2
  /cloud  sensor_msgs/PointCloud2 k = 0..3: k even: unorganised x y z intensity float32 + u16 ring
          (point_step 15, unaligned); k odd: organised 2 x 3 x y z float64, NaN where (r + c) % 3 == 0;
          k == 3 is big-endian. Point i: x = i + k, y = -i, z = 0.5 i
  /depth  sensor_msgs/PointCloud2 one cloud without x/y/z (a 'range' float32 field)
  /odom   nav_msgs/Odometry k = 0..4: x = k, y = 2k, yaw = 0.1 k, frame odom -> base_link
  /imu    sensor_msgs/Imu k = 0..2: angular_velocity z = k
  /tf     tf2_msgs/TFMessage odom -> base_link as /odom, and base_link -> laser (0.1, 0, 0.2) fixed;
          written from two connections (callerids /a and /b)
  /tf_old tf/tfMessage one message, /map -> /odom identity
  /velodyne velodyne_msgs/VelodyneScan 2 messages of 3 packets, packet byte j = (j + p) % 256
  /custom my_msgs/Unknown 1 message (listed, never decoded)
"""
import math
import struct
import sys

import genpy.dynamic
import rosbag
import rospy
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, LaserScan, PointCloud2, PointField
from tf2_msgs.msg import TFMessage

VELODYNE_DEF = """std_msgs/Header header
VelodynePacket[] packets
================================================================================
MSG: velodyne_msgs/VelodynePacket
time stamp
uint8[1206] data
================================================================================
MSG: std_msgs/Header
uint32 seq
time stamp
string frame_id
"""
TFOLD_DEF = """geometry_msgs/TransformStamped[] transforms
================================================================================
MSG: geometry_msgs/TransformStamped
std_msgs/Header header
string child_frame_id
Transform transform
================================================================================
MSG: std_msgs/Header
uint32 seq
time stamp
string frame_id
================================================================================
MSG: geometry_msgs/Transform
Vector3 translation
Quaternion rotation
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
================================================================================
MSG: geometry_msgs/Quaternion
float64 x
float64 y
float64 z
float64 w
"""
UNKNOWN_DEF = "int32 value\n"

VelodyneScan = genpy.dynamic.generate_dynamic("velodyne_msgs/VelodyneScan", VELODYNE_DEF)["velodyne_msgs/VelodyneScan"]
TfOld = genpy.dynamic.generate_dynamic("tf/tfMessage", TFOLD_DEF)["tf/tfMessage"]
Unknown = genpy.dynamic.generate_dynamic("my_msgs/Unknown", UNKNOWN_DEF)["my_msgs/Unknown"]


def t(sec):
    return rospy.Time.from_sec(sec)


def scan(k):
    m = LaserScan()
    m.header.seq = k
    m.header.stamp = t(100 + k / 10)
    m.header.frame_id = "abcdefg"[: k % 8]
    m.angle_min, m.angle_max, m.angle_increment = -1.0, 1.0, 0.5
    m.time_increment, m.scan_time, m.range_min, m.range_max = 0.001, 0.1, 0.05, 30.0
    m.ranges = [k + i / 4 for i in range(5 + k)]
    m.intensities = [] if k % 2 else [2 * r for r in m.ranges]
    return m


def cloud(k):
    m = PointCloud2()
    m.header.stamp = t(100.05 + k / 10)
    m.header.frame_id = "lidar"
    big = k == 3
    end = ">" if big else "<"
    if k % 2 == 0:
        m.height, m.width = 1, 4
        m.fields = [PointField("x", 0, 7, 1), PointField("y", 4, 7, 1), PointField("z", 8, 7, 1),
                    PointField("ring", 12, 4, 1), PointField("intensity", 14, 2, 1)]
        m.point_step = 15
        data = b"".join(struct.pack(end + "fffHB", i + k, -i, 0.5 * i, i, 10 * i) for i in range(4))
    else:
        m.height, m.width = 2, 3
        m.fields = [PointField("x", 0, 8, 1), PointField("y", 8, 8, 1), PointField("z", 16, 8, 1)]
        m.point_step = 24
        pts = []
        for r in range(2):
            for c in range(3):
                i = 3 * r + c
                v = (math.nan,) * 3 if (r + c) % 3 == 0 else (i + k, -i, 0.5 * i)
                pts.append(struct.pack(end + "ddd", *v))
        data = b"".join(pts)
    m.is_bigendian = big
    m.row_step = m.point_step * m.width
    m.data = data
    m.is_dense = False
    return m


def depth():
    m = PointCloud2()
    m.header.stamp = t(100.5)
    m.header.frame_id = "depth"
    m.height, m.width = 1, 2
    m.fields = [PointField("range", 0, 7, 1)]
    m.point_step, m.row_step = 4, 8
    m.data = struct.pack("<ff", 1.5, 2.5)
    return m


def quat(yaw):
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def odom(k):
    m = Odometry()
    m.header.stamp = t(100 + k / 4)
    m.header.frame_id = "odom"
    m.child_frame_id = "base_link"
    m.pose.pose.position.x, m.pose.pose.position.y = float(k), 2.0 * k
    q = m.pose.pose.orientation
    q.x, q.y, q.z, q.w = quat(0.1 * k)
    m.pose.covariance = [float(i) for i in range(36)]
    m.twist.twist.linear.x = 0.5
    return m


def transform(parent, child, stamp, xyz, yaw):
    ts = TransformStamped()
    ts.header.stamp = t(stamp)
    ts.header.frame_id = parent
    ts.child_frame_id = child
    ts.transform.translation.x, ts.transform.translation.y, ts.transform.translation.z = xyz
    r = ts.transform.rotation
    r.x, r.y, r.z, r.w = quat(yaw)
    return ts


def write(path, compression):
    with rosbag.Bag(path, "w", compression=compression, chunk_threshold=4096) as bag:
        for k in range(10):
            bag.write("/scan", scan(k), t(100 + k / 10 + 0.001))
        for k in range(4):
            bag.write("/cloud", cloud(k), t(100.05 + k / 10 + 0.001))
        bag.write("/depth", depth(), t(100.5))
        for k in range(5):
            bag.write("/odom", odom(k), t(100 + k / 4))
            tf = TFMessage([transform("odom", "base_link", 100 + k / 4, (float(k), 2.0 * k, 0.0), 0.1 * k),
                            transform("base_link", "laser", 100 + k / 4, (0.1, 0.0, 0.2), 0.0)])
            header = {"callerid": "/a" if k % 2 == 0 else "/b", "topic": "/tf", "type": "tf2_msgs/TFMessage",
                      "md5sum": TFMessage._md5sum, "message_definition": TFMessage._full_text, "latching": "0"}
            bag.write("/tf", tf, t(100 + k / 4), connection_header=header)
        for k in range(3):
            m = Imu()
            m.header.stamp = t(100 + k)
            m.header.frame_id = "imu"
            m.orientation.w = 1.0
            m.angular_velocity.z = float(k)
            bag.write("/imu", m, t(100 + k))
        old = TfOld()
        old.transforms = [transform("/map", "/odom", 100.0, (0.0, 0.0, 0.0), 0.0)]
        bag.write("/tf_old", old, t(100.0))
        for k in range(2):
            v = VelodyneScan()
            v.header.stamp = t(100 + k / 10)
            v.header.frame_id = "velodyne"
            pk = []
            for p in range(3):
                P = VelodyneScan._slot_types  # noqa: F841 (documentation of the type)
                pkt = genpy.dynamic.generate_dynamic("velodyne_msgs/VelodyneScan", VELODYNE_DEF)["velodyne_msgs/VelodynePacket"]()
                pkt.stamp = t(100 + k / 10 + p / 1000)
                pkt.data = bytes((j + p) % 256 for j in range(1206))
                pk.append(pkt)
            v.packets = pk
            bag.write("/velodyne", v, t(100 + k / 10))
        u = Unknown()
        u.value = 7
        bag.write("/custom", u, t(100.2))


def main():
    out = sys.argv[1]
    write(out + "/ros1_none.bag", "none")
    write(out + "/ros1_bz2.bag", "bz2")
    write(out + "/ros1_lz4.bag", "lz4")
    with open(out + "/ros1_v12.bag", "wb") as f:
        f.write(b"#ROSRECORD V1.2\n" + b"\0" * 64)


if __name__ == "__main__":
    main()
