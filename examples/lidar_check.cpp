// lidar_check — the LiDAR pre-logging check (paper 004, §3.1.1) on a file of raw VLP-16 packets.
//
//   lidar_check --packets FILE.bin [--expected-hz 10] [--scan-index FILE.txt] [options]
//   lidar_check --bag BAG [--topic T] [--expected-hz 10] [options]
//
// FILE.bin holds raw 1206-byte UDP payloads back to back (the format of
// ../shared/data/nebula-vlp16/vlp16_packets.bin; a trailing partial packet counts as malformed).
// --scan-index names a text file with one line per packet whose first number is the driver scan
// the packet was published in (vlp16_packets.txt); without it, driver scans are windows of
// 1/expected-hz seconds. --bag reads the packets of a velodyne_msgs/VelodyneScan topic instead,
// each message being one driver scan (the input --packets + --scan-index give). Prints one JSON object: the measured rate, the rate histogram, the sweep
// of each driver scan, gaps, duplicates, and a verdict with its reason.
// Exit code: 0 the check passed, 1 it failed (see "verdict"), 2 bad arguments or unreadable input.
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "common/bag_args.hpp"
#include "common/cli.hpp"
#include "common/json_writer.hpp"
#include "lidarloc/diagnostics/lidar_check.hpp"

using namespace lidarloc;

namespace {

bool read_file(const std::string& path, std::vector<std::uint8_t>& out) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return false;
  out.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  return !f.bad();
}

/// First integer of every non-empty, non-# line. Reports the line of a malformed one.
bool read_scan_index(const std::string& path, std::vector<int>& scans, std::string& error) {
  std::ifstream f(path);
  if (!f) {
    error = path + ": cannot open";
    return false;
  }
  std::string line;
  for (std::size_t no = 1; std::getline(f, line); ++no) {
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ss(line);
    long long v = -1;
    if (!(ss >> v) || v < 0 || v > 1000000000) {
      error = path + ":" + std::to_string(no) + ": expected a non-negative scan index at the start of the line";
      return false;
    }
    scans.push_back(int(v));
  }
  return true;
}

std::string json_array_of(const std::vector<std::string>& items) {
  std::string s = "[";
  for (std::size_t i = 0; i < items.size(); ++i) s += (i ? ", " : "") + items[i];
  return s + "]";
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<cli::OptionSpec> opts = {
      {"--packets", "FILE", "raw VLP-16 packets: 1206-byte UDP payloads back to back"},
      {"--expected-hz", "HZ", "rotation rate the driver is set to (default 10)"},
      {"--scan-index", "FILE", "driver scan of each packet (first number per line)"},
      {"--rate-tolerance", "R", "relative rate tolerance (default 0.05)"},
      {"--sweep-tolerance", "R", "relative tolerance on a scan's 2 pi sweep (default 0.1)"},
      {"--histogram-bin-hz", "W", "rate histogram bin width (default 0.5)"},
      {"--any-product", "", "accept any factory product id (default: VLP-16, 0x22)"}};
  cli::add_bag_options(opts, "velodyne_msgs/VelodyneScan", cli::BagOdometry::unused);
  cli::Args args(argc, argv, "lidar_check (--packets FILE.bin | --bag BAG [--topic T]) [--expected-hz 10] [options]", opts);
  if (!args.ok()) return args.fail();
  const bool from_bag = args.has("--bag");
  cli::check_bag_args(args, args.has("--packets") || args.has("--scan-index"), "--packets/--scan-index");
  const std::string path = from_bag ? args.get_string("--bag") : args.get_string("--packets");
  if (!from_bag && path.empty()) args.set_error("--packets FILE or --bag BAG is required");
  LidarCheckParams params;
  params.expected_hz = args.get_double("--expected-hz", params.expected_hz);
  params.rate_tolerance = args.get_double("--rate-tolerance", params.rate_tolerance);
  params.sweep_tolerance = args.get_double("--sweep-tolerance", params.sweep_tolerance);
  params.histogram_bin_hz = args.get_double("--histogram-bin-hz", params.histogram_bin_hz);
  if (args.has("--any-product")) params.product_id = 0;
  if (!args.ok()) return args.fail();
  if (const char* why = params.invalid_reason()) {
    // Name the option, not the struct field.
    std::string w = why;
    const std::pair<const char*, const char*> names[] = {{"expected_hz", "--expected-hz"},
                                                         {"rate_tolerance", "--rate-tolerance"},
                                                         {"sweep_tolerance", "--sweep-tolerance"},
                                                         {"histogram_bin_hz", "--histogram-bin-hz"}};
    for (const auto& n : names)
      if (w.find(n.first) != std::string::npos) w = std::string(n.second) + ": " + w;
    args.set_error(w);
    return args.fail();
  }

  std::vector<std::uint8_t> bytes;
  std::vector<int> scans;
  std::string topic;
  if (from_bag) {
    // Each VelodyneScan message is one driver scan: the packets back to back, the message index
    // as the scan index — the same input as --packets with --scan-index.
    BagSensorStream bag;
    if (!cli::open_bag("lidar_check", args, {MessageKind::velodyne_scan}, bag)) return 2;
    topic = bag.topic().name;
    while (bag.next())
      for (const VelodynePacketRef& p : bag.velodyne_scan().packets) {
        bytes.insert(bytes.end(), p.data, p.data + velodyne_packet_bytes);
        scans.push_back(int(bag.index()));
      }
    if (!cli::bag_finished("lidar_check", bag)) return 2;
  } else if (!read_file(path, bytes)) {
    std::fprintf(stderr, "lidar_check: %s: cannot read\n", path.c_str());
    return 2;
  }
  const std::size_t whole = bytes.size() / vlp16_packet_size;
  const std::size_t tail = bytes.size() % vlp16_packet_size;
  const std::size_t count = whole + (tail ? 1 : 0);
  if (args.has("--scan-index")) {
    std::string error;
    if (!read_scan_index(args.get_string("--scan-index"), scans, error)) {
      std::fprintf(stderr, "lidar_check: %s\n", error.c_str());
      return 2;
    }
    if (scans.size() != count) {
      std::fprintf(stderr, "lidar_check: %s: %zu scan indices for %zu packets in %s\n",
                   args.get_string("--scan-index").c_str(), scans.size(), count, path.c_str());
      return 2;
    }
  }
  if (tail)
    std::fprintf(stderr, "lidar_check: %s: byte %zu: the last %zu bytes are not a whole 1206-byte packet\n",
                 path.c_str(), whole * vlp16_packet_size, tail);

  LidarCheck check(params);
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t off = k * vlp16_packet_size;
    const std::size_t size = k < whole ? vlp16_packet_size : tail;
    check.add_packet(bytes.data() + off, size, scans.empty() ? -1 : scans[k]);
  }
  const LidarCheckResult r = check.evaluate();
  if (r.malformed_packets > 0 && from_bag)
    std::fprintf(stderr, "lidar_check: %s: %s message %d: packet %zu, byte %zu is malformed (%s); %zu malformed in all\n",
                 path.c_str(), topic.c_str(), scans[r.first_malformed_packet], r.first_malformed_packet,
                 r.first_malformed_byte, to_string(r.first_malformed_status), r.malformed_packets);
  else if (r.malformed_packets > 0)
    std::fprintf(stderr, "lidar_check: %s: byte %zu: packet %zu is malformed (%s); %zu malformed in all\n",
                 path.c_str(), r.first_malformed_packet * vlp16_packet_size + r.first_malformed_byte,
                 r.first_malformed_packet, to_string(r.first_malformed_status), r.malformed_packets);

  std::vector<std::string> hist, scan_items, gap_items;
  for (const auto& b : check.rate_histogram()) hist.push_back(cli::JsonLine().add("hz", b.hz).add("count", b.count).str());
  std::vector<double> sweeps;
  for (const auto& s : check.scans()) {
    sweeps.push_back(s.sweep_rad);
    scan_items.push_back(cli::JsonLine()
                             .add("scan", s.scan_id)
                             .add("first_packet", s.first_packet)
                             .add("packets", s.packets)
                             .add("start_s", s.start_s)
                             .add("duration_s", s.duration_s)
                             .add("sweep_rad", s.sweep_rad)
                             .add("turns", s.sweep_rad / (2 * M_PI))
                             .add("wraps", s.wraps)
                             .str());
  }
  for (const auto& g : check.gaps())
    gap_items.push_back(cli::JsonLine()
                            .add("packet", g.packet)
                            .add("dt_s", g.dt_s)
                            .add("azimuth_step_rad", g.azimuth_step_rad)
                            .add("missing", g.missing)
                            .str());

  cli::JsonLine out;
  out.add("file", path);
  if (from_bag) out.add("topic", topic);
  out.add("packets", r.packets)
      .add("valid_packets", r.valid_packets)
      .add("malformed_packets", r.malformed_packets)
      .add("duplicate_packets", r.duplicate_packets)
      .add("out_of_order_packets", r.out_of_order_packets)
      .add("missing_packets", r.missing_packets)
      .add("return_mode", r.valid_packets ? (r.dual_return ? "dual" : "single") : "unknown")
      .add("duration_s", r.duration_s)
      .add("packet_rate_hz", r.packet_rate_hz)
      .add("expected_hz", r.expected_hz)
      .add("measured_hz", r.measured_hz)
      .add("measured_rpm", r.measured_hz * 60.0)
      .add("revolution_hz", check.revolution_hz())
      .add_raw("rate_histogram", json_array_of(hist))
      .add("scan_source", r.scans_from_index ? "scan_index" : "time_window")
      .add("scan_sweep_rad", sweeps)
      .add_raw("scans", json_array_of(scan_items))
      .add_raw("gaps", json_array_of(gap_items))
      .add("verdict", r.ok() ? "pass" : to_string(r.status))  // the contract's word for ok
      .add("ok", r.ok())
      .add("reason", check.message());
  std::puts(out.str().c_str());
  return r.ok() ? 0 : 1;
}
