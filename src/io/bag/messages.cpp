// Message decoders over Wire (ROS 1 serialization and CDR alike: the field order is the .msg
// order in both; only alignment, endianness and the string/header conventions differ).
#include "lidarloc/io/bag/messages.hpp"

#include <algorithm>
#include <cstring>

#include "wire.hpp"

namespace lidarloc {

using bag_detail::Wire;

MessageKind message_kind(std::string_view type) {
  // "pkg/msg/Name" (ROS 2) and "pkg/Name" (ROS 1) are the same type.
  std::string t(type);
  const std::size_t m = t.find("/msg/");
  if (m != std::string::npos) t.erase(m, 4);
  if (t == "sensor_msgs/LaserScan") return MessageKind::laser_scan;
  if (t == "sensor_msgs/PointCloud2") return MessageKind::point_cloud2;
  if (t == "velodyne_msgs/VelodyneScan") return MessageKind::velodyne_scan;
  if (t == "nav_msgs/Odometry") return MessageKind::odometry;
  if (t == "sensor_msgs/Imu") return MessageKind::imu;
  if (t == "tf2_msgs/TFMessage" || t == "tf/tfMessage") return MessageKind::tf;
  return MessageKind::unknown;
}

Status decode_laser_scan(Span<const std::uint8_t> payload, MessageEncoding encoding, LaserScanMsg& out) {
  Wire w(payload, encoding, "sensor_msgs/LaserScan");
  w.header(out.header);
  LaserScan& s = out.scan;
  s.angle_min = w.f32();
  s.angle_max = w.f32();
  s.angle_increment = w.f32();
  s.time_increment = w.f32();
  s.scan_time = w.f32();
  s.range_min = w.f32();
  s.range_max = w.f32();
  w.f32_array(s.ranges);
  w.f32_array(s.intensities);
  s.stamp = out.header.stamp();
  return w.status();
}

Status decode_point_cloud2(Span<const std::uint8_t> payload, MessageEncoding encoding, PointCloud2Msg& out) {
  Wire w(payload, encoding, "sensor_msgs/PointCloud2");
  w.header(out.header);
  out.height = w.u32();
  out.width = w.u32();
  const std::uint32_t nf = w.count(13);
  out.fields.resize(nf);
  for (PointField& f : out.fields) {
    w.str(f.name);
    f.offset = w.u32();
    f.datatype = w.u8();
    f.count = w.u32();
  }
  out.is_bigendian = w.u8() != 0;
  out.point_step = w.u32();
  out.row_step = w.u32();
  const std::uint32_t n = w.count(1);
  const std::uint8_t* d = w.bytes(n);
  out.data = Span<const std::uint8_t>(d, d ? n : 0);
  out.is_dense = w.u8() != 0;
  if (!w.ok()) {
    out.fields.clear();
    out.data = {};
  }
  return w.status();
}

Status decode_velodyne_scan(Span<const std::uint8_t> payload, MessageEncoding encoding, VelodyneScanMsg& out) {
  Wire w(payload, encoding, "velodyne_msgs/VelodyneScan");
  w.header(out.header);
  const std::uint32_t n = w.count(8 + velodyne_packet_bytes);
  out.packets.resize(n);
  for (VelodynePacketRef& p : out.packets) {
    p.stamp_ns = w.time();
    p.data = w.bytes(velodyne_packet_bytes);
  }
  if (!w.ok()) out.packets.clear();
  return w.status();
}

Status decode_odometry(Span<const std::uint8_t> payload, MessageEncoding encoding, OdometryMsg& out) {
  Wire w(payload, encoding, "nav_msgs/Odometry");
  w.header(out.header);
  w.str(out.child_frame_id);
  w.vector3(out.position);
  w.quaternion(out.orientation);
  w.f64_array(out.pose_covariance);
  w.vector3(out.linear_velocity);
  w.vector3(out.angular_velocity);
  w.f64_array(out.twist_covariance);
  return w.status();
}

Status decode_imu(Span<const std::uint8_t> payload, MessageEncoding encoding, ImuMsg& out) {
  Wire w(payload, encoding, "sensor_msgs/Imu");
  w.header(out.header);
  w.quaternion(out.orientation);
  w.f64_array(out.orientation_covariance);
  w.vector3(out.angular_velocity);
  w.f64_array(out.angular_velocity_covariance);
  w.vector3(out.linear_acceleration);
  w.f64_array(out.linear_acceleration_covariance);
  return w.status();
}

Status decode_tf(Span<const std::uint8_t> payload, MessageEncoding encoding, TfMsg& out) {
  Wire w(payload, encoding, "tf2_msgs/TFMessage");
  // Smallest TransformStamped: stamp (8), two string counts (8), 7 doubles (56).
  const std::uint32_t n = w.count(8 + 8 + 56);
  if (out.transforms.size() < n) out.transforms.resize(n);
  out.count = n;
  for (std::uint32_t k = 0; k < n && w.ok(); ++k) {
    TransformMsg& t = out.transforms[k];
    w.header(t.header);
    w.str(t.child_frame_id);
    w.vector3(t.translation);
    w.quaternion(t.rotation);
  }
  if (!w.ok()) out.count = 0;
  return w.status();
}

// ------------------------------------------------------------------------------------------------
namespace {

constexpr std::size_t kMaxViewFields = 64;

bool needs_copy(const PointCloud2Msg& c) {
  if (c.height > 1 && std::uint64_t(c.row_step) != std::uint64_t(c.width) * c.point_step) return true;
  if (!c.is_bigendian) return false;
  for (const PointField& f : c.fields)
    if (f.datatype >= 3) return true;  // multi-byte fields need a byte swap
  return false;
}

Result<PointView> view_over(const PointCloud2Msg& c, const std::uint8_t* data, std::size_t size, std::uint32_t row_step) {
  PointFieldDesc descs[kMaxViewFields];
  const std::size_t nf = std::min(c.fields.size(), kMaxViewFields);
  for (std::size_t k = 0; k < nf; ++k)
    descs[k] = PointFieldDesc{c.fields[k].name.c_str(), c.fields[k].offset, c.fields[k].datatype, c.fields[k].count};
  PointBufferLayout layout;
  layout.width = c.width;
  layout.height = c.height;
  layout.point_step = c.point_step;
  layout.row_step = row_step;
  layout.fields = descs;
  layout.field_count = nf;
  return view_of_buffer(data, size, layout);
}

}  // namespace

Result<PointView> PointCloud2Msg::view_in_place() const {
  if (needs_copy(*this))
    return Result<PointView>(ErrorCode::unsupported, "sensor_msgs/PointCloud2: a big-endian cloud or padded rows "
                                                     "need a copy: use view(scratch)");
  return view_over(*this, data.data(), data.size(), row_step);
}

Result<PointView> PointCloud2Msg::view(std::vector<std::uint8_t>& scratch) const {
  if (!needs_copy(*this)) return view_over(*this, data.data(), data.size(), row_step);
  const std::uint64_t row_bytes = std::uint64_t(width) * point_step;
  if (height > 0 && (std::uint64_t(row_step) < row_bytes ||
                     std::uint64_t(row_step) * (height - 1) + row_bytes > data.size()))
    return Result<PointView>(ErrorCode::out_of_range, "sensor_msgs/PointCloud2: " + std::to_string(height) + " rows of " +
                                                          std::to_string(row_step) + " bytes exceed the " +
                                                          std::to_string(data.size()) + " data bytes");
  if (row_bytes == 0) return view_over(*this, nullptr, 0, 0);  // no points (or point_step 0: refused there)
  scratch.resize(static_cast<std::size_t>(row_bytes * height));
  for (std::uint32_t r = 0; r < height; ++r)
    std::memcpy(scratch.data() + r * row_bytes, data.data() + std::uint64_t(r) * row_step, static_cast<std::size_t>(row_bytes));
  if (is_bigendian) {
    const std::size_t n = size();
    for (const PointField& f : fields) {
      const std::size_t bytes = size_of(static_cast<DataType>(f.datatype));
      if (bytes < 2) continue;
      if (std::uint64_t(f.offset) + std::uint64_t(bytes) * std::max<std::uint32_t>(f.count, 1) > point_step)
        return Result<PointView>(ErrorCode::out_of_range, "sensor_msgs/PointCloud2: field '" + f.name + "' lies outside point_step");
      for (std::size_t i = 0; i < n; ++i)
        for (std::uint32_t e = 0; e < std::max<std::uint32_t>(f.count, 1); ++e) {
          std::uint8_t* v = scratch.data() + i * point_step + f.offset + e * bytes;
          std::reverse(v, v + bytes);
        }
    }
  }
  return view_over(*this, scratch.data(), scratch.size(), static_cast<std::uint32_t>(row_bytes));
}

}  // namespace lidarloc
