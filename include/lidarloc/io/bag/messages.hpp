#pragma once
/// @file
/// Decoders of the sensor messages lidarloc uses, from a bag payload (BagMessage::data) in ROS 1
/// serialization or ROS 2 CDR, without generated message code.
///
/// Wire formats:
///  - ROS 1: little-endian, packed (no alignment); strings and variable arrays are a u32 count then
///    the elements; fixed arrays have no count. std_msgs/Header is seq (u32), stamp (u32 s, u32 ns),
///    frame_id.
///  - CDR (ROS 2): a 4-byte encapsulation header (byte 1: 0 big-endian CDR, 1 little-endian CDR,
///    6/7 the same in XCDR2, where 8-byte values align to 4), then every primitive aligned to its
///    size relative to the end of that header; strings are a u32 length counting the NUL, then the
///    bytes and the NUL. std_msgs/Header is stamp (i32 s, u32 ns), frame_id.
///
/// Messages: sensor_msgs/LaserScan (into lidarloc's LaserScan), sensor_msgs/PointCloud2 (a
/// PointView straight over the payload), velodyne_msgs/VelodyneScan (its 1206-byte packets for
/// Vlp16Decoder, in place), nav_msgs/Odometry, sensor_msgs/Imu, tf2_msgs/TFMessage and ROS 1
/// tf/tfMessage. `message_kind(type)` maps a stored type name (either spelling) to the decoder;
/// other types are MessageKind::unknown: list them, skip them.
///
/// Errors: a payload that is cut short, declares more elements than it holds, or has an unknown
/// encapsulation returns a Status naming the message type and the byte offset; nothing is
/// allocated from a declared count before it was checked against the bytes present.
///
/// Heap: decoding into the same message object reuses its vectors and strings (no allocation in
/// steady state). Views and packet pointers borrow the payload: they are valid while it is (until
/// the next BagReader::next()). Thread safety: the functions are reentrant.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/point_buffer.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/io/bag/bag_reader.hpp"
#include "lidarloc/core/laser_scan.hpp"

namespace lidarloc {

/// The message types lidarloc decodes.
#define LIDARLOC_MESSAGE_KIND(X) \
  X(unknown)       /* listed, skipped */ \
  X(laser_scan)    /* sensor_msgs/LaserScan */ \
  X(point_cloud2)  /* sensor_msgs/PointCloud2 */ \
  X(velodyne_scan) /* velodyne_msgs/VelodyneScan */ \
  X(odometry)      /* nav_msgs/Odometry */ \
  X(imu)           /* sensor_msgs/Imu */ \
  X(tf)            /* tf2_msgs/TFMessage, tf/tfMessage */
LIDARLOC_ENUM(MessageKind, std::uint8_t, LIDARLOC_MESSAGE_KIND)

/// The kind of a stored type name: "sensor_msgs/LaserScan" and "sensor_msgs/msg/LaserScan" alike.
MessageKind message_kind(std::string_view type);

/// std_msgs/Header (ROS 1 seq is 0 for ROS 2).
struct MessageHeader {
  std::int64_t stamp_ns = 0;  ///< ns since the epoch
  std::string frame_id;       ///< as stored (ROS 1 tf frames may start with '/')
  std::uint32_t seq = 0;
  double stamp() const { return double(stamp_ns) * 1e-9; }  ///< s
};

struct LaserScanMsg {
  MessageHeader header;
  LaserScan scan;  ///< scan.stamp = header.stamp()
};

/// sensor_msgs/PointField.
struct PointField {
  std::string name;
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;  ///< 1 int8 … 7 float32, 8 float64
  std::uint32_t count = 1;
};

/// sensor_msgs/PointCloud2 with `data` borrowed from the payload.
struct PointCloud2Msg {
  MessageHeader header;
  std::uint32_t height = 0, width = 0;
  std::vector<PointField> fields;
  bool is_bigendian = false;
  std::uint32_t point_step = 0, row_step = 0;
  Span<const std::uint8_t> data;
  bool is_dense = false;

  std::size_t size() const { return std::size_t(height) * width; }

  /// A PointView of the cloud (x, y, z, intensity, ring, time as view_of_buffer names them). A
  /// little-endian cloud without row padding is viewed in place, unaligned point_step and NaN
  /// points included; a big-endian cloud, or one with padded rows, is first rewritten into
  /// `scratch` in host order (reused: no allocation once it is large enough).
  Result<PointView> view(std::vector<std::uint8_t>& scratch) const;
  /// As view(), for clouds that need no copy; an error says when a copy would be needed.
  Result<PointView> view_in_place() const;
};

/// One velodyne_msgs/VelodynePacket: its stamp and a pointer to the 1206 payload bytes.
struct VelodynePacketRef {
  std::int64_t stamp_ns = 0;
  const std::uint8_t* data = nullptr;  ///< 1206 bytes (vlp16_packet_size), borrowed
};
constexpr std::size_t velodyne_packet_bytes = 1206;

struct VelodyneScanMsg {
  MessageHeader header;
  std::vector<VelodynePacketRef> packets;
};

/// geometry_msgs/Transform(Stamped): T_parent_child, parent = header.frame_id.
struct TransformMsg {
  MessageHeader header;
  std::string child_frame_id;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  ///< as stored (not normalised)
};

struct TfMsg {
  /// The transforms; entries past `count` are kept for reuse.
  std::vector<TransformMsg> transforms;
  std::size_t count = 0;
};

struct OdometryMsg {
  MessageHeader header;  ///< frame_id: the odometry frame
  std::string child_frame_id;  ///< the body frame
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  std::array<double, 36> pose_covariance{};
  Eigen::Vector3d linear_velocity = Eigen::Vector3d::Zero();   ///< m/s, child frame
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  ///< rad/s, child frame
  std::array<double, 36> twist_covariance{};
};

struct ImuMsg {
  MessageHeader header;
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  std::array<double, 9> orientation_covariance{};
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();     ///< rad/s
  std::array<double, 9> angular_velocity_covariance{};
  Eigen::Vector3d linear_acceleration = Eigen::Vector3d::Zero();  ///< m/s²
  std::array<double, 9> linear_acceleration_covariance{};
};

Status decode_laser_scan(Span<const std::uint8_t> payload, MessageEncoding encoding, LaserScanMsg& out);
Status decode_point_cloud2(Span<const std::uint8_t> payload, MessageEncoding encoding, PointCloud2Msg& out);
Status decode_velodyne_scan(Span<const std::uint8_t> payload, MessageEncoding encoding, VelodyneScanMsg& out);
Status decode_odometry(Span<const std::uint8_t> payload, MessageEncoding encoding, OdometryMsg& out);
Status decode_imu(Span<const std::uint8_t> payload, MessageEncoding encoding, ImuMsg& out);
Status decode_tf(Span<const std::uint8_t> payload, MessageEncoding encoding, TfMsg& out);

/// Planar yaw of a quaternion (rad, (−π, π]): atan2(2(wz + xy), 1 − 2(y² + z²)).
inline double yaw_of(const Eigen::Quaterniond& q) {
  return std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()), 1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z()));
}

}  // namespace lidarloc
