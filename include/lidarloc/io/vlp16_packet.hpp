#pragma once
/// @file
/// Vlp16Decoder — raw VLP-16 1206-byte UDP payloads to points, without a driver (what firmware on
/// the robot needs). Rotations are assembled from the packets by io/vlp16_scan_assembler.hpp.
/// Header-only; the per-packet path uses no heap.
///
/// Packet (VLP-16 user manual, ch. 9): 12 data blocks of 100 bytes — flag 0xFFEE, encoder azimuth
/// (uint16, 0.01°), then 2 firing sequences × 16 lasers × (uint16 distance in 2 mm, uint8
/// calibrated reflectivity) — then a uint32 timestamp (µs since the top of the hour, the time of
/// the first firing of block 0) and two factory bytes: return mode (0x37 strongest, 0x38 last,
/// 0x39 dual) and product id (0x22 VLP-16 / Puck LITE). In dual-return mode the blocks come in
/// pairs with the same azimuth and firing time: the even block holds the last return, the odd one
/// the strongest (or second strongest when the last is also the strongest); identical data in both
/// means a single echo.
///
/// Timing (manual, VLP-16 timing table): lasers fire 2.304 µs apart, a sequence of 16 lasers
/// repeats every 55.296 µs, two sequences per block (single) or per block pair (dual). A firing's
/// azimuth is interpolated linearly in time between its block's encoder reading and the next
/// block's (the last block extrapolates with the previous step) — `Vlp16AzimuthModel::manual`.
///
/// Frame: REP-103 sensor frame the way the Velodyne ROS drivers publish it: x forward (azimuth 0),
/// y left, z up. Velodyne azimuth α grows clockwise seen from above, so x = r·cosω·cosα,
/// y = −r·cosω·sinα, z = r·sinω (ω the laser's vertical angle); the REP-103 yaw is −α.
///
/// Errors: a malformed packet (wrong size, bad block flag, azimuth ≥ 360°, unknown return mode,
/// wrong product id) is reported by status, static reason and byte offset and yields no points;
/// invalid parameters make every decode() return invalid_params naming the field; nothing asserts
/// on data. Thread safety: a Vlp16Decoder is immutable after construction (decode is const and
/// reentrant).

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/io/detail/velodyne_azimuth.hpp"

namespace lidarloc {

constexpr std::size_t vlp16_packet_size = 1206;   ///< bytes of a VLP-16 data packet's UDP payload
constexpr int vlp16_blocks = 12;                  ///< data blocks per packet
constexpr int vlp16_lasers = 16;
constexpr std::size_t vlp16_max_points_per_packet = 384;  ///< 12 × 32 returns (single or dual)
constexpr double vlp16_firing_period_us = 2.304;   ///< between two lasers of a sequence
constexpr double vlp16_sequence_period_us = 55.296;  ///< between two firing sequences
constexpr std::uint8_t vlp16_product_id = 0x22;
constexpr std::uint32_t vlp16_hour_us = 3600000000u;  ///< the timestamp wraps at the top of the hour

enum class Vlp16ReturnMode : std::uint8_t { strongest = 0x37, last = 0x38, dual = 0x39 };

inline const char* to_string(Vlp16ReturnMode m) {
  switch (m) {
    case Vlp16ReturnMode::strongest: return "strongest";
    case Vlp16ReturnMode::last: return "last";
    case Vlp16ReturnMode::dual: return "dual";
  }
  return "unknown";
}

#define LIDARLOC_VLP16_PACKET_STATUS(X)                                                       \
  X(ok)                                                                                       \
  X(invalid_params)      /* the decoder's parameters are invalid (the reason names the field) */ \
  X(wrong_size)          /* not 1206 bytes */                                                \
  X(bad_block_flag)      /* a block does not start with 0xFF 0xEE */                          \
  X(bad_azimuth)         /* a block azimuth >= 36000 (0.01 deg) */                            \
  X(unknown_return_mode) /* factory byte 1204 is not 0x37 / 0x38 / 0x39 */                    \
  X(wrong_product_id)    /* factory byte 1205 is not the expected product */
LIDARLOC_ENUM(Vlp16PacketStatus, std::uint8_t, LIDARLOC_VLP16_PACKET_STATUS)

/// The header fields of one packet, as read by parse_vlp16_header.
struct Vlp16PacketHeader {
  Vlp16PacketStatus status = Vlp16PacketStatus::wrong_size;
  const char* reason = "not a 1206-byte VLP-16 data packet";  ///< static text; "" when ok
  std::size_t error_byte = 0;   ///< offset of the offending byte (the size for wrong_size); 0 when ok
  Vlp16ReturnMode return_mode = Vlp16ReturnMode::strongest;
  std::uint8_t product_id = 0;
  std::uint32_t timestamp_us = 0;       ///< µs since the top of the hour (first firing of block 0)
  std::uint16_t azimuth_cdeg[12] = {};  ///< the blocks' encoder azimuths, 0.01°

  bool ok() const { return status == Vlp16PacketStatus::ok; }
  bool dual() const { return return_mode == Vlp16ReturnMode::dual; }
};

/// Validates and reads a packet's header fields (no points). `expected_product_id` 0 accepts any
/// product id (other Velodyne models share the layout but not the calibration). Never reads past
/// `size` bytes; `data` may be null when size is 0.
inline Vlp16PacketHeader parse_vlp16_header(const std::uint8_t* data, std::size_t size,
                                            std::uint8_t expected_product_id = vlp16_product_id) {
  Vlp16PacketHeader h;
  if (data == nullptr || size != vlp16_packet_size) {
    h.status = Vlp16PacketStatus::wrong_size;
    h.reason = "not a 1206-byte VLP-16 data packet";
    h.error_byte = size;
    return h;
  }
  for (int b = 0; b < vlp16_blocks; ++b) {
    const std::uint8_t* blk = data + 100 * b;
    if (blk[0] != 0xFF || blk[1] != 0xEE) {
      h.status = Vlp16PacketStatus::bad_block_flag;
      h.reason = "a data block does not start with 0xFF 0xEE";
      h.error_byte = std::size_t(100 * b) + (blk[0] != 0xFF ? 0 : 1);
      return h;
    }
    const std::uint16_t az = detail::read_le16(blk + 2);
    if (az >= 36000) {
      h.status = Vlp16PacketStatus::bad_azimuth;
      h.reason = "a block azimuth is 360 degrees or more";
      h.error_byte = std::size_t(100 * b + 2);
      return h;
    }
    h.azimuth_cdeg[b] = az;
  }
  const std::uint8_t mode = data[1204];
  if (mode != 0x37 && mode != 0x38 && mode != 0x39) {
    h.status = Vlp16PacketStatus::unknown_return_mode;
    h.reason = "the return-mode byte is not 0x37, 0x38 or 0x39";
    h.error_byte = 1204;
    return h;
  }
  h.product_id = data[1205];
  if (expected_product_id != 0 && h.product_id != expected_product_id) {
    h.status = Vlp16PacketStatus::wrong_product_id;
    h.reason = "the product-id byte is not the expected product";
    h.error_byte = 1205;
    return h;
  }
  h.return_mode = static_cast<Vlp16ReturnMode>(mode);
  h.timestamp_us = detail::read_le32(data + 1200);
  h.status = Vlp16PacketStatus::ok;
  h.reason = "";
  return h;
}

/// Seconds from packet timestamp `from_us` to `to_us`, across the top-of-hour wrap: the result is
/// in [−1800 s, 1800 s) (a later packet is never more than half an hour ahead).
inline double vlp16_time_delta_s(std::uint32_t from_us, std::uint32_t to_us) {
  std::int64_t d = std::int64_t(to_us) - std::int64_t(from_us);
  const std::int64_t hour = vlp16_hour_us, half = hour / 2;
  d %= hour;
  if (d >= half) d -= hour;
  if (d < -half) d += hour;
  return double(d) * 1e-6;
}

/// Per-laser calibration, indexed by laser id (0–15, firing order). The defaults are the VLP-16's
/// factory vertical angles (manual, Table 9-1: −15°, +1°, −13°, +3°, …, −1°, +15°), i.e. the
/// `vert_correction` values of the drivers' VLP16.yaml; the other corrections are zero there. Load
/// other values (e.g. a Puck Hi-Res table) by assigning the arrays.
struct Vlp16Calibration {
  std::array<float, 16> vertical_angle_rad = {
      -0.261799388f, 0.017453293f, -0.226892803f, 0.052359878f, -0.191986218f, 0.087266463f,
      -0.157079633f, 0.122173048f, -0.122173048f, 0.157079633f, -0.087266463f, 0.191986218f,
      -0.052359878f, 0.226892803f, -0.017453293f, 0.261799388f};
  std::array<float, 16> azimuth_offset_rad{};  ///< `rot_correction`: subtracted from the firing azimuth
  std::array<float, 16> distance_offset_m{};   ///< `dist_correction`: added to every non-zero distance
  std::array<float, 16> vertical_offset_m{};   ///< `vert_offset_correction`: added to z

  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    for (int i = 0; i < vlp16_lasers; ++i) {
      if (!std::isfinite(vertical_angle_rad[i]) || std::abs(vertical_angle_rad[i]) >= 1.5707963f)
        return "Vlp16Calibration.vertical_angle_rad must be finite and within (-pi/2, pi/2)";
      if (!std::isfinite(azimuth_offset_rad[i]) || std::abs(azimuth_offset_rad[i]) > 3.1415927f)
        return "Vlp16Calibration.azimuth_offset_rad must be finite and within [-pi, pi]";
      if (!std::isfinite(distance_offset_m[i]) || std::abs(distance_offset_m[i]) > 10.f)
        return "Vlp16Calibration.distance_offset_m must be finite and within [-10, 10] m";
      if (!std::isfinite(vertical_offset_m[i]) || std::abs(vertical_offset_m[i]) > 1.f)
        return "Vlp16Calibration.vertical_offset_m must be finite and within [-1, 1] m";
    }
    return nullptr;
  }
};

/// Which echoes of a dual-return packet become points (single-return packets are unaffected).
#define LIDARLOC_VLP16_DUAL_RETURNS(X)                                                        \
  X(both)      /* last and strongest; the second is dropped when identical to the first */   \
  X(last)      /* the even blocks only */                                                    \
  X(strongest) /* the echo with the higher reflectivity (the last one on a tie) */
LIDARLOC_ENUM(Vlp16DualReturns, std::uint8_t, LIDARLOC_VLP16_DUAL_RETURNS)

/// How firing azimuths are computed (see the file comment and docs/algorithms/velodyne.md):
/// manual — the VLP-16 manual's interpolation; use this. nebula — bit-compatible with the
/// tier4/nebula decoder (which deviates from the manual for dual-return odd blocks and the last
/// block), rounded to 0.01° like nebula; only for comparing with clouds that nebula decoded.
#define LIDARLOC_VLP16_AZIMUTH_MODEL(X) X(manual) X(nebula)
LIDARLOC_ENUM(Vlp16AzimuthModel, std::uint8_t, LIDARLOC_VLP16_AZIMUTH_MODEL)

struct Vlp16DecoderParams {
  Vlp16Calibration calibration;
  float min_range_m = 0.3f;    ///< m; returns at or below are dropped (also 0 = no return)
  float max_range_m = 300.f;   ///< m; returns at or above are dropped
  float min_azimuth_deg = 0.f;    ///< Velodyne azimuth window [min, max], degrees in [0, 360];
  float max_azimuth_deg = 360.f;  ///< min > max selects the window across 0° (e.g. 300 → 60)
  Vlp16DualReturns dual_returns = Vlp16DualReturns::both;
  Vlp16AzimuthModel azimuth_model = Vlp16AzimuthModel::manual;
  std::uint8_t product_id = vlp16_product_id;  ///< expected factory product id; 0 accepts any

  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    if (const char* why = calibration.invalid_reason()) return why;
    if (!std::isfinite(min_range_m) || min_range_m < 0.f)
      return "Vlp16DecoderParams.min_range_m must be finite and >= 0";
    if (!std::isfinite(max_range_m) || max_range_m <= min_range_m)
      return "Vlp16DecoderParams.max_range_m must be finite and > min_range_m";
    if (!(min_azimuth_deg >= 0.f && min_azimuth_deg <= 360.f))
      return "Vlp16DecoderParams.min_azimuth_deg must be within [0, 360]";
    if (!(max_azimuth_deg >= 0.f && max_azimuth_deg <= 360.f))
      return "Vlp16DecoderParams.max_azimuth_deg must be within [0, 360]";
    return nullptr;
  }
};

/// What an echo is, from the packet's return mode and (dual) the comparison of the block pair.
#define LIDARLOC_VLP16_RETURN(X)                                                              \
  X(strongest)             /* single-return packet, strongest mode */                         \
  X(last)                  /* single-return packet, last mode */                              \
  X(dual_identical)        /* dual mode, only one echo (both blocks agree, or one is empty) */ \
  X(dual_last)             /* dual mode, the last of two echoes (even block) */               \
  X(dual_strongest)        /* dual mode, odd block, stronger than the last echo */           \
  X(dual_second_strongest) /* dual mode, odd block, when the last echo is the strongest */
LIDARLOC_ENUM(Vlp16Return, std::uint8_t, LIDARLOC_VLP16_RETURN)

/// One decoded return.
struct Vlp16Point {
  float x = 0.f, y = 0.f, z = 0.f;  ///< m, REP-103 sensor frame
  float distance_m = 0.f;           ///< m, after the distance offset
  float azimuth_rad = 0.f;          ///< Velodyne azimuth of the firing, clockwise, [0, 2π)
  float time_offset_s = 0.f;        ///< s after the packet timestamp (the VLP-16 timing table)
  std::uint8_t intensity = 0;       ///< calibrated reflectivity: 0–100 diffuse, 101–255 retro-reflective
  std::uint8_t laser = 0;           ///< laser id 0–15 (firing order)
  std::uint8_t ring = 0;            ///< 0 = lowest beam … 15 = highest (rank of the vertical angle)
  std::uint8_t block = 0;           ///< data block 0–11
  std::uint8_t sequence = 0;        ///< firing sequence within the block, 0 or 1
  Vlp16Return kind = Vlp16Return::strongest;
};

/// What decode() reports about one packet (status and static reason in the header).
struct Vlp16PacketSummary {
  Vlp16PacketHeader header;
  float first_azimuth_rad = 0.f;  ///< azimuth of the packet's first firing (block 0, laser 0)
  float last_azimuth_rad = 0.f;   ///< azimuth of its last firing (block 11, sequence 1, laser 15)
  std::size_t points = 0;         ///< returns emitted (after range / window / dual filtering)

  bool ok() const { return header.ok(); }
  Vlp16PacketStatus status() const { return header.status; }
  const char* reason() const { return header.reason; }
};

/// Fixed-capacity output of one packet (no heap; 384 points ≈ 12 KiB).
struct Vlp16PacketPoints {
  std::array<Vlp16Point, vlp16_max_points_per_packet> points;
  std::size_t count = 0;
  const Vlp16Point* begin() const { return points.data(); }
  const Vlp16Point* end() const { return points.data() + count; }
};

/// Decodes VLP-16 packets. Holds only fixed-size tables (per-laser trig, ring order). Immutable
/// after construction: decode() is const, reentrant, and allocates nothing.
class Vlp16Decoder {
 public:
  /// Invalid parameters make every decode() return invalid_params with params.invalid_reason().
  explicit Vlp16Decoder(const Vlp16DecoderParams& params = {}) : params_(params), invalid_(params.invalid_reason()) {
    const Vlp16Calibration& c = params_.calibration;
    offsets_zero_ = true;
    for (int i = 0; i < vlp16_lasers; ++i) {
      cos_vert_[i] = static_cast<float>(std::cos(double(c.vertical_angle_rad[i])));
      sin_vert_[i] = static_cast<float>(std::sin(double(c.vertical_angle_rad[i])));
      azimuth_offset_cdeg_[i] = static_cast<float>(double(c.azimuth_offset_rad[i]) * (18000.0 / pi_v<double>));
      if (c.azimuth_offset_rad[i] != 0.f) offsets_zero_ = false;
      int rank = 0;  // ring = rank of the vertical angle (ties by laser id), as the drivers number rings
      for (int j = 0; j < vlp16_lasers; ++j)
        if (c.vertical_angle_rad[j] < c.vertical_angle_rad[i] ||
            (c.vertical_angle_rad[j] == c.vertical_angle_rad[i] && j < i))
          ++rank;
      ring_[i] = static_cast<std::uint8_t>(rank);
    }
  }

  const Vlp16DecoderParams& params() const { return params_; }
  /// params().invalid_reason(), computed once.
  const char* invalid_reason() const { return invalid_; }
  /// Ring (0 = lowest beam) of laser id `laser` (0–15).
  std::uint8_t ring_of_laser(int laser) const { return ring_[laser & 15]; }

  /// Decodes one packet, calling `emit(const Vlp16Point&)` for every return kept, in firing-time
  /// order (dual mode: the last echo before the strongest of the same firing). A malformed packet
  /// emits nothing; the summary's status says why.
  template <typename Emit>
  Vlp16PacketSummary decode(const std::uint8_t* data, std::size_t size, Emit&& emit) const;

  /// Azimuths (rad, [0, 2π)) of the first and last firing of a valid packet under the configured
  /// model — where the packet starts and ends in the rotation, without decoding its points.
  struct FiringSpan {
    float first_rad, last_rad;
  };
  FiringSpan firing_span(const Vlp16PacketHeader& h) const {
    detail::BlockAzimuth blk[12];
    block_azimuths(h, blk);
    constexpr float cdeg_to_rad = float(pi_v<double> / 18000.0);
    return {firing_azimuth_cdeg(blk[0], 0, 0) * cdeg_to_rad, firing_azimuth_cdeg(blk[11], 1, 15) * cdeg_to_rad};
  }

  /// Decodes one packet into a fixed-capacity buffer (out.count = points kept).
  Vlp16PacketSummary decode(const std::uint8_t* data, std::size_t size, Vlp16PacketPoints& out) const {
    out.count = 0;
    return decode(data, size, [&out](const Vlp16Point& p) { out.points[out.count++] = p; });
  }

 private:
  struct Echo {
    std::uint16_t raw;  // 2 mm units, 0 = none
    std::uint8_t intensity;
  };
  static Echo echo_at(const std::uint8_t* data, int block, int channel) {
    const std::uint8_t* p = data + 100 * block + 4 + 3 * channel;
    return {detail::read_le16(p), p[2]};
  }
  bool in_window(float azimuth_deg) const {
    const float lo = params_.min_azimuth_deg, hi = params_.max_azimuth_deg;
    return lo <= hi ? (azimuth_deg >= lo && azimuth_deg <= hi) : (azimuth_deg >= lo || azimuth_deg <= hi);
  }
  void block_azimuths(const Vlp16PacketHeader& h, detail::BlockAzimuth (&blk)[12]) const {
    if (params_.azimuth_model == Vlp16AzimuthModel::nebula) detail::nebula_block_azimuths(h.azimuth_cdeg, h.dual(), blk);
    else detail::manual_block_azimuths(h.azimuth_cdeg, h.dual(), blk);
  }
  /// Azimuth (0.01°, [0, 36000)) of firing (f, s) of a block, by the configured model.
  float firing_azimuth_cdeg(const detail::BlockAzimuth& blk, int f, int s) const;

  Vlp16DecoderParams params_;
  const char* invalid_ = nullptr;  // params_.invalid_reason()
  float cos_vert_[16] = {}, sin_vert_[16] = {};
  float azimuth_offset_cdeg_[16] = {};
  std::uint8_t ring_[16] = {};
  bool offsets_zero_ = true;
};

inline float Vlp16Decoder::firing_azimuth_cdeg(const detail::BlockAzimuth& blk, int f, int s) const {
  if (params_.azimuth_model == Vlp16AzimuthModel::nebula) {
    // Float arithmetic and rounding to the encoder's 0.01° exactly as nebula evaluates it, so the
    // compatibility model lands on the same 0.01° bin (half-way cases included).
    float a = blk.base_cdeg + (blk.gap_cdeg * (float(s) * 2.304f + float(f) * 55.296f)) / 110.592f -
              azimuth_offset_cdeg_[s];
    if (a < 0.f) a += 36000.f;
    return static_cast<float>(static_cast<std::uint32_t>(std::round(a)) % 36000u);
  }
  // Manual: linear in time across the block (f·55.296 + s·2.304 µs of 110.592 µs).
  double a = double(blk.base_cdeg) + double(blk.gap_cdeg) * (double(f) * 24.0 + double(s)) / 48.0 -
             double(azimuth_offset_cdeg_[s]);
  a = std::fmod(a, 36000.0);
  if (a < 0.0) a += 36000.0;
  return static_cast<float>(a);
}

template <typename Emit>
Vlp16PacketSummary Vlp16Decoder::decode(const std::uint8_t* data, std::size_t size, Emit&& emit) const {
  Vlp16PacketSummary sum;
  if (invalid_) {
    sum.header.status = Vlp16PacketStatus::invalid_params;
    sum.header.reason = invalid_;
    return sum;
  }
  sum.header = parse_vlp16_header(data, size, params_.product_id);
  if (!sum.header.ok()) return sum;
  const Vlp16PacketHeader& h = sum.header;
  const bool dual = h.dual();
  const bool nebula = params_.azimuth_model == Vlp16AzimuthModel::nebula;

  detail::BlockAzimuth blk[12];
  block_azimuths(h, blk);
  constexpr float cdeg_to_rad = float(pi_v<double> / 18000.0);
  constexpr float two_pi_f = float(2 * pi_v<double>);
  sum.first_azimuth_rad = firing_azimuth_cdeg(blk[0], 0, 0) * cdeg_to_rad;
  sum.last_azimuth_rad = firing_azimuth_cdeg(blk[11], 1, 15) * cdeg_to_rad;

  const float min_r = params_.min_range_m, max_r = params_.max_range_m;
  const bool window_all = params_.min_azimuth_deg <= 0.f && params_.max_azimuth_deg >= 360.f;
  const Vlp16Return single_kind =
      h.return_mode == Vlp16ReturnMode::last ? Vlp16Return::last : Vlp16Return::strongest;

  Vlp16Point p;
  // Writes the point for echo `e` of firing (block b, sequence f, laser s) at azimuth `az_cdeg`.
  auto make = [&](int b, int f, int s, Echo e, float az_cdeg, float cos_a, float sin_a, Vlp16Return kind) {
    const float d = float(e.raw) * 0.002f + params_.calibration.distance_offset_m[s];
    if (!(d > min_r && d < max_r)) return;
    const float xy = d * cos_vert_[s];
    p.x = xy * cos_a;
    p.y = -(xy * sin_a);
    p.z = d * sin_vert_[s] + params_.calibration.vertical_offset_m[s];
    p.distance_m = d;
    p.azimuth_rad = az_cdeg * cdeg_to_rad;
    if (p.azimuth_rad >= two_pi_f) p.azimuth_rad = 0.f;  // 35999.999…° rounds up to 2π in float
    // Timing table: unit u fires at 2u·55.296 µs (u = block, or block pair in dual mode).
    const int unit = dual ? b / 2 : b;
    p.time_offset_s = float(((2 * unit + f) * vlp16_sequence_period_us + s * vlp16_firing_period_us) * 1e-6);
    p.intensity = e.intensity;
    p.laser = static_cast<std::uint8_t>(s);
    p.ring = ring_[s];
    p.block = static_cast<std::uint8_t>(b);
    p.sequence = static_cast<std::uint8_t>(f);
    p.kind = kind;
    emit(static_cast<const Vlp16Point&>(p));
    ++sum.points;
  };

  // Direction of firing (b, f, s): returns false when outside the azimuth window.
  struct Dir {
    float az_cdeg, c, s;
  };
  // Manual model without per-laser azimuth offsets: the 16 firings of a sequence are equally
  // spaced in azimuth, so one sin/cos per sequence and a rotation recurrence give all 16
  // directions (float: firmware FPUs are single precision; 16 steps keep the error < 1e-6 rad).
  const bool fast = !nebula && offsets_zero_;
  float seq_az[16], seq_c[16], seq_s[16];
  auto sequence_directions = [&](const detail::BlockAzimuth& b, int f) {
    double a0 = std::fmod(double(b.base_cdeg) + double(b.gap_cdeg) * (24.0 * f) / 48.0, 36000.0);
    if (a0 < 0) a0 += 36000.0;
    const double step = double(b.gap_cdeg) / 48.0;  // 0.01° per 2.304 µs firing slot
    const float rad0 = float(a0 * (pi_v<double> / 18000.0)), drad = float(step * (pi_v<double> / 18000.0));
    float c = std::cos(rad0), sn = std::sin(rad0);
    const float cd = std::cos(drad), sd = std::sin(drad);
    for (int k = 0; k < vlp16_lasers; ++k) {
      float a = float(a0 + k * step);
      if (a >= 36000.f) a -= 36000.f;
      if (a < 0.f) a += 36000.f;
      seq_az[k] = a, seq_c[k] = c, seq_s[k] = sn;
      const float c_next = c * cd - sn * sd;
      sn = sn * cd + c * sd;
      c = c_next;
    }
  };
  auto direction = [&](int b, int f, int s, Dir& out) {
    if (fast) {
      if (!window_all && !in_window(seq_az[s] * 0.01f)) return false;
      out = {seq_az[s], seq_c[s], seq_s[s]};
      return true;
    }
    const float az = firing_azimuth_cdeg(blk[b], f, s);
    if (!window_all && !in_window(az * 0.01f)) return false;
    if (nebula) {
      // nebula's sin/cos table: float radians of the 0.01° bin, cosf/sinf.
      const float rad = static_cast<float>(double(0.01f * az) * pi_v<double> / 180.0);
      out = {az, std::cos(rad), std::sin(rad)};
    } else {
      const double rad = double(az) * (pi_v<double> / 18000.0);
      out = {az, static_cast<float>(std::cos(rad)), static_cast<float>(std::sin(rad))};
    }
    return true;
  };
  // nebula skips a whole block whose (model) azimuth lies outside a non-wrapping window.
  auto block_in_window = [&](int b) {
    if (!nebula || window_all || params_.min_azimuth_deg > params_.max_azimuth_deg) return true;
    return in_window(blk[b].base_cdeg * 0.01f);
  };

  const int units = dual ? 6 : 12;
  for (int u = 0; u < units; ++u) {
    for (int f = 0; f < 2; ++f) {
      if (fast) sequence_directions(blk[dual ? 2 * u : u], f);
      for (int s = 0; s < vlp16_lasers; ++s) {
        const int ch = 16 * f + s;
        Dir dir{};
        if (!dual) {
          const Echo e = echo_at(data, u, ch);
          if (e.raw == 0 || !block_in_window(u) || !direction(u, f, s, dir)) continue;
          make(u, f, s, e, dir.az_cdeg, dir.c, dir.s, single_kind);
          continue;
        }
        const int be = 2 * u, bo = 2 * u + 1;
        const Echo last = echo_at(data, be, ch), other = echo_at(data, bo, ch);
        if (last.raw == 0 && other.raw == 0) continue;
        const bool identical = last.raw == other.raw;
        // One echo when both blocks agree or one is empty; otherwise the odd block holds the
        // strongest echo, or the second strongest when the last one is the strongest.
        const bool single_echo = identical || last.raw == 0 || other.raw == 0;
        const Vlp16Return odd_kind = single_echo ? Vlp16Return::dual_identical
                                     : other.intensity >= last.intensity ? Vlp16Return::dual_strongest
                                                                         : Vlp16Return::dual_second_strongest;
        bool use_last = last.raw != 0, use_other = other.raw != 0 && !identical;
        if (params_.dual_returns == Vlp16DualReturns::last) {
          use_other = false;
        } else if (params_.dual_returns == Vlp16DualReturns::strongest) {
          const bool other_stronger = use_other && (last.raw == 0 || other.intensity > last.intensity);
          use_last = use_last && !other_stronger;
          use_other = other_stronger;
        }
        bool have_dir = false;
        if (use_last && block_in_window(be) && direction(be, f, s, dir)) {
          have_dir = true;
          make(be, f, s, last, dir.az_cdeg, dir.c, dir.s,
               single_echo ? Vlp16Return::dual_identical : Vlp16Return::dual_last);
        }
        // Both blocks of a pair are the same firing, so they share its direction — except in the
        // nebula model, which gives the odd block its own azimuth.
        if (use_other && block_in_window(bo) && ((have_dir && !nebula) || direction(bo, f, s, dir)))
          make(bo, f, s, other, dir.az_cdeg, dir.c, dir.s, odd_kind);
      }
    }
  }
  return sum;
}

}  // namespace lidarloc
