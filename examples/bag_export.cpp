// bag_export — one topic of a recording into the files the other lidarloc tools read.
//
//   bag_export BAG --topic T --out DIR [--frames PARENT,CHILD]
//
//   sensor_msgs/LaserScan        DIR/scans.jsonl  one LaserScan object per line: "stamp" (s) and the
//                                                 sensor_msgs/LaserScan field names (what
//                                                 `relocalize --requests` reads); non-finite
//                                                 ranges as null, "intensities" only when present
//   sensor_msgs/PointCloud2      DIR/NNNNNN.pcd   binary PCD, every field kept (NNNNNN = message
//                                                 index from 0), and DIR/stamps.txt (index stamp)
//   velodyne_msgs/VelodyneScan   DIR/packets.bin  the 1206-byte packets back to back, and
//                                DIR/packets.txt  scan_index packet_index stamp_sec stamp_nanosec
//                                                 (what `lidar_check --scan-index` reads)
//   nav_msgs/Odometry, tf        DIR/poses.txt    t x y yaw (tf: the edge --frames names, else the
//                                                 moving edge with the most samples)
//
// Prints one JSON object: {"file", "topic", "type", "messages", "out", "files"}.
// Exit codes: 0 ok; 1 unreadable or malformed bag or unwritable output (reason on stderr);
// 2 bad arguments (also: a topic of a type bag_export does not convert).
#include <charconv>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <sys/stat.h>

#include "common/cli.hpp"
#include "common/json_writer.hpp"
#include "lidarloc/io/bag/bag.hpp"

using namespace lidarloc;

namespace {

/// Appends a number the way Python's repr() prints it (shortest round trip; scientific notation
/// below 1e-4 and from 1e16), so that the exported lines match files written by Python tools.
template <typename T>
void append_repr(std::string& out, T v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char sci[64];
  const auto res = std::to_chars(sci, sci + sizeof sci, v, std::chars_format::scientific);
  std::string s(sci, res.ptr);
  std::string sign;
  if (s[0] == '-') {
    sign = "-";
    s.erase(0, 1);
  }
  const std::size_t e = s.find('e');
  const int exp10 = std::atoi(s.c_str() + e + 1);
  std::string digits = s.substr(0, e);
  if (digits.size() > 1) digits.erase(1, 1);  // drop the '.'
  while (digits.size() > 1 && digits.back() == '0') digits.pop_back();
  const int decpt = exp10 + 1;
  out += sign;
  if (v == T(0)) {
    out += "0.0";
  } else if (decpt > -4 && decpt <= 16) {
    if (decpt <= 0) {
      out += "0." + std::string(std::size_t(-decpt), '0') + digits;
    } else if (std::size_t(decpt) >= digits.size()) {
      out += digits + std::string(std::size_t(decpt) - digits.size(), '0') + ".0";
    } else {
      out += digits.substr(0, std::size_t(decpt)) + "." + digits.substr(std::size_t(decpt));
    }
  } else {
    out += digits.substr(0, 1);
    if (digits.size() > 1) out += "." + digits.substr(1);
    char ex[16];
    std::snprintf(ex, sizeof ex, "e%c%02d", exp10 < 0 ? '-' : '+', std::abs(exp10));
    out += ex;
  }
}

void key(std::string& out, const char* k) {
  out += out.size() > 1 ? ", \"" : "\"";
  out += k;
  out += "\": ";
}

/// A ROS time as Python's rospy Time.to_sec() gives it: sec + nsec / 1e9.
double to_sec(std::int64_t ns) {
  const std::int64_t s = ns >= 0 ? ns / 1000000000 : -((-ns + 999999999) / 1000000000);
  return double(s) + double(ns - s * 1000000000) / 1e9;
}

void scan_line(const LaserScanMsg& m, std::string& out) {
  const LaserScan& s = m.scan;
  out = "{";
  key(out, "stamp");
  append_repr(out, to_sec(m.header.stamp_ns));
  key(out, "frame_id");
  cli::append_json_string(out, m.header.frame_id);
  const std::pair<const char*, float> scalars[] = {
      {"angle_min", s.angle_min},         {"angle_max", s.angle_max}, {"angle_increment", s.angle_increment},
      {"time_increment", s.time_increment}, {"scan_time", s.scan_time}, {"range_min", s.range_min},
      {"range_max", s.range_max}};
  for (const auto& [k, v] : scalars) {
    key(out, k);
    append_repr(out, double(v));
  }
  const auto array = [&out](const char* k, const std::vector<float>& a) {
    key(out, k);
    out += '[';
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (i) out += ", ";
      append_repr(out, a[i]);
    }
    out += ']';
  };
  array("ranges", s.ranges);
  if (!s.intensities.empty()) array("intensities", s.intensities);
  out += "}\n";
}

struct Output {
  std::FILE* f = nullptr;
  std::string path;
  ~Output() {
    if (f) std::fclose(f);
  }
  bool open(const std::string& p, const char* mode) {
    path = p;
    f = std::fopen(p.c_str(), mode);
    return f != nullptr;
  }
  bool close() {
    const bool ok = f != nullptr && std::fclose(f) == 0;
    f = nullptr;
    return ok;
  }
};

int fail(const std::string& why) {
  std::fprintf(stderr, "bag_export: %s\n", why.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Args args(argc, argv, "bag_export BAG --topic T --out DIR [--frames PARENT,CHILD]",
                 {{"--topic", "T", "the topic to export"},
                  {"--out", "DIR", "output folder (created when missing)"},
                  {"--frames", "PARENT,CHILD", "tf topics: the transform to write to poses.txt"}});
  const std::string topic = args.get_string("--topic"), dir = args.get_string("--out");
  if (args.ok() && args.positional().size() != 1) args.set_error("exactly one BAG is needed");
  if (args.ok() && topic.empty()) args.set_error("--topic T is required");
  if (args.ok() && dir.empty()) args.set_error("--out DIR is required");
  std::string parent, child;
  if (args.has("--frames")) {
    const std::string f = args.get_string("--frames");
    const std::size_t c = f.find(',');
    if (c == std::string::npos || c == 0 || c + 1 == f.size()) args.set_error("--frames needs PARENT,CHILD");
    else {
      parent = std::string(TfBuffer::normalise(f.substr(0, c)));
      child = std::string(TfBuffer::normalise(f.substr(c + 1)));
    }
  }
  if (!args.ok()) return args.fail();
  const std::string path = args.positional().front();
  auto opened = BagReader::open(path);
  if (!opened.ok()) return fail(opened.error_message());
  BagReader& bag = opened.value();
  const int t = bag.find_topic(topic);
  if (t < 0) {
    std::string names;
    for (const BagTopic& x : bag.topics()) names += (names.empty() ? "" : ", ") + x.name;
    std::fprintf(stderr, "bag_export: %s: no topic %s (topics: %s)\n", path.c_str(), topic.c_str(), names.c_str());
    return 2;
  }
  const BagTopic& info = bag.topics()[std::size_t(t)];
  const MessageKind kind = message_kind(info.type);
  if (kind == MessageKind::unknown || kind == MessageKind::imu || info.encoding == MessageEncoding::unknown) {
    std::fprintf(stderr, "bag_export: %s: topic %s is %s (%s): not one bag_export converts\n", path.c_str(), topic.c_str(),
                 info.type.c_str(), info.serialization.c_str());
    return 2;
  }
  if (::mkdir(dir.c_str(), 0777) != 0) {
    struct stat st {};
    if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) return fail("cannot create the folder " + dir);
  }
  Status s = bag.begin({std::uint32_t(t)});
  if (!s.ok()) return fail(s.message());

  std::vector<std::string> files;
  std::size_t n = 0;
  BagMessage m;
  std::string line;
  const auto context = [&](const Status& st) { return path + ": " + topic + " message " + std::to_string(n) + ": " + st.message(); };
  Output out, aux;
  TfBuffer poses;
  if (kind == MessageKind::laser_scan) {
    if (!out.open(dir + "/scans.jsonl", "w")) return fail("cannot write " + out.path);
    files.push_back("scans.jsonl");
    LaserScanMsg msg;
    for (; bag.next(m); ++n) {
      if (!(s = decode_laser_scan(m.data, info.encoding, msg)).ok()) return fail(context(s));
      scan_line(msg, line);
      std::fputs(line.c_str(), out.f);
    }
  } else if (kind == MessageKind::point_cloud2) {
    if (!aux.open(dir + "/stamps.txt", "w")) return fail("cannot write " + aux.path);
    files.push_back("stamps.txt");
    files.push_back("NNNNNN.pcd");
    PointCloud2Msg msg;
    std::string buffer;
    for (; bag.next(m); ++n) {
      if (!(s = decode_point_cloud2(m.data, info.encoding, msg)).ok()) return fail(context(s));
      char name[32];
      std::snprintf(name, sizeof name, "%06zu.pcd", n);
      if (!(s = write_cloud2_pcd(dir + "/" + name, msg, buffer)).ok()) return fail(context(s));
      std::fprintf(aux.f, "%zu %.9f\n", n, to_sec(msg.header.stamp_ns));
    }
  } else if (kind == MessageKind::velodyne_scan) {
    if (!out.open(dir + "/packets.bin", "wb") || !aux.open(dir + "/packets.txt", "w"))
      return fail("cannot write in " + dir);
    files.push_back("packets.bin");
    files.push_back("packets.txt");
    std::fprintf(aux.f, "# scan_index packet_index stamp_sec stamp_nanosec  (payloads of 1206 bytes, concatenated in this order in packets.bin)\n");
    VelodyneScanMsg msg;
    for (; bag.next(m); ++n) {
      if (!(s = decode_velodyne_scan(m.data, info.encoding, msg)).ok()) return fail(context(s));
      for (std::size_t k = 0; k < msg.packets.size(); ++k) {
        const VelodynePacketRef& p = msg.packets[k];
        std::fwrite(p.data, 1, velodyne_packet_bytes, out.f);
        std::fprintf(aux.f, "%zu %zu %" PRId64 " %" PRId64 "\n", n, k, p.stamp_ns / 1000000000, p.stamp_ns % 1000000000);
      }
    }
  } else {  // odometry and tf: collected, then written
    OdometryMsg od;
    TfMsg tf;
    for (; bag.next(m); ++n) {
      if (kind == MessageKind::odometry) {
        if (!(s = decode_odometry(m.data, info.encoding, od)).ok()) return fail(context(s));
        poses.add(od.header.frame_id, od.child_frame_id, od.header.stamp_ns, od.position, od.orientation, false);
      } else {
        if (!(s = decode_tf(m.data, info.encoding, tf)).ok()) return fail(context(s));
        poses.add(tf, false);
      }
    }
  }
  if (!bag.status().ok()) return fail(bag.status().message());
  if (kind == MessageKind::odometry || kind == MessageKind::tf) {
    const TfBuffer::Edge* edge = nullptr;
    for (const TfBuffer::Edge& e : poses.edges()) {
      if (!child.empty()) {
        if (e.child == child && (parent.empty() || e.parent == parent)) edge = &e;
      } else if (edge == nullptr || (!e.constant && (edge->constant || e.samples.size() > edge->samples.size()))) {
        edge = &e;
      }
    }
    if (edge == nullptr) return fail(path + ": " + topic + ": no transform" + (child.empty() ? "" : " " + parent + " -> " + child));
    if (!out.open(dir + "/poses.txt", "w")) return fail("cannot write " + out.path);
    files.push_back("poses.txt");
    std::fprintf(out.f, "# t x y yaw   (%s -> %s)\n", edge->parent.c_str(), edge->child.c_str());
    for (const TfBuffer::Sample& p : edge->samples)
      std::fprintf(out.f, "%.6f %.6f %.6f %.6f\n", to_sec(p.stamp_ns), p.translation.x(), p.translation.y(), yaw_of(p.rotation));
  }
  if ((out.f && !out.close()) || (aux.f && !aux.close())) return fail("cannot finish writing in " + dir);
  std::string list = "[";
  for (const std::string& f : files) {
    if (list.size() > 1) list += ", ";
    cli::append_json_string(list, f);
  }
  list += "]";
  cli::JsonLine j;
  j.add("file", path).add("topic", topic).add("type", info.type).add("messages", static_cast<unsigned long long>(n))
      .add("out", dir).add_raw("files", list);
  std::printf("%s\n", j.str().c_str());
  return 0;
}
