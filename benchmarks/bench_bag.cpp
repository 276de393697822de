// Bag reading speed (docs/benchmarks.md, "## bag"):
//  - BM_Ros1PointCloud2Uncompressed / BM_McapPointCloud2Uncompressed: iterate a bag of 1 MiB
//    PointCloud2 messages in uncompressed chunks, decode each header and view its points in place
//    (no copy); bytes/s = payload bytes. Target ≥ 1 GB/s.
//  - BM_McapLz4 / BM_McapZstd vs BM_RawLz4 / BM_RawZstd: the same PointCloud2 data in lz4 or zstd
//    chunks, through the reader, against the decompressor alone on the same chunks. Target: the
//    reader within 1.5× of the decompressor's time.
//  - BM_LgfloorLaserScans: every LaserScan of the real lgfloor2.bag, decoded (open excluded);
//    compare with scripts/bench_rosbag_python.py (Debian's python3-rosbag). Target ≥ 20× faster.
// The synthetic bags are written once into $TMPDIR by the minimal writers below.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "lidarloc/io/bag/bag.hpp"

#if __has_include(<lz4frame.h>) && __has_include(<zstd.h>)
#include <lz4frame.h>
#include <zstd.h>
#define LIDARLOC_BENCH_CODECS 1
#endif

using namespace lidarloc;

namespace {

constexpr int kClouds = 128;                     // messages per synthetic bag (128 MiB)
constexpr std::uint32_t kPoints = 1 << 16;       // 16-byte points: 1 MiB of point data
constexpr std::uint32_t kPointStep = 16;

void put32(std::string& s, std::uint32_t v) { s.append(reinterpret_cast<const char*>(&v), 4); }
void put64(std::string& s, std::uint64_t v) { s.append(reinterpret_cast<const char*>(&v), 8); }
void put16(std::string& s, std::uint16_t v) { s.append(reinterpret_cast<const char*>(&v), 2); }
void str32(std::string& s, const std::string& v) {
  put32(s, std::uint32_t(v.size()));
  s += v;
}

/// A ROS 1 serialized sensor_msgs/PointCloud2 (x y z intensity float32), deterministic content.
std::string cloud_payload(int k) {
  std::string s;
  put32(s, std::uint32_t(k));
  put32(s, 1000u + std::uint32_t(k));
  put32(s, 0);
  str32(s, "lidar");
  put32(s, 1);
  put32(s, kPoints);
  put32(s, 4);
  const char* names[] = {"x", "y", "z", "intensity"};
  for (std::uint32_t f = 0; f < 4; ++f) {
    str32(s, names[f]);
    put32(s, 4 * f);
    s += char(7);
    put32(s, 1);
  }
  s += char(0);
  put32(s, kPointStep);
  put32(s, kPointStep * kPoints);
  put32(s, kPointStep * kPoints);
  std::vector<float> pts(std::size_t(kPoints) * 4);
  for (std::uint32_t i = 0; i < kPoints; ++i) {
    const float a = 0.0001f * float(i), r = 5.f + float((i * 7 + std::uint32_t(k)) % 100) * 0.01f;
    pts[4 * i] = r * std::cos(a);
    pts[4 * i + 1] = r * std::sin(a);
    pts[4 * i + 2] = float(i % 16) * 0.1f;
    pts[4 * i + 3] = float(i % 256);
  }
  s.append(reinterpret_cast<const char*>(pts.data()), pts.size() * 4);
  s += char(1);
  return s;
}

void ros1_field(std::string& h, const std::string& name, const std::string& value) {
  put32(h, std::uint32_t(name.size() + 1 + value.size()));
  h += name + "=" + value;
}
void ros1_record(std::string& out, const std::string& header, const std::string& data) {
  put32(out, std::uint32_t(header.size()));
  out += header;
  put32(out, std::uint32_t(data.size()));
  out += data;
}
std::string u32s(std::uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); }
std::string u64s(std::uint64_t v) { return std::string(reinterpret_cast<const char*>(&v), 8); }

/// A ROS 1 bag: one connection, one message per uncompressed chunk, no index section.
std::string write_ros1(const std::string& path) {
  std::string out = "#ROSBAG V2.0\n", h, d;
  ros1_field(h, "op", std::string(1, '\x03'));
  ros1_field(h, "index_pos", u64s(0));
  ros1_field(h, "conn_count", u32s(1));
  ros1_field(h, "chunk_count", u32s(kClouds));
  ros1_record(out, h, std::string(4096 - h.size() - 8, ' '));
  std::string conn_h, conn_d;
  ros1_field(conn_h, "op", std::string(1, '\x07'));
  ros1_field(conn_h, "conn", u32s(0));
  ros1_field(conn_h, "topic", "/points");
  ros1_field(conn_d, "topic", "/points");
  ros1_field(conn_d, "type", "sensor_msgs/PointCloud2");
  ros1_field(conn_d, "md5sum", "1158d486dd51d683ce2f1be655c3c181");
  for (int k = 0; k < kClouds; ++k) {
    std::string chunk;
    if (k == 0) ros1_record(chunk, conn_h, conn_d);
    std::string mh;
    ros1_field(mh, "op", std::string(1, '\x02'));
    ros1_field(mh, "conn", u32s(0));
    ros1_field(mh, "time", u32s(1000u + std::uint32_t(k)) + u32s(0));
    ros1_record(chunk, mh, cloud_payload(k));
    std::string ch;
    ros1_field(ch, "op", std::string(1, '\x05'));
    ros1_field(ch, "compression", "none");
    ros1_field(ch, "size", u32s(std::uint32_t(chunk.size())));
    ros1_record(out, ch, chunk);
  }
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f) {
    std::fwrite(out.data(), 1, out.size(), f);
    std::fclose(f);
  }
  return path;
}

void mcap_record(std::string& out, std::uint8_t op, const std::string& content) {
  out += char(op);
  put64(out, content.size());
  out += content;
}

/// The compressed bytes of each chunk, for the decompressor-alone baselines.
std::vector<std::string> g_chunks[3];
std::vector<std::size_t> g_chunk_sizes[3];

/// An MCAP file: one PointCloud2 message per chunk, compressed with `comp` ("", "lz4", "zstd").
std::string write_mcap(const std::string& path, const std::string& comp, int slot) {
  std::string out("\x89MCAP0\r\n", 8), c;
  str32(c, "ros1");
  str32(c, "bench_bag");
  mcap_record(out, 0x01, c);
  c.clear();
  put16(c, 1);
  str32(c, "sensor_msgs/PointCloud2");
  str32(c, "ros1msg");
  str32(c, "");
  mcap_record(out, 0x03, c);
  c.clear();
  put16(c, 1);
  put16(c, 1);
  str32(c, "/points");
  str32(c, "ros1");
  put32(c, 0);
  mcap_record(out, 0x04, c);
  for (int k = 0; k < kClouds; ++k) {
    std::string records, msg;
    put16(msg, 1);
    put32(msg, std::uint32_t(k));
    put64(msg, std::uint64_t(1000 + k) * 1000000000ull);
    put64(msg, std::uint64_t(1000 + k) * 1000000000ull);
    msg += cloud_payload(k);
    mcap_record(records, 0x05, msg);
    std::string stored = records;
#ifdef LIDARLOC_BENCH_CODECS
    if (comp == "lz4") {
      stored.resize(LZ4F_compressFrameBound(records.size(), nullptr));
      stored.resize(LZ4F_compressFrame(&stored[0], stored.size(), records.data(), records.size(), nullptr));
    } else if (comp == "zstd") {
      stored.resize(ZSTD_compressBound(records.size()));
      stored.resize(ZSTD_compress(&stored[0], stored.size(), records.data(), records.size(), 3));
    }
#endif
    g_chunks[slot].push_back(stored);
    g_chunk_sizes[slot].push_back(records.size());
    std::string ch;
    put64(ch, std::uint64_t(1000 + k) * 1000000000ull);
    put64(ch, std::uint64_t(1000 + k) * 1000000000ull);
    put64(ch, records.size());
    put32(ch, 0);
    str32(ch, comp);
    put64(ch, stored.size());
    ch += stored;
    mcap_record(out, 0x06, ch);
  }
  std::string de;
  put32(de, 0);
  mcap_record(out, 0x0F, de);
  std::string footer;
  put64(footer, 0);
  put64(footer, 0);
  put32(footer, 0);
  mcap_record(out, 0x02, footer);
  out.append("\x89MCAP0\r\n", 8);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f) {
    std::fwrite(out.data(), 1, out.size(), f);
    std::fclose(f);
  }
  return path;
}

/// The synthetic bags are removed when the benchmark exits (the smoke runs in CI write them too).
struct TempFiles {
  std::vector<std::string> paths;
  ~TempFiles() {
    for (const std::string& p : paths) std::remove(p.c_str());
  }
};
TempFiles g_temp_files;

std::string tmp(const char* name) {
  const char* d = std::getenv("TMPDIR");
  g_temp_files.paths.push_back(std::string(d ? d : "/tmp") + "/lidarloc_bench_" + name);
  return g_temp_files.paths.back();
}

void iterate_clouds(benchmark::State& state, const std::string& path) {
  auto r = BagReader::open(path);
  if (!r.ok()) {
    state.SkipWithError(r.error_message().c_str());
    return;
  }
  BagReader& bag = r.value();
  PointCloud2Msg cloud;
  std::uint64_t bytes = 0;
  for (auto _ : state) {
    bag.begin();
    BagMessage m;
    double sum = 0;
    while (bag.next(m)) {
      if (!decode_point_cloud2(m.data, MessageEncoding::ros1, cloud).ok()) {
        state.SkipWithError("decode failed");
        return;
      }
      auto v = cloud.view_in_place();
      sum += v.ok() ? double(v->point(v->size() - 1).x()) : 0.0;
      bytes += m.data.size();
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetBytesProcessed(std::int64_t(bytes));
}

void BM_Ros1PointCloud2Uncompressed(benchmark::State& state) {
  static const std::string path = write_ros1(tmp("points.bag"));
  iterate_clouds(state, path);
}
BENCHMARK(BM_Ros1PointCloud2Uncompressed)->Unit(benchmark::kMillisecond);

/// As above, and every point's x, y, z read through the view (memory-bound: touches all data).
void BM_Ros1PointCloud2ReadAllPoints(benchmark::State& state) {
  static const std::string path = write_ros1(tmp("points.bag"));
  auto r = BagReader::open(path);
  if (!r.ok()) {
    state.SkipWithError(r.error_message().c_str());
    return;
  }
  PointCloud2Msg cloud;
  std::uint64_t bytes = 0;
  for (auto _ : state) {
    r->begin();
    BagMessage m;
    double sum = 0;
    while (r->next(m)) {
      if (!decode_point_cloud2(m.data, MessageEncoding::ros1, cloud).ok()) return state.SkipWithError("decode failed");
      auto v = cloud.view_in_place();
      if (!v.ok()) return state.SkipWithError("view failed");
      visit_xyz(v.value(), [&](const auto& xyz) {
        for (std::size_t i = 0; i < v->size(); ++i) sum += double(xyz[i].x() + xyz[i].y() + xyz[i].z());
      });
      bytes += m.data.size();
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetBytesProcessed(std::int64_t(bytes));
}
BENCHMARK(BM_Ros1PointCloud2ReadAllPoints)->Unit(benchmark::kMillisecond);

void BM_McapPointCloud2Uncompressed(benchmark::State& state) {
  static const std::string path = write_mcap(tmp("points.mcap"), "", 0);
  iterate_clouds(state, path);
}
BENCHMARK(BM_McapPointCloud2Uncompressed)->Unit(benchmark::kMillisecond);

#ifdef LIDARLOC_BENCH_CODECS
void BM_McapLz4(benchmark::State& state) {
  static const std::string path = write_mcap(tmp("points_lz4.mcap"), "lz4", 1);
  iterate_clouds(state, path);
}
BENCHMARK(BM_McapLz4)->Unit(benchmark::kMillisecond);

void BM_McapZstd(benchmark::State& state) {
  static const std::string path = write_mcap(tmp("points_zstd.mcap"), "zstd", 2);
  iterate_clouds(state, path);
}
BENCHMARK(BM_McapZstd)->Unit(benchmark::kMillisecond);

/// The decompressor alone on the same chunks, into a reused buffer (its own one-shot API).
void BM_RawLz4(benchmark::State& state) {
  if (g_chunks[1].empty()) write_mcap(tmp("points_lz4.mcap"), "lz4", 1);
  LZ4F_dctx* d = nullptr;
  LZ4F_createDecompressionContext(&d, LZ4F_VERSION);
  std::vector<char> out(g_chunk_sizes[1].front() + 64);
  std::uint64_t bytes = 0;
  for (auto _ : state) {
    for (std::size_t k = 0; k < g_chunks[1].size(); ++k) {
      std::size_t dst = out.size(), src = g_chunks[1][k].size();
      LZ4F_decompress(d, out.data(), &dst, g_chunks[1][k].data(), &src, nullptr);
      bytes += dst;
    }
    benchmark::DoNotOptimize(out.data());
  }
  LZ4F_freeDecompressionContext(d);
  state.SetBytesProcessed(std::int64_t(bytes));
}
BENCHMARK(BM_RawLz4)->Unit(benchmark::kMillisecond);

void BM_RawZstd(benchmark::State& state) {
  if (g_chunks[2].empty()) write_mcap(tmp("points_zstd.mcap"), "zstd", 2);
  ZSTD_DCtx* d = ZSTD_createDCtx();
  std::vector<char> out(g_chunk_sizes[2].front() + 64);
  std::uint64_t bytes = 0;
  for (auto _ : state) {
    for (std::size_t k = 0; k < g_chunks[2].size(); ++k)
      bytes += ZSTD_decompressDCtx(d, out.data(), out.size(), g_chunks[2][k].data(), g_chunks[2][k].size());
    benchmark::DoNotOptimize(out.data());
  }
  ZSTD_freeDCtx(d);
  state.SetBytesProcessed(std::int64_t(bytes));
}
BENCHMARK(BM_RawZstd)->Unit(benchmark::kMillisecond);
#endif

void BM_LgfloorLaserScans(benchmark::State& state) {
  const char* env = std::getenv("LIDARLOC_DATA_DIR");
  // benchmarks/ → project root → ../shared/data (CMake passes sources by absolute path).
  const std::string dir = env ? std::string(env)
                              : (std::filesystem::path(__FILE__).parent_path().parent_path().parent_path() / "shared" / "data").string();
  const std::string path = dir + "/socspioneer-lgfloor/lgfloor2.bag";
  auto r = BagReader::open(path);
  if (!r.ok()) {
    state.SkipWithError(r.error_message().c_str());
    return;
  }
  BagReader& bag = r.value();
  const int t = bag.find_topic("/base_scan");
  LaserScanMsg scan;
  std::size_t n = 0;
  for (auto _ : state) {
    bag.begin({std::uint32_t(t)});
    BagMessage m;
    while (bag.next(m)) {
      if (!decode_laser_scan(m.data, MessageEncoding::ros1, scan).ok()) state.SkipWithError("decode failed");
      ++n;
    }
    benchmark::DoNotOptimize(scan.scan.ranges.data());
  }
  state.SetItemsProcessed(std::int64_t(n));
}
BENCHMARK(BM_LgfloorLaserScans)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
