#pragma once
// A minimal ROS 1 bag v2.0 writer for the tool tests: it turns the files a test already has (PCD
// frames, poses) into a recording, so that a tool's `--bag` answers can be compared with its
// answers on the files. One uncompressed chunk per message, each connection record in the chunk
// of its topic's first message, no index section — a bag as a killed recorder leaves it, which the
// reader walks record by record (docs/algorithms/bag.md). The real writers' byte-exact fixtures
// are in tests/bag/data; this one is only for content a test generates. Test-only code.
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/laser_scan.hpp"

namespace lidarloc::test {

namespace ros1_wire {
inline void u8(std::string& s, std::uint8_t v) { s += char(v); }
inline void u32(std::string& s, std::uint32_t v) { s.append(reinterpret_cast<const char*>(&v), 4); }
inline void f64(std::string& s, double v) { s.append(reinterpret_cast<const char*>(&v), 8); }
inline void str(std::string& s, const std::string& v) {
  u32(s, std::uint32_t(v.size()));
  s += v;
}
inline void time(std::string& s, std::int64_t ns) {
  u32(s, std::uint32_t(ns / 1000000000));
  u32(s, std::uint32_t(ns % 1000000000));
}
/// std_msgs/Header: seq, stamp, frame_id.
inline void header(std::string& s, std::int64_t stamp_ns, const std::string& frame) {
  u32(s, 0);
  time(s, stamp_ns);
  str(s, frame);
}
}  // namespace ros1_wire

/// sensor_msgs/PointCloud2 of a cloud: x y z (float32), intensity (float32), ring (uint16) and
/// time (float64) when the cloud has them; unorganised, little-endian, packed (unaligned) points.
inline std::string ros1_point_cloud2(std::int64_t stamp_ns, const std::string& frame, const PointCloud<float>& c) {
  using namespace ros1_wire;
  struct Field {
    const char* name;
    std::uint8_t type, size;
  };
  std::vector<Field> fields = {{"x", 7, 4}, {"y", 7, 4}, {"z", 7, 4}};
  if (c.has_intensity) fields.push_back({"intensity", 7, 4});
  if (c.has_ring) fields.push_back({"ring", 4, 2});
  if (c.has_time) fields.push_back({"time", 8, 8});
  std::string s;
  header(s, stamp_ns, frame);
  u32(s, 1);
  u32(s, std::uint32_t(c.size()));
  u32(s, std::uint32_t(fields.size()));
  std::uint32_t step = 0;
  for (const Field& f : fields) {
    str(s, f.name);
    u32(s, step);
    u8(s, f.type);
    u32(s, 1);
    step += f.size;
  }
  u8(s, 0);  // is_bigendian
  u32(s, step);
  u32(s, step * std::uint32_t(c.size()));
  u32(s, step * std::uint32_t(c.size()));
  for (std::size_t i = 0; i < c.size(); ++i) {
    for (const float v : {c.x[i], c.y[i], c.z[i]}) s.append(reinterpret_cast<const char*>(&v), 4);
    if (c.has_intensity) s.append(reinterpret_cast<const char*>(&c.intensity[i]), 4);
    if (c.has_ring) s.append(reinterpret_cast<const char*>(&c.ring[i]), 2);
    if (c.has_time) f64(s, c.time[i]);
  }
  u8(s, 1);  // is_dense
  return s;
}

/// sensor_msgs/LaserScan of a scan (float32 fields as in the message), stamped `stamp_ns`.
inline std::string ros1_laser_scan(std::int64_t stamp_ns, const std::string& frame, const LaserScan& scan) {
  using namespace ros1_wire;
  std::string s;
  header(s, stamp_ns, frame);
  for (const float v : {scan.angle_min, scan.angle_max, scan.angle_increment, scan.time_increment, scan.scan_time,
                        scan.range_min, scan.range_max})
    s.append(reinterpret_cast<const char*>(&v), 4);
  for (const std::vector<float>* a : {&scan.ranges, &scan.intensities}) {
    u32(s, std::uint32_t(a->size()));
    if (!a->empty()) s.append(reinterpret_cast<const char*>(a->data()), 4 * a->size());
  }
  return s;
}

/// tf2_msgs/TFMessage with one transform T_parent_child.
inline std::string ros1_tf(std::int64_t stamp_ns, const std::string& parent, const std::string& child,
                           const Eigen::Isometry3d& T) {
  using namespace ros1_wire;
  std::string s;
  u32(s, 1);
  header(s, stamp_ns, parent);
  str(s, child);
  for (int k = 0; k < 3; ++k) f64(s, T.translation()[k]);
  const Eigen::Quaterniond q(T.rotation());
  for (const double v : {q.x(), q.y(), q.z(), q.w()}) f64(s, v);
  return s;
}

/// velodyne_msgs/VelodyneScan of 1206-byte packets (one per 1206 bytes of `packets`).
inline std::string ros1_velodyne_scan(std::int64_t stamp_ns, const std::string& frame, const std::string& packets) {
  using namespace ros1_wire;
  std::string s;
  header(s, stamp_ns, frame);
  const std::size_t n = packets.size() / 1206;
  u32(s, std::uint32_t(n));
  for (std::size_t k = 0; k < n; ++k) {
    time(s, stamp_ns);
    s.append(packets, k * 1206, 1206);
  }
  return s;
}

class Ros1BagWriter {
 public:
  /// Appends a message (serialized ROS 1 payload) of `type` on `topic`, received at `time_ns`.
  void add(const std::string& topic, const std::string& type, std::int64_t time_ns, std::string payload) {
    auto it = conns_.find(topic);
    if (it == conns_.end()) it = conns_.emplace(topic, Conn{std::uint32_t(conns_.size()), type, false}).first;
    messages_.push_back({it->second.id, time_ns, std::move(payload)});
  }

  /// Writes the bag; false when the file cannot be written.
  bool write(const std::string& path) {
    using namespace ros1_wire;
    std::string out = "#ROSBAG V2.0\n", h;
    field(h, "op", std::string(1, '\x03'));
    field(h, "index_pos", bytes64(0));
    field(h, "conn_count", bytes32(std::uint32_t(conns_.size())));
    field(h, "chunk_count", bytes32(std::uint32_t(messages_.size())));
    record(out, h, std::string(4096 - h.size() - 8, ' '));
    for (const Msg& m : messages_) {
      std::string chunk;
      for (auto& [topic, c] : conns_) {
        if (c.id != m.conn || c.written) continue;
        c.written = true;
        std::string ch, cd;
        field(ch, "op", std::string(1, '\x07'));
        field(ch, "conn", bytes32(c.id));
        field(ch, "topic", topic);
        field(cd, "topic", topic);
        field(cd, "type", c.type);
        field(cd, "md5sum", "*");
        record(chunk, ch, cd);
      }
      std::string mh;
      field(mh, "op", std::string(1, '\x02'));
      field(mh, "conn", bytes32(m.conn));
      std::string t;
      time(t, m.time_ns);
      field(mh, "time", t);
      record(chunk, mh, m.payload);
      std::string kh;
      field(kh, "op", std::string(1, '\x05'));
      field(kh, "compression", "none");
      field(kh, "size", bytes32(std::uint32_t(chunk.size())));
      record(out, kh, chunk);
    }
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) return false;
    const bool ok = std::fwrite(out.data(), 1, out.size(), f) == out.size();
    return std::fclose(f) == 0 && ok;
  }

 private:
  struct Conn {
    std::uint32_t id;
    std::string type;
    bool written;
  };
  struct Msg {
    std::uint32_t conn;
    std::int64_t time_ns;
    std::string payload;
  };
  static std::string bytes32(std::uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); }
  static std::string bytes64(std::uint64_t v) { return std::string(reinterpret_cast<const char*>(&v), 8); }
  static void field(std::string& h, const std::string& name, const std::string& value) {
    ros1_wire::u32(h, std::uint32_t(name.size() + 1 + value.size()));
    h += name + "=" + value;
  }
  static void record(std::string& out, const std::string& header, const std::string& data) {
    ros1_wire::u32(out, std::uint32_t(header.size()));
    out += header;
    ros1_wire::u32(out, std::uint32_t(data.size()));
    out += data;
  }

  std::map<std::string, Conn> conns_;
  std::vector<Msg> messages_;
};

}  // namespace lidarloc::test
