// Writes the ROS 2 sqlite3 fixtures of tests/bag: messages serialized by eProsima Fast CDR (the
// serializer ROS 2's rmw_fastrtps uses) into rosbag2-layout sqlite3 databases of three schema
// versions, with the content formulas of make_ros1.py (see there).
//
//   g++ -std=c++17 make_ros2_sqlite.cpp -lfastcdr -lsqlite3 -lzstd -o make_ros2_sqlite
//   ./make_ros2_sqlite OUT_DIR          (scripts/bag_fixtures/make_fixtures.sh does both)
//
// OUT_DIR/ros2_split/      metadata.yaml (version 4) + two .db3 files (Foxy schema: no `schema` table)
// OUT_DIR/ros2_humble.db3  bare, `schema` + `metadata` tables, journal_mode=WAL
// OUT_DIR/ros2_iron_be.db3 bare, `message_definitions` table, every message big-endian CDR
// OUT_DIR/ros2_zmsg/       metadata.yaml zstd/message: every blob a zstd frame
// OUT_DIR/ros2_zfile/      metadata.yaml zstd/file: the database as one .db3.zstd
// OUT_DIR/not_a_bag.db3    a sqlite3 database of something else
#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <sqlite3.h>
#include <zstd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <fstream>
#include <string>
#include <vector>

using eprosima::fastcdr::Cdr;
using eprosima::fastcdr::FastBuffer;

namespace {

struct Msg {
  std::string topic;
  std::int64_t t;
  std::vector<char> data;
};

template <typename Fn>
std::vector<char> cdr(bool big, Fn&& fn) {
  std::vector<char> buf(1 << 16);
  FastBuffer fb(buf.data(), buf.size());
  Cdr c(fb, big ? Cdr::BIG_ENDIANNESS : Cdr::LITTLE_ENDIANNESS, Cdr::DDS_CDR);
  c.serialize_encapsulation();
  fn(c);
  buf.resize(c.getSerializedDataLength());
  return buf;
}

std::int64_t ns(double s) { return std::llround(s * 1e9); }
void header(Cdr& c, double stamp, const std::string& frame) {
  const std::int64_t n = ns(stamp);
  c.serialize(std::int32_t(n / 1000000000));
  c.serialize(std::uint32_t(n % 1000000000));
  c.serialize(frame);
}
void quat(Cdr& c, double yaw) {
  c.serialize(0.0);
  c.serialize(0.0);
  c.serialize(std::sin(yaw / 2));
  c.serialize(std::cos(yaw / 2));
}
void transform(Cdr& c, double stamp, const std::string& parent, const std::string& child, double x, double y, double z, double yaw) {
  header(c, stamp, parent);
  c.serialize(child);
  c.serialize(x);
  c.serialize(y);
  c.serialize(z);
  quat(c, yaw);
}
void field(Cdr& c, const char* name, std::uint32_t off, std::uint8_t type) {
  c.serialize(std::string(name));
  c.serialize(off);
  c.serialize(type);
  c.serialize(std::uint32_t(1));
}
template <typename T>
void put(std::vector<std::uint8_t>& d, T v, bool big) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big)
    for (std::size_t k = 0; k < sizeof(T) / 2; ++k) std::swap(b[k], b[sizeof(T) - 1 - k]);
  d.insert(d.end(), b, b + sizeof(T));
}

std::vector<Msg> messages(bool big_all) {
  std::vector<Msg> out;
  for (int k = 0; k < 10; ++k)
    out.push_back({"/scan", ns(100 + k / 10.0 + 0.001), cdr(big_all, [&](Cdr& c) {
                     header(c, 100 + k / 10.0, std::string("abcdefg").substr(0, std::size_t(k % 8)));
                     for (float v : {-1.0f, 1.0f, 0.5f, 0.001f, 0.1f, 0.05f, 30.0f}) c.serialize(v);
                     std::vector<float> r, in;
                     for (int i = 0; i < 5 + k; ++i) r.push_back(float(k + i / 4.0));
                     if (k % 2 == 0)
                       for (float v : r) in.push_back(2 * v);
                     c.serialize(r);
                     c.serialize(in);
                   })});
  for (int k = 0; k < 4; ++k)
    out.push_back({"/cloud", ns(100.05 + k / 10.0 + 0.001), cdr(big_all, [&](Cdr& c) {
                     header(c, 100.05 + k / 10.0, "lidar");
                     const bool big = k == 3;
                     std::vector<std::uint8_t> d;
                     std::uint32_t h, w, step;
                     if (k % 2 == 0) {
                       h = 1, w = 4, step = 15;
                       c.serialize(h);
                       c.serialize(w);
                       c.serialize(std::uint32_t(5));
                       field(c, "x", 0, 7);
                       field(c, "y", 4, 7);
                       field(c, "z", 8, 7);
                       field(c, "ring", 12, 4);
                       field(c, "intensity", 14, 2);
                       for (int i = 0; i < 4; ++i) {
                         put(d, float(i + k), big);
                         put(d, float(-i), big);
                         put(d, float(0.5 * i), big);
                         put(d, std::uint16_t(i), big);
                         put(d, std::uint8_t(10 * i), big);
                       }
                     } else {
                       h = 2, w = 3, step = 24;
                       c.serialize(h);
                       c.serialize(w);
                       c.serialize(std::uint32_t(3));
                       field(c, "x", 0, 8);
                       field(c, "y", 8, 8);
                       field(c, "z", 16, 8);
                       for (int r = 0; r < 2; ++r)
                         for (int col = 0; col < 3; ++col) {
                           const int i = 3 * r + col;
                           const bool nan = (r + col) % 3 == 0;
                           put(d, nan ? NAN : double(i + k), big);
                           put(d, nan ? NAN : double(-i), big);
                           put(d, nan ? NAN : 0.5 * i, big);
                         }
                     }
                     c.serialize(big);
                     c.serialize(step);
                     c.serialize(step * w);
                     c.serialize(d);
                     c.serialize(false);
                   })});
  for (int k = 0; k < 5; ++k) {
    out.push_back({"/odom", ns(100 + k / 4.0), cdr(big_all, [&](Cdr& c) {
                     header(c, 100 + k / 4.0, "odom");
                     c.serialize(std::string("base_link"));
                     c.serialize(double(k));
                     c.serialize(2.0 * k);
                     c.serialize(0.0);
                     quat(c, 0.1 * k);
                     for (int i = 0; i < 36; ++i) c.serialize(double(i));
                     for (double v : {0.5, 0.0, 0.0, 0.0, 0.0, 0.0}) c.serialize(v);
                     for (int i = 0; i < 36; ++i) c.serialize(0.0);
                   })});
    out.push_back({"/tf", ns(100 + k / 4.0), cdr(big_all, [&](Cdr& c) {
                     c.serialize(std::uint32_t(2));
                     transform(c, 100 + k / 4.0, "odom", "base_link", k, 2.0 * k, 0, 0.1 * k);
                     transform(c, 100 + k / 4.0, "base_link", "laser", 0.1, 0, 0.2, 0);
                   })});
  }
  for (int k = 0; k < 3; ++k)
    out.push_back({"/imu", ns(100 + k), cdr(big_all, [&](Cdr& c) {
                     header(c, 100 + k, "imu");
                     for (double v : {0.0, 0.0, 0.0, 1.0}) c.serialize(v);
                     for (int i = 0; i < 9; ++i) c.serialize(0.0);
                     for (double v : {0.0, 0.0, double(k)}) c.serialize(v);
                     for (int i = 0; i < 9; ++i) c.serialize(0.0);
                     for (int i = 0; i < 3; ++i) c.serialize(0.0);
                     for (int i = 0; i < 9; ++i) c.serialize(0.0);
                   })});
  for (int k = 0; k < 2; ++k)
    out.push_back({"/velodyne", ns(100 + k / 10.0), cdr(big_all, [&](Cdr& c) {
                     header(c, 100 + k / 10.0, "velodyne");
                     c.serialize(std::uint32_t(3));
                     for (int p = 0; p < 3; ++p) {
                       const std::int64_t n = ns(100 + k / 10.0 + p / 1000.0);
                       c.serialize(std::int32_t(n / 1000000000));
                       c.serialize(std::uint32_t(n % 1000000000));
                       std::uint8_t d[1206];
                       for (int j = 0; j < 1206; ++j) d[j] = std::uint8_t((j + p) % 256);
                       c.serializeArray(d, 1206);
                     }
                   })});
  return out;
}

struct TopicDef {
  const char* name;
  const char* type;
};
const TopicDef kTopics[] = {{"/scan", "sensor_msgs/msg/LaserScan"},   {"/cloud", "sensor_msgs/msg/PointCloud2"},
                            {"/odom", "nav_msgs/msg/Odometry"},       {"/tf", "tf2_msgs/msg/TFMessage"},
                            {"/imu", "sensor_msgs/msg/Imu"},          {"/velodyne", "velodyne_msgs/msg/VelodyneScan"},
                            {"/empty", "std_msgs/msg/String"}};

void exec(sqlite3* db, const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    std::fprintf(stderr, "sqlite: %s: %s\n", sql.c_str(), err);
    std::exit(1);
  }
}

enum class Schema { foxy, humble, iron };

std::vector<char> zstd(const std::vector<char>& in) {
  std::vector<char> out(ZSTD_compressBound(in.size()));
  out.resize(ZSTD_compress(out.data(), out.size(), in.data(), in.size(), 3));
  return out;
}

void write_db(const std::string& path, Schema schema, const std::vector<Msg>& msgs, bool wal, bool zmsg) {
  std::remove(path.c_str());
  sqlite3* db = nullptr;
  sqlite3_open(path.c_str(), &db);
  if (wal) exec(db, "PRAGMA journal_mode=WAL");
  if (schema == Schema::iron)
    exec(db, "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, serialization_format TEXT "
             "NOT NULL, offered_qos_profiles TEXT NOT NULL, type_description_hash TEXT NOT NULL)");
  else
    exec(db, "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, serialization_format TEXT "
             "NOT NULL, offered_qos_profiles TEXT NOT NULL)");
  exec(db, "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, data BLOB NOT NULL)");
  exec(db, "CREATE INDEX timestamp_idx ON messages (timestamp ASC)");
  if (schema != Schema::foxy) {
    exec(db, "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL)");
    exec(db, std::string("INSERT INTO schema VALUES(") + (schema == Schema::iron ? "4, 'iron'" : "3, 'humble'") + ")");
    exec(db, "CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, metadata TEXT NOT NULL)");
  }
  if (schema == Schema::iron) {
    exec(db, "CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL, encoding TEXT NOT NULL, "
             "encoded_message_definition TEXT NOT NULL, type_description_hash TEXT NOT NULL)");
    exec(db, "INSERT INTO message_definitions VALUES(1, 'sensor_msgs/msg/LaserScan', 'ros2msg', 'std_msgs/Header header\nfloat32 angle_min', '')");
  }
  int id = 1;
  for (const TopicDef& t : kTopics) {
    exec(db, "INSERT INTO topics VALUES(" + std::to_string(10 + id) + ", '" + t.name + "', '" + t.type + "', 'cdr', ''" +
                 (schema == Schema::iron ? ", ''" : "") + ")");
    ++id;
  }
  exec(db, "BEGIN");
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(db, "INSERT INTO messages(topic_id, timestamp, data) VALUES(?, ?, ?)", -1, &st, nullptr);
  for (const Msg& m : msgs) {
    int tid = 0;
    for (int k = 0; k < int(sizeof kTopics / sizeof kTopics[0]); ++k)
      if (m.topic == kTopics[k].name) tid = 11 + k;
    const std::vector<char> blob = zmsg ? zstd(m.data) : m.data;
    sqlite3_bind_int(st, 1, tid);
    sqlite3_bind_int64(st, 2, m.t);
    sqlite3_bind_blob(st, 3, blob.data(), int(blob.size()), SQLITE_TRANSIENT);
    sqlite3_step(st);
    sqlite3_reset(st);
  }
  sqlite3_finalize(st);
  exec(db, "COMMIT");
  sqlite3_close(db);
}

void write_text(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

std::string metadata(const std::vector<std::string>& files, const char* comp, const char* mode) {
  std::string s = "rosbag2_bagfile_information:\n  version: 4\n  storage_identifier: sqlite3\n  relative_file_paths:\n";
  for (const auto& f : files) s += "    - " + f + "\n";
  s += "  duration:\n    nanoseconds: 2000000000\n  starting_time:\n    nanoseconds_since_epoch: 100000000000\n";
  s += "  message_count: 32\n  topics_with_message_count: []\n";
  s += std::string("  compression_format: \"") + comp + "\"\n  compression_mode: \"" + mode + "\"\n";
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_ros2_sqlite OUT_DIR\n");
    return 2;
  }
  const std::string out = argv[1];
  const std::vector<Msg> all = messages(false);
  // Split: odd-indexed messages in the first file, the rest in the second (files overlap in time).
  std::vector<Msg> a, b;
  for (std::size_t i = 0; i < all.size(); ++i) (i % 3 == 0 ? a : b).push_back(all[i]);
  std::system(("mkdir -p " + out + "/ros2_split " + out + "/ros2_zmsg " + out + "/ros2_zfile").c_str());
  write_db(out + "/ros2_split/split_0.db3", Schema::foxy, a, false, false);
  write_db(out + "/ros2_split/split_1.db3", Schema::foxy, b, false, false);
  write_text(out + "/ros2_split/metadata.yaml", metadata({"split_0.db3", "split_1.db3"}, "", ""));
  write_db(out + "/ros2_humble.db3", Schema::humble, all, true, false);
  write_db(out + "/ros2_iron_be.db3", Schema::iron, messages(true), false, false);
  write_db(out + "/ros2_zmsg/zmsg_0.db3", Schema::humble, all, false, true);
  write_text(out + "/ros2_zmsg/metadata.yaml", metadata({"zmsg_0.db3"}, "zstd", "message"));
  const std::string plain = out + "/ros2_zfile/zfile_0.db3";
  write_db(plain, Schema::humble, all, false, false);
  std::ifstream in(plain, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::vector<char> z = zstd(bytes);
  std::ofstream(plain + ".zstd", std::ios::binary).write(z.data(), std::streamsize(z.size()));
  std::remove(plain.c_str());
  write_text(out + "/ros2_zfile/metadata.yaml", metadata({"zfile_0.db3.zstd"}, "zstd", "file"));
  sqlite3* db = nullptr;
  std::remove((out + "/not_a_bag.db3").c_str());
  sqlite3_open((out + "/not_a_bag.db3").c_str(), &db);
  exec(db, "CREATE TABLE recipes(id INTEGER PRIMARY KEY, name TEXT)");
  sqlite3_close(db);
  return 0;
}
