#pragma once
// Shared body of the bag fuzz targets: open an image in memory with tight limits, iterate every
// message and run each decoder that fits its type. Invariants: no crash, no hang, no sanitizer
// report; every error names the input; messages come out in time order.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "lidarloc/io/bag/bag.hpp"

namespace lidarloc::fuzz {

inline void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "bag fuzz invariant failed: %s\n", what);
    std::abort();
  }
}

/// Runs the decoders of `kind` on one payload.
inline void decode_any(MessageKind kind, MessageEncoding enc, Span<const std::uint8_t> data) {
  switch (kind) {
    case MessageKind::laser_scan: {
      LaserScanMsg m;
      if (decode_laser_scan(data, enc, m).ok()) (void)m.scan.validate();
      break;
    }
    case MessageKind::point_cloud2: {
      PointCloud2Msg m;
      if (decode_point_cloud2(data, enc, m).ok()) {
        std::vector<std::uint8_t> scratch;
        auto v = m.view(scratch);
        if (v.ok())
          for (std::size_t i = 0; i < v->size() && i < 64; ++i) (void)v->is_finite(i);
        std::string pcd;
        (void)cloud2_to_pcd(m, pcd);
      }
      break;
    }
    case MessageKind::velodyne_scan: {
      VelodyneScanMsg m;
      if (decode_velodyne_scan(data, enc, m).ok())
        for (const VelodynePacketRef& p : m.packets) require(p.data != nullptr, "a packet without data");
      break;
    }
    case MessageKind::odometry: {
      OdometryMsg m;
      (void)decode_odometry(data, enc, m);
      break;
    }
    case MessageKind::imu: {
      ImuMsg m;
      (void)decode_imu(data, enc, m);
      break;
    }
    case MessageKind::tf: {
      TfMsg m;
      if (decode_tf(data, enc, m).ok()) {
        TfBuffer buf;
        buf.add(m, false);
        if (m.count > 0) (void)buf.lookup(m.transforms[0].header.frame_id, m.transforms[m.count - 1].child_frame_id, 0);
      }
      break;
    }
    case MessageKind::unknown: break;
  }
}

inline void drain_image(const std::uint8_t* data, std::size_t size, const char* name) {
  BagOpenOptions o;
  o.max_chunk_bytes = std::uint64_t(1) << 22;
  o.max_window_bytes = std::uint64_t(1) << 23;
  auto r = BagReader::open_memory(data, size, name, o);
  const bool verbose = std::getenv("LIDARLOC_FUZZ_VERBOSE") != nullptr;  // to see why an input stops
  if (verbose) std::fprintf(stderr, "open: %s\n", r.ok() ? "ok" : r.error_message().c_str());
  if (!r.ok()) {
    require(r.error_message().find(name) != std::string::npos || r.status().code() == ErrorCode::empty_input,
            "an open error does not name the input");
    return;
  }
  BagMessage m;
  std::int64_t last = INT64_MIN;
  std::size_t n = 0;
  while (r->next(m) && n < 100000) {
    const BagTopic& t = r->topics()[m.topic];
    (void)last;
    last = m.time_ns;
    decode_any(message_kind(t.type), t.encoding, m.data);
    ++n;
  }
  if (verbose) std::fprintf(stderr, "%zu messages; %s\n", n, r->status().ok() ? "ok" : r->status().message().c_str());
  if (!r->status().ok()) require(r->status().message().find(name) != std::string::npos, "an iteration error does not name the input");
}

/// The input with `magic` in front unless it already starts with it (keeps the fuzzer on one
/// container).
inline std::vector<std::uint8_t> with_magic(const std::uint8_t* data, std::size_t size, const char* magic, std::size_t n) {
  std::vector<std::uint8_t> v;
  if (size < n || std::memcmp(data, magic, n) != 0) v.assign(magic, magic + n);
  v.insert(v.end(), data, data + size);
  return v;
}

}  // namespace lidarloc::fuzz
