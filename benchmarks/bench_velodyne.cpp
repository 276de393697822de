// VLP-16 decoding throughput (packets/s, points/s): one packet into a fixed buffer or through a
// callback, rotations into a reused PointCloud, the nebula-compatible model, and the pre-logging
// check. Inputs: the real dual-return packets of ../shared/data/nebula-vlp16/ (603 packets of an
// indoor scene, ~98 returns per packet kept) when present, else a synthetic dual stream; and a
// synthetic single-return stream where every laser returns (384 points per packet, the worst case).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "lidarloc/diagnostics/lidar_check.hpp"
#include "lidarloc/io/vlp16_scan_assembler.hpp"

using namespace lidarloc;

namespace {

std::string data_dir() {
  if (const char* env = std::getenv("LIDARLOC_DATA_DIR")) return env;
  return (std::filesystem::path(__FILE__).parent_path().parent_path().parent_path() / "shared" / "data").string();
}

/// Regular rotation at `hz`: encoder readings on the manual's firing schedule, every laser returns.
std::vector<std::uint8_t> synthetic(Vlp16ReturnMode mode, double hz, std::size_t packets) {
  const bool dual = mode == Vlp16ReturnMode::dual;
  const double period_us = (dual ? 12 : 24) * vlp16_sequence_period_us;
  std::vector<std::uint8_t> out(packets * vlp16_packet_size, 0);
  for (std::size_t k = 0; k < packets; ++k) {
    std::uint8_t* p = out.data() + k * vlp16_packet_size;
    for (int b = 0; b < 12; ++b) {
      const int unit = dual ? b / 2 : b;
      const double t = (double(k) * period_us + unit * 2 * vlp16_sequence_period_us) * 1e-6;
      const int az = int(std::lround(std::fmod(360.0 * hz * t, 360.0) * 100.0)) % 36000;
      p[100 * b] = 0xFF, p[100 * b + 1] = 0xEE;
      p[100 * b + 2] = std::uint8_t(az & 0xFF), p[100 * b + 3] = std::uint8_t(az >> 8);
      for (int c = 0; c < 32; ++c) {
        const int raw = 1500 + 37 * ((k * 12 + std::size_t(b)) % 50) + 11 * c - ((dual && b % 2 && c % 2) ? 300 : 0);
        p[100 * b + 4 + 3 * c] = std::uint8_t(raw & 0xFF);
        p[100 * b + 5 + 3 * c] = std::uint8_t(raw >> 8);
        p[100 * b + 6 + 3 * c] = std::uint8_t(c * 3);
      }
    }
    const auto ts = std::uint32_t(std::llround(double(k) * period_us));
    for (int i = 0; i < 4; ++i) p[1200 + i] = std::uint8_t(ts >> (8 * i));
    p[1204] = std::uint8_t(mode);
    p[1205] = vlp16_product_id;
  }
  return out;
}

const std::vector<std::uint8_t>& real_packets() {
  static const std::vector<std::uint8_t> bytes = [] {
    std::ifstream f(data_dir() + "/nebula-vlp16/vlp16_packets.bin", std::ios::binary);
    std::vector<std::uint8_t> b((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    return b.size() % vlp16_packet_size == 0 && !b.empty() ? b : synthetic(Vlp16ReturnMode::dual, 10.0, 603);
  }();
  return bytes;
}

const std::vector<std::uint8_t>& single_packets() {
  static const auto bytes = synthetic(Vlp16ReturnMode::strongest, 10.0, 754);  // 1 s at 10 Hz
  return bytes;
}

void set_rates(benchmark::State& state, std::size_t packets, std::size_t points) {
  state.counters["packets_per_s"] = benchmark::Counter(double(packets), benchmark::Counter::kIsRate);
  state.counters["points_per_s"] = benchmark::Counter(double(points), benchmark::Counter::kIsRate);
  state.SetItemsProcessed(std::int64_t(packets));
}

void decode_buffer(benchmark::State& state, const std::vector<std::uint8_t>& stream, Vlp16AzimuthModel model) {
  Vlp16DecoderParams p;
  p.azimuth_model = model;
  const Vlp16Decoder dec(p);
  static Vlp16PacketPoints pts;
  const std::size_t n = stream.size() / vlp16_packet_size;
  std::size_t packets = 0, points = 0, k = 0;
  for (auto _ : state) {
    points += dec.decode(stream.data() + k * vlp16_packet_size, vlp16_packet_size, pts).points;
    benchmark::DoNotOptimize(pts.points[0].x);
    ++packets;
    if (++k == n) k = 0;
  }
  set_rates(state, packets, points);
}

void BM_Vlp16DecodePacket_RealDual(benchmark::State& state) {
  decode_buffer(state, real_packets(), Vlp16AzimuthModel::manual);
}
BENCHMARK(BM_Vlp16DecodePacket_RealDual);

void BM_Vlp16DecodePacket_RealDual_NebulaModel(benchmark::State& state) {
  decode_buffer(state, real_packets(), Vlp16AzimuthModel::nebula);
}
BENCHMARK(BM_Vlp16DecodePacket_RealDual_NebulaModel);

void BM_Vlp16DecodePacket_SyntheticSingle(benchmark::State& state) {
  decode_buffer(state, single_packets(), Vlp16AzimuthModel::manual);
}
BENCHMARK(BM_Vlp16DecodePacket_SyntheticSingle);

void BM_Vlp16DecodePacket_Callback(benchmark::State& state) {
  const Vlp16Decoder dec;
  const auto& stream = single_packets();
  const std::size_t n = stream.size() / vlp16_packet_size;
  std::size_t packets = 0, points = 0, k = 0;
  float sum = 0.f;
  for (auto _ : state) {
    points += dec.decode(stream.data() + k * vlp16_packet_size, vlp16_packet_size,
                         [&sum](const Vlp16Point& p) { sum += p.x; })
                  .points;
    ++packets;
    if (++k == n) k = 0;
  }
  benchmark::DoNotOptimize(sum);
  set_rates(state, packets, points);
}
BENCHMARK(BM_Vlp16DecodePacket_Callback);

void BM_Vlp16HeaderOnly(benchmark::State& state) {
  const auto& stream = real_packets();
  const std::size_t n = stream.size() / vlp16_packet_size;
  std::size_t packets = 0, k = 0;
  for (auto _ : state) {
    const Vlp16PacketHeader h = parse_vlp16_header(stream.data() + k * vlp16_packet_size, vlp16_packet_size);
    benchmark::DoNotOptimize(h.timestamp_us);
    ++packets;
    if (++k == n) k = 0;
  }
  set_rates(state, packets, 0);
}
BENCHMARK(BM_Vlp16HeaderOnly);

/// Whole stream → rotations in a reused PointCloud (the firmware / driver-less path).
void assemble(benchmark::State& state, const std::vector<std::uint8_t>& stream) {
  Vlp16ScanAssembler as;
  PointCloud<float> out;
  const std::size_t n = stream.size() / vlp16_packet_size;
  std::size_t packets = 0, points = 0, k = 0;
  for (auto _ : state) {
    const auto r = as.add_packet(stream.data() + k * vlp16_packet_size, vlp16_packet_size, out);
    points += r.packet.points;
    ++packets;
    if (++k == n) {
      k = 0;
      as.reset();  // the stream restarts: its timestamps jump back
    }
  }
  benchmark::DoNotOptimize(out.x.data());
  set_rates(state, packets, points);
}

void BM_Vlp16AssembleRotations_RealDual(benchmark::State& state) { assemble(state, real_packets()); }
BENCHMARK(BM_Vlp16AssembleRotations_RealDual);

void BM_Vlp16AssembleRotations_SyntheticSingle(benchmark::State& state) { assemble(state, single_packets()); }
BENCHMARK(BM_Vlp16AssembleRotations_SyntheticSingle);

/// The pre-logging check over the whole real recording (603 packets) per iteration.
void BM_LidarCheck_RealRecording(benchmark::State& state) {
  const auto& stream = real_packets();
  const std::size_t n = stream.size() / vlp16_packet_size;
  for (auto _ : state) {
    LidarCheck c;
    for (std::size_t k = 0; k < n; ++k) c.add_packet(stream.data() + k * vlp16_packet_size, vlp16_packet_size);
    const LidarCheckResult r = c.evaluate();
    benchmark::DoNotOptimize(r.measured_hz);
  }
  state.counters["packets_per_s"] =
      benchmark::Counter(double(n) * double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LidarCheck_RealRecording)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
