#pragma once
/// @file
/// Vlp16ScanAssembler / Vlp16FrameAssembler — VLP-16 packets (io/vlp16_packet.hpp) into whole
/// rotations, cut at an azimuth (or where the caller says), with x y z intensity ring and
/// per-point time. What firmware on the robot runs between the UDP socket and the detector.
///
/// Timing: a point's time is its packet's timestamp plus its firing offset (the VLP-16 timing
/// table), relative to the rotation's first packet, across the top-of-hour wrap (seconds).
/// Frame: the decoder's REP-103 sensor frame.
///
/// Errors: malformed packets are counted in the rotation's info and skipped; invalid parameters
/// make add_packet() return invalid_params (naming the field) and finish_scan() false.
/// Heap: see the class comment (after two or three rotations of the same size, none).
/// Thread safety: an assembler is not thread-safe.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/io/vlp16_frame.hpp"
#include "lidarloc/io/vlp16_packet.hpp"

namespace lidarloc {

/// Where one rotation ends and the next begins: azimuth — at `cut_azimuth_deg`, point by point
/// (the packet that crosses it is split); manual — only when the caller calls finish_scan() (e.g.
/// at a recorded scan boundary).
#define LIDARLOC_VLP16_SCAN_CUT(X) X(azimuth) X(manual)
LIDARLOC_ENUM(Vlp16ScanCut, std::uint8_t, LIDARLOC_VLP16_SCAN_CUT)

struct Vlp16ScanParams {
  Vlp16DecoderParams decoder;
  Vlp16ScanCut cut = Vlp16ScanCut::azimuth;
  float cut_azimuth_deg = 0.f;      ///< Velodyne azimuth (degrees, [0, 360)) where a rotation starts
  std::size_t reserve_points = 0;   ///< optional capacity hint per buffer (≈ 30 000 for a VLP-16 rotation)

  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    if (const char* why = decoder.invalid_reason()) return why;
    if (!(cut_azimuth_deg >= 0.f && cut_azimuth_deg < 360.f))
      return "Vlp16ScanParams.cut_azimuth_deg must be within [0, 360)";
    return nullptr;
  }
};

/// Facts about one assembled rotation.
struct Vlp16ScanInfo {
  std::size_t points = 0;
  std::size_t packets = 0;            ///< packets that contributed points or firings
  std::size_t malformed_packets = 0;  ///< packets skipped while this rotation was assembled
  std::uint32_t start_timestamp_us = 0;  ///< timestamp of the first contributing packet; point times are relative to it
  double duration_s = 0.0;            ///< time of the last firing, relative to the start
  bool full_rotation = false;         ///< began where the previous one ended (false for the first after construction / reset())
};

/// What add_packet() did with one packet.
struct Vlp16AddResult {
  Vlp16PacketSummary packet;     ///< the packet's status and summary
  bool scan_completed = false;   ///< true: `scan_out` now holds a finished rotation (see last_scan())
};

/// Accumulates packets into rotations, writing x y z intensity ring time (time in s since the
/// rotation's first packet timestamp) into a caller-reused frame: `Vlp16ScanAssembler` writes a
/// PointCloud<float> (intensity converted to float), `Vlp16FrameAssembler` a Vlp16Frame (the
/// reflectivity byte as sent: what firmware feeds the beacon detector). Both cut, time and order
/// the points identically; only the intensity's storage type differs.
///
/// Buffers: the assembler owns two frames (the rotation being built and the start of the next);
/// a completed rotation is *swapped* into `scan_out`, whose old buffers come back into rotation.
/// So after two or three rotations of the same size nothing is allocated any more (reserve_points
/// makes that immediate). Not thread-safe.
template <typename Frame>
class BasicVlp16ScanAssembler {
  static_assert(std::is_same_v<Frame, PointCloud<float>> || std::is_same_v<Frame, Vlp16Frame>,
                "lidarloc: a VLP-16 rotation is assembled into PointCloud<float> or Vlp16Frame");

 public:
  explicit BasicVlp16ScanAssembler(const Vlp16ScanParams& params = {})
      : params_(params), invalid_(params.invalid_reason()), decoder_(params.decoder) {
    cut_rad_ = double(params.cut_azimuth_deg) * (pi_v<double> / 180.0);
    for (Frame* c : {&current_, &next_}) prepare(*c);
  }

  const Vlp16Decoder& decoder() const { return decoder_; }
  const Vlp16ScanParams& params() const { return params_; }
  /// params().invalid_reason(), computed once.
  const char* invalid_reason() const { return invalid_; }
  /// The rotation last handed out by add_packet / finish_scan.
  const Vlp16ScanInfo& last_scan() const { return last_info_; }
  /// Points of the rotation being assembled.
  std::size_t pending_points() const { return current_.size(); }

  /// Decodes `data` into the current rotation. When the packet completes a rotation (the azimuth
  /// cut is crossed), that rotation is swapped into `scan_out` (its previous content is discarded,
  /// its buffers recycled) and scan_completed is true; otherwise `scan_out` is untouched.
  /// Malformed packets are counted in the rotation's info and skipped.
  Vlp16AddResult add_packet(const std::uint8_t* data, std::size_t size, Frame& scan_out) {
    Vlp16AddResult r;
    if (invalid_) {
      r.packet.header.status = Vlp16PacketStatus::invalid_params;
      r.packet.header.reason = invalid_;
      return r;
    }
    const Vlp16PacketHeader h = parse_vlp16_header(data, size, params_.decoder.product_id);
    if (!h.ok()) {
      r.packet.header = h;
      ++cur_info_.malformed_packets;
      return r;
    }
    // Route the packet: all of it to the current rotation; all of it to a new one (the cut lies
    // between the previous packet and this one); or split by each point's azimuth (the cut lies
    // inside this packet). Deciding by the firings' azimuths, not by point order, keeps the split
    // exact whatever the order of returns.
    enum class Route { current, fresh, split } route = Route::current;
    const auto span = decoder_.firing_span(h);
    const double first = phase(span.first_rad), last = phase(span.last_rad);
    if (params_.cut == Vlp16ScanCut::azimuth) {
      if (have_prev_ && first + pi_v<double> < prev_last_phase_) route = Route::fresh;
      else if (last + pi_v<double> < first) route = Route::split;
    }
    have_prev_ = true;
    prev_last_phase_ = last;

    if (route == Route::fresh) r.scan_completed = complete(scan_out);
    const double end_offset = last_firing_offset_s(h);
    note_packet(cur_info_, h.timestamp_us, end_offset);
    if (route == Route::split) note_packet(next_info_, h.timestamp_us, end_offset);
    r.packet = decoder_.decode(data, size, [&](const Vlp16Point& p) {
      if (route == Route::split && phase(p.azimuth_rad) < pi_v<double>) append(next_, next_info_, h.timestamp_us, p);
      else append(current_, cur_info_, h.timestamp_us, p);
    });
    if (route == Route::split) r.scan_completed = complete(scan_out) || r.scan_completed;
    return r;
  }

  /// Ends the current rotation now (manual cut, or the end of the stream): swaps it into
  /// `scan_out` and returns true, or returns false (scan_out untouched) when it has no points.
  bool finish_scan(Frame& scan_out) { return invalid_ == nullptr && complete(scan_out); }

  /// Forgets the rotation being assembled (e.g. after a stream discontinuity).
  void reset() {
    current_.clear();
    next_.clear();
    cur_info_ = {};
    next_info_ = {};
    have_prev_ = false;
    started_at_cut_ = false;
  }

 private:
  /// Offset of a packet's last firing from its timestamp: 23 sequences later in single-return
  /// mode, 11 in dual (a pair fires once), plus 15 lasers.
  static double last_firing_offset_s(const Vlp16PacketHeader& h) {
    const int seq = h.dual() ? 11 : 23;
    return (seq * vlp16_sequence_period_us + 15 * vlp16_firing_period_us) * 1e-6;
  }
  /// Angle after the cut, [0, 2π).
  double phase(float azimuth_rad) const {
    double a = std::fmod(double(azimuth_rad) - cut_rad_, 2 * pi_v<double>);
    if (a < 0) a += 2 * pi_v<double>;
    return a;
  }
  void prepare(Frame& c) const {
    c.has_intensity = c.has_ring = c.has_time = true;
    if (params_.reserve_points) c.reserve(params_.reserve_points);
  }
  /// Counts a packet into a rotation; its first packet's timestamp is the rotation's time origin.
  static void note_packet(Vlp16ScanInfo& info, std::uint32_t ts, double end_offset_s) {
    if (info.packets == 0) info.start_timestamp_us = ts;
    ++info.packets;
    const double end = vlp16_time_delta_s(info.start_timestamp_us, ts) + end_offset_s;
    if (end > info.duration_s) info.duration_s = end;
  }
  static void append(Frame& c, const Vlp16ScanInfo& info, std::uint32_t ts, const Vlp16Point& p) {
    // PointCloud<float>'s push_back takes the intensity as float, Vlp16Frame's as the byte.
    c.push_back(p.x, p.y, p.z, p.intensity, p.ring, vlp16_time_delta_s(info.start_timestamp_us, ts) + double(p.time_offset_s));
  }
  /// Hands the current rotation out (if it has points) and promotes the points after the cut to
  /// the new current rotation. Returns whether a rotation was handed out.
  bool complete(Frame& scan_out) {
    bool handed = false;
    if (!current_.empty()) {
      cur_info_.points = current_.size();
      cur_info_.full_rotation = started_at_cut_;
      last_info_ = cur_info_;
      std::swap(current_, scan_out);  // scan_out's old buffers are recycled below
      current_.clear();
      prepare(current_);
      handed = true;
    } else {
      next_info_.malformed_packets += cur_info_.malformed_packets;
    }
    std::swap(current_, next_);
    cur_info_ = next_info_;
    next_info_ = {};
    next_.clear();
    started_at_cut_ = true;
    return handed;
  }

  Vlp16ScanParams params_;
  const char* invalid_ = nullptr;  // params_.invalid_reason()
  Vlp16Decoder decoder_;
  double cut_rad_ = 0.0;
  Frame current_, next_;
  Vlp16ScanInfo cur_info_, next_info_, last_info_;
  bool have_prev_ = false;
  double prev_last_phase_ = 0.0;
  bool started_at_cut_ = false;
};

/// Rotations as PointCloud<float> (intensity as float): the general container.
using Vlp16ScanAssembler = BasicVlp16ScanAssembler<PointCloud<float>>;
/// Rotations as Vlp16Frame (reflectivity as the packet's byte): packets → frame → detect.
using Vlp16FrameAssembler = BasicVlp16ScanAssembler<Vlp16Frame>;

}  // namespace lidarloc
