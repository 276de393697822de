#pragma once
/// @file
/// LidarCheck — the pre-logging check of Sood 2017 (§3.1.1, "Pre-logging check"): before logging,
/// make sure the LiDAR turns at the rate the driver assumes. The paper plots a histogram of the
/// scan rate and the azimuth over one published scan: with driver and firmware both at 10 Hz a
/// scan wraps 2π; with the driver at 10 Hz and the firmware at 20 Hz it wraps 4π (the sensor
/// turns twice per published scan and the data are corrupted).
///
/// This check measures the same from the packets themselves (each VLP-16 packet carries its
/// firing time, µs since the top of the hour, and its encoder azimuth), with no driver involved:
///  - the rotation rate: mean (unwrapped azimuth over time), per revolution (between crossings of
///    azimuth 0), and a histogram of the packet-to-packet rate ("scans per second");
///  - the azimuth sweep of each driver scan: scans as the driver would publish them at the
///    expected rate (windows of 1/expected_hz), or as it did publish them (a recorded scan index
///    per packet). 2π passes; 4π is the paper's 10-vs-20 Hz fault;
///  - missing packets (a time or azimuth step well above the median step), duplicated packets
///    (byte-identical to one of the last few), packets out of time order, malformed packets.
/// The same rate / sweep test runs on a decoded cloud with per-point time (check_cloud_rotation).
///
/// Protocol: parameters at construction (invalid ones make evaluate() return invalid_params
/// naming the field); add_packet()/add_sample() feed it; evaluate() (or evaluate_cloud()) returns
/// a LidarCheckResult by value — status (the most severe problem), static reason, counts and
/// figures — and the detailed outputs (every problem, per-revolution rates, the rate histogram,
/// the driver scans, the gaps, and message(): every problem in words with its figures) are
/// accessors valid until the next evaluate().
///
/// Heap: the check keeps one sample per packet (O(packets)) and evaluate() fills vectors and a
/// message string — it is a diagnostic, not a per-frame path. Never throws or prints; malformed
/// input is counted, never fatal. Not thread-safe.
/// Reference (Sood 2017): V. Sood, "A 3D Data Acquisition Cart with Applications to Warehouse
///   Automation" (M.S. thesis, Lehigh University, 2017).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/io/vlp16_packet.hpp"

namespace lidarloc {

struct LidarCheckParams {
  double expected_hz = 10.0;        ///< the driver's configured rotation rate, Hz, in (0, 100]
  double rate_tolerance = 0.05;     ///< relative: |measured − expected| ≤ tolerance · expected passes
  double sweep_tolerance = 0.1;     ///< relative: a driver scan passes when |sweep − 2π| ≤ tolerance · 2π
  double gap_factor = 1.5;          ///< a packet step (time or azimuth) above gap_factor × the median is a gap
  double histogram_bin_hz = 0.5;    ///< width of the rate histogram's bins, Hz (centred on multiples of it)
  std::uint8_t product_id = vlp16_product_id;  ///< expected factory product id (0 = any)

  const char* invalid_reason() const {
    if (!(expected_hz > 0.0 && expected_hz <= 100.0)) return "LidarCheckParams.expected_hz must be in (0, 100]";
    if (!(rate_tolerance > 0.0 && rate_tolerance < 1.0)) return "LidarCheckParams.rate_tolerance must be in (0, 1)";
    if (!(sweep_tolerance > 0.0 && sweep_tolerance < 0.5))
      return "LidarCheckParams.sweep_tolerance must be in (0, 0.5)";
    if (!(gap_factor > 1.0 && gap_factor < 100.0)) return "LidarCheckParams.gap_factor must be in (1, 100)";
    if (!(histogram_bin_hz > 0.0 && histogram_bin_hz <= 100.0))
      return "LidarCheckParams.histogram_bin_hz must be in (0, 100]";
    return nullptr;
  }
};

/// The check's outcome: ok, or the most severe problem found (most severe first).
#define LIDARLOC_LIDAR_CHECK_STATUS(X)                                                        \
  X(ok)                                                                                       \
  X(invalid_params)    /* the LidarCheckParams are invalid (the reason names the field) */   \
  X(insufficient_data) /* fewer than 3 usable packets, or less than one driver scan of data */ \
  X(malformed_packets) /* some packets are not valid VLP-16 data packets */                  \
  X(sweep_mismatch)    /* a driver scan sweeps != 2 pi: driver and firmware disagree on the rate */ \
  X(rate_mismatch)     /* the measured rotation rate is not the expected one */              \
  X(packet_loss)       /* gaps in time / azimuth: packets were dropped */                    \
  X(duplicate_packets) /* byte-identical packets repeated */                                 \
  X(out_of_order)      /* packets whose timestamp is before their predecessor's */
LIDARLOC_ENUM(LidarCheckStatus, std::uint8_t, LIDARLOC_LIDAR_CHECK_STATUS)

/// The static reason of each status (the result's `reason`; message() adds the figures).
inline const char* lidar_check_reason(LidarCheckStatus s) {
  switch (s) {
    case LidarCheckStatus::ok: return "";
    case LidarCheckStatus::invalid_params: return "invalid LidarCheckParams";
    case LidarCheckStatus::insufficient_data: return "fewer than 3 usable packets, or less than one driver scan of data";
    case LidarCheckStatus::malformed_packets: return "some packets are not valid VLP-16 data packets";
    case LidarCheckStatus::sweep_mismatch: return "a driver scan does not sweep one turn: driver and firmware disagree on the rate";
    case LidarCheckStatus::rate_mismatch: return "the measured rotation rate is not the expected one";
    case LidarCheckStatus::packet_loss: return "gaps in time or azimuth: packets were dropped";
    case LidarCheckStatus::duplicate_packets: return "byte-identical packets are repeated";
    case LidarCheckStatus::out_of_order: return "packets have a timestamp before their predecessor's";
  }
  return "unknown";
}

struct LidarRateBin {
  double hz = 0.0;         ///< bin centre (a multiple of histogram_bin_hz)
  std::size_t count = 0;   ///< packet-to-packet steps whose rate falls in [hz − w/2, hz + w/2)
};

/// One driver scan: a window of 1/expected_hz seconds, or one recorded scan index.
struct LidarScanSweep {
  int scan_id = -1;             ///< the recorded scan index, or the window number
  std::size_t first_packet = 0;  ///< arrival index of its first packet
  std::size_t packets = 0;
  double start_s = 0.0;         ///< s since the first packet
  double duration_s = 0.0;
  double sweep_rad = 0.0;       ///< azimuth swept (2π for one turn)
  int wraps = 0;                ///< crossings of azimuth 0 inside the scan
};

/// A step between two consecutive packets that is too long in time or azimuth.
struct LidarGap {
  std::size_t packet = 0;       ///< arrival index of the packet after the gap
  double dt_s = 0.0;
  double azimuth_step_rad = 0.0;
  std::size_t missing = 0;      ///< estimated packets lost
};

/// One evaluate(): the status and the figures (the lists are accessors of LidarCheck).
struct LidarCheckResult {
  LidarCheckStatus status = LidarCheckStatus::insufficient_data;
  const char* reason = "";                    ///< static text of the status ("" when ok)
  std::size_t problem_count = 0;              ///< failed tests (see LidarCheck::problems())

  std::size_t packets = 0;             ///< packets (or samples) given
  std::size_t valid_packets = 0;       ///< used for the measurement
  std::size_t malformed_packets = 0;
  std::size_t duplicate_packets = 0;
  std::size_t out_of_order_packets = 0;
  std::size_t missing_packets = 0;     ///< estimated, summed over the gaps
  std::size_t first_malformed_packet = 0;            ///< arrival index (valid when malformed_packets > 0)
  Vlp16PacketStatus first_malformed_status = Vlp16PacketStatus::ok;
  std::size_t first_malformed_byte = 0;              ///< offset inside that packet
  std::size_t first_duplicate_packet = 0;            ///< arrival index (valid when duplicate_packets > 0)
  bool dual_return = false;            ///< the packets are dual-return (else single)

  double duration_s = 0.0;             ///< first to last valid packet
  double packet_rate_hz = 0.0;         ///< 1 / median packet period
  double azimuth_step_rad = 0.0;       ///< median azimuth step between packets
  double expected_hz = 0.0;
  double measured_hz = 0.0;            ///< unwrapped azimuth / (2π · duration)
  bool scans_from_index = false;       ///< scans are the recorded scan index (else windows of 1/expected_hz)

  bool ok() const { return status == LidarCheckStatus::ok; }
};

namespace detail {

inline double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(mid), v.end());
  return v[mid];
}

inline std::string fmt(const char* f, double a, double b = 0.0, double c = 0.0, double d = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c, d);
  return buf;
}

}  // namespace detail

/// Accumulates packets (or time/azimuth samples), then result() analyses them.
class LidarCheck {
 public:
  explicit LidarCheck(const LidarCheckParams& params = {}) : params_(params), invalid_(params.invalid_reason()) {}

  const LidarCheckParams& params() const { return params_; }

  /// Adds one raw 1206-byte payload, in arrival order. `scan_id` ≥ 0 is the driver scan the packet
  /// was published in (e.g. the bag's VelodyneScan message); give it for every packet or none.
  void add_packet(const std::uint8_t* data, std::size_t size, int scan_id = -1) {
    const std::size_t index = arrivals_++;
    const Vlp16PacketHeader h = parse_vlp16_header(data, size, params_.product_id);
    if (!h.ok()) {
      if (malformed_++ == 0) {
        first_malformed_ = index;
        first_malformed_status_ = h.status;
        first_malformed_byte_ = h.error_byte;
      }
      return;
    }
    if (is_duplicate(data, h)) {
      if (duplicates_++ == 0) first_duplicate_ = index;
      return;
    }
    double t = 0.0;
    if (have_ts_) {
      const double dt = vlp16_time_delta_s(last_ts_, h.timestamp_us);
      if (dt < 0.0) {  // before its predecessor: cannot be placed in the rotation
        ++out_of_order_;
        return;
      }
      t = samples_.back().t + dt;
    }
    have_ts_ = true;
    last_ts_ = h.timestamp_us;
    if (h.dual()) dual_ = true;
    push(t, double(h.azimuth_cdeg[0]) * (pi_v<double> / 18000.0), scan_id, index);
  }

  /// Adds a sample directly: the sensor pointed at Velodyne azimuth `azimuth_rad` (clockwise from
  /// x forward) at `time_s`. Samples must come in time order (earlier ones are counted out of order).
  void add_sample(double time_s, double azimuth_rad, int scan_id = -1) {
    const std::size_t index = arrivals_++;
    if (!std::isfinite(time_s) || !std::isfinite(azimuth_rad)) {
      if (malformed_++ == 0) first_malformed_ = index;
      return;
    }
    if (!samples_.empty() && time_s < samples_.back().t) {
      ++out_of_order_;
      return;
    }
    double a = std::fmod(azimuth_rad, 2 * pi_v<double>);
    if (a < 0) a += 2 * pi_v<double>;
    push(time_s, a, scan_id, index);
  }

  /// Forgets everything added (the parameters stay).
  void reset() {
    samples_.clear();
    arrivals_ = malformed_ = duplicates_ = out_of_order_ = 0;
    first_malformed_ = first_malformed_byte_ = first_duplicate_ = 0;
    first_malformed_status_ = Vlp16PacketStatus::ok;
    have_ts_ = dual_ = false;
    last_ts_ = 0;
    recent_count_ = recent_next_ = 0;
    signed_steps_ = false;
  }

  /// Analyses everything added so far.
  LidarCheckResult evaluate();

  /// The rate / sweep test on one decoded scan with per-point time (e.g. a published cloud), in
  /// place of the packets added so far (reset() first): the whole cloud is one driver scan; its
  /// sweep should be 2π and its rate the expected one. Points are taken in time order; azimuth is
  /// the Velodyne azimuth of (x, y) (REP-103: α = atan2(−y, x)). Gap and duplicate tests do not
  /// apply to points (missing returns are normal). A cloud without a time field, or with fewer
  /// than 3 finite points, is insufficient_data.
  LidarCheckResult evaluate_cloud(const PointView& cloud);

  /// Every failed test of the last evaluate(), most severe first (empty when ok).
  const std::vector<LidarCheckStatus>& problems() const { return problems_; }
  /// 1 / time between consecutive crossings of azimuth 0, Hz.
  const std::vector<double>& revolution_hz() const { return revolution_hz_; }
  const std::vector<LidarRateBin>& rate_histogram() const { return rate_histogram_; }
  /// The driver scans: recorded scan indices, or windows of 1 / expected_hz.
  const std::vector<LidarScanSweep>& scans() const { return scans_; }
  const std::vector<LidarGap>& gaps() const { return gaps_; }
  /// Every problem found in words with its figures, most severe first; or why it passed.
  const std::string& message() const { return message_; }

 private:
  struct Sample {
    double t;    // s (packet streams: since the first packet)
    double az;   // rad, [0, 2π)
    int scan;
    std::size_t index;
  };
  struct Recent {
    std::uint64_t hash;
    std::uint32_t ts;
  };
  static constexpr std::size_t recent_size = 32;

  void push(double t, double az, int scan, std::size_t index) { samples_.push_back({t, az, scan, index}); }

  static std::uint64_t fnv1a(const std::uint8_t* p, std::size_t n) {
    std::uint64_t h = 1469598103934665603ull;
    for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
    return h;
  }
  /// Byte-identical to one of the last `recent_size` packets (a network or recorder repeat).
  bool is_duplicate(const std::uint8_t* data, const Vlp16PacketHeader& h) {
    const Recent r{fnv1a(data, vlp16_packet_size), h.timestamp_us};
    for (std::size_t i = 0; i < recent_count_; ++i)
      if (recent_[i].hash == r.hash && recent_[i].ts == r.ts) return true;
    recent_[recent_next_] = r;
    recent_next_ = (recent_next_ + 1) % recent_size;
    recent_count_ = std::min(recent_count_ + 1, recent_size);
    return false;
  }

  LidarCheckParams params_;
  const char* invalid_ = nullptr;  // params_.invalid_reason()
  std::vector<Sample> samples_;
  std::size_t arrivals_ = 0, malformed_ = 0, duplicates_ = 0, out_of_order_ = 0;
  std::size_t first_malformed_ = 0, first_malformed_byte_ = 0, first_duplicate_ = 0;
  Vlp16PacketStatus first_malformed_status_ = Vlp16PacketStatus::ok;
  bool have_ts_ = false, dual_ = false;
  std::uint32_t last_ts_ = 0;
  Recent recent_[recent_size] = {};
  std::size_t recent_count_ = 0, recent_next_ = 0;

  bool signed_steps_ = false;  // point samples: allow small backward steps, no gap tests
  // Outputs of the last evaluate().
  std::vector<LidarCheckStatus> problems_;
  std::vector<double> revolution_hz_;
  std::vector<LidarRateBin> rate_histogram_;
  std::vector<LidarScanSweep> scans_;
  std::vector<LidarGap> gaps_;
  std::string message_;
};

inline LidarCheckResult LidarCheck::evaluate() {
  using detail::fmt;
  LidarCheckResult r;
  problems_.clear();
  revolution_hz_.clear();
  rate_histogram_.clear();
  scans_.clear();
  gaps_.clear();
  message_.clear();
  if (invalid_) {
    r.status = LidarCheckStatus::invalid_params;
    r.reason = invalid_;
    message_ = invalid_;
    return r;
  }
  r.packets = arrivals_;
  r.valid_packets = samples_.size();
  r.malformed_packets = malformed_;
  r.duplicate_packets = duplicates_;
  r.out_of_order_packets = out_of_order_;
  r.first_malformed_packet = first_malformed_;
  r.first_malformed_status = first_malformed_status_;
  r.first_malformed_byte = first_malformed_byte_;
  r.first_duplicate_packet = first_duplicate_;
  r.dual_return = dual_;
  r.expected_hz = params_.expected_hz;
  const double two_pi = 2 * pi_v<double>;
  const std::size_t n = samples_.size();

  // Steps between consecutive samples, and their medians (the nominal packet period and step).
  std::vector<double> dts, dths;
  for (std::size_t k = 1; k < n; ++k) {
    double d = std::fmod(samples_[k].az - samples_[k - 1].az, two_pi);
    if (d < 0) d += two_pi;
    if (signed_steps_ && d > pi_v<double>) d -= two_pi;
    dts.push_back(samples_[k].t - samples_[k - 1].t);
    dths.push_back(d);
  }
  std::vector<double> rates;
  for (std::size_t k = 0; k < dts.size(); ++k)
    if (dts[k] > 0) rates.push_back(dths[k] / dts[k]);
  const double med_dt = detail::median_of(dts), med_dth = detail::median_of(dths);
  const double med_omega = detail::median_of(rates);  // rad/s
  r.packet_rate_hz = med_dt > 0 ? 1.0 / med_dt : 0.0;
  r.azimuth_step_rad = med_dth;

  // Unwrap. A long silence may hide whole turns: the median rate says how many (ω·Δt − Δθ)/2π.
  std::vector<double> U(n, 0.0);
  std::vector<char> in_gap(dts.size(), 0);
  for (std::size_t k = 1; k < n; ++k) {
    double d = dths[k - 1];
    const double dt = dts[k - 1];
    const bool long_dt = !signed_steps_ && med_dt > 0 && dt > params_.gap_factor * med_dt;
    const bool long_dth = !signed_steps_ && med_dth > 0 && d > params_.gap_factor * med_dth;
    if (long_dt && med_omega > 0) {
      const double turns = std::round((med_omega * dt - d) / two_pi);
      if (turns > 0) d += turns * two_pi;
    }
    if (long_dt || long_dth) {
      in_gap[k - 1] = 1;
      LidarGap g;
      g.packet = samples_[k].index;
      g.dt_s = dt;
      g.azimuth_step_rad = d;
      const double by_t = med_dt > 0 ? std::round(dt / med_dt) : 0.0;
      const double by_a = med_dth > 0 ? std::round(d / med_dth) : 0.0;
      const double m = std::max(by_t, by_a) - 1.0;
      g.missing = m >= 1.0 ? std::size_t(m) : 1;
      r.missing_packets += g.missing;
      gaps_.push_back(g);
    }
    U[k] = U[k - 1] + d;
  }

  const bool enough = n >= 3 && samples_.back().t - samples_.front().t > 0;
  if (enough) {
    r.duration_s = samples_.back().t - samples_.front().t;
    r.measured_hz = U[n - 1] / (two_pi * r.duration_s);
  }

  // Absolute unwrapped azimuth A(t), linear between samples.
  auto absolute = [&](std::size_t k) { return samples_[0].az + U[k]; };
  auto absolute_at = [&](double t) {
    const auto it = std::lower_bound(samples_.begin(), samples_.end(), t,
                                     [](const Sample& s, double v) { return s.t < v; });
    std::size_t k = std::size_t(it - samples_.begin());
    if (k == 0) return absolute(0);
    if (k >= n) return absolute(n - 1);
    const double t0 = samples_[k - 1].t, t1 = samples_[k].t;
    const double w = t1 > t0 ? (t - t0) / (t1 - t0) : 0.0;
    return absolute(k - 1) + w * (absolute(k) - absolute(k - 1));
  };

  if (enough) {
    // Revolutions: times at which A crosses a multiple of 2π (azimuth 0).
    std::vector<double> crossings;
    for (std::size_t k = 1; k < n; ++k) {
      const double a0 = absolute(k - 1), a1 = absolute(k);
      for (double m = std::floor(a0 / two_pi) + 1; m * two_pi <= a1; m += 1) {
        const double w = (m * two_pi - a0) / (a1 - a0);
        crossings.push_back(samples_[k - 1].t + w * (samples_[k].t - samples_[k - 1].t));
      }
    }
    for (std::size_t j = 1; j < crossings.size(); ++j)
      if (crossings[j] > crossings[j - 1]) revolution_hz_.push_back(1.0 / (crossings[j] - crossings[j - 1]));

    // Histogram of the step-to-step rate (scans per second), gaps excluded.
    const double w = params_.histogram_bin_hz;
    std::vector<std::pair<long long, std::size_t>> bins;
    for (std::size_t k = 0; k < dts.size(); ++k) {
      if (in_gap[k] || !(dts[k] > 0)) continue;
      const double hz = dths[k] / (two_pi * dts[k]);
      const long long b = std::llround(hz / w);
      auto it = std::find_if(bins.begin(), bins.end(), [b](const auto& p) { return p.first == b; });
      if (it == bins.end()) bins.push_back({b, 1});
      else ++it->second;
    }
    std::sort(bins.begin(), bins.end());
    for (const auto& b : bins) rate_histogram_.push_back({double(b.first) * w, b.second});

    // Driver scans.
    bool any_index = false;
    for (const Sample& s : samples_) any_index = any_index || s.scan >= 0;
    r.scans_from_index = any_index;
    if (any_index) {
      // Each packet stands for one step of azimuth (its own firings), so a scan of m packets
      // sweeps from its first packet's first firing to the last one's last: ΔU + one median step.
      for (std::size_t a = 0; a < n;) {
        std::size_t b = a;
        while (b + 1 < n && samples_[b + 1].scan == samples_[a].scan) ++b;
        LidarScanSweep s;
        s.scan_id = samples_[a].scan;
        s.first_packet = samples_[a].index;
        s.packets = b - a + 1;
        s.start_s = samples_[a].t;
        s.duration_s = samples_[b].t - samples_[a].t + med_dt;
        s.sweep_rad = U[b] - U[a] + med_dth;
        s.wraps = int(std::floor((absolute(b) + med_dth) / two_pi) - std::floor(absolute(a) / two_pi));
        scans_.push_back(s);
        a = b + 1;
      }
    } else {
      const double T = 1.0 / params_.expected_hz;
      std::size_t k = 0;
      for (int j = 0; samples_.front().t + (j + 1) * T <= samples_.back().t + 1e-9; ++j) {
        const double t0 = samples_.front().t + j * T, t1 = t0 + T;
        LidarScanSweep s;
        s.scan_id = j;
        while (k < n && samples_[k].t < t0) ++k;
        s.first_packet = k < n ? samples_[k].index : 0;
        std::size_t m = 0;
        for (std::size_t q = k; q < n && samples_[q].t < t1; ++q) ++m;
        s.packets = m;
        s.start_s = t0 - samples_.front().t;
        s.duration_s = T;
        const double a0 = absolute_at(t0), a1 = absolute_at(t1);
        s.sweep_rad = a1 - a0;
        s.wraps = int(std::floor(a1 / two_pi) - std::floor(a0 / two_pi));
        scans_.push_back(s);
      }
    }
  }

  // Status: the most severe problem.
  std::string& why = message_;
  auto problem = [&](LidarCheckStatus v, const std::string& text) {
    problems_.push_back(v);
    if (!why.empty()) why += "; ";
    why += text;
  };
  if (!enough || scans_.empty()) {
    problem(LidarCheckStatus::insufficient_data,
            n < 3 ? fmt("only %.0f usable packets (need at least 3 and one driver scan of data)", double(n))
                  : fmt("%.3f s of data is less than one driver scan (%.3f s at %.4g Hz)", r.duration_s,
                        1.0 / params_.expected_hz, params_.expected_hz));
  }
  if (malformed_ > 0)
    problem(LidarCheckStatus::malformed_packets,
            fmt("%.0f malformed packets (first: packet %.0f, ", double(malformed_), double(first_malformed_)) +
                to_string(first_malformed_status_) + fmt(" at byte %.0f)", double(first_malformed_byte_)));
  if (enough && !scans_.empty()) {
    std::size_t bad = 0;
    double worst = two_pi, worst_err = 0.0;
    for (const auto& s : scans_) {
      const double e = std::abs(s.sweep_rad - two_pi);
      if (e > params_.sweep_tolerance * two_pi) ++bad;
      if (e > worst_err) worst_err = e, worst = s.sweep_rad;
    }
    if (bad > 0) {
      const double turns = worst / two_pi;
      std::string text = fmt("%.0f of %.0f driver scans sweep %.2f turns (%.2f pi) instead of 1 (2 pi)", double(bad),
                             double(scans_.size()), turns, 2 * turns);
      if (std::abs(turns - 2.0) <= 2 * params_.sweep_tolerance)
        text += ": the firmware spins at twice the rate the driver assumes (paper 004 sec. 3.1.1: driver at "
                "10 Hz, firmware at 20 Hz) - set the same rate in both";
      else if (std::abs(turns - 0.5) <= params_.sweep_tolerance)
        text += ": the driver assumes twice the firmware's rate - set the same rate in both";
      else
        text += ": driver and firmware disagree on the rotation rate";
      problem(LidarCheckStatus::sweep_mismatch, text);
    }
    const double rel = std::abs(r.measured_hz - params_.expected_hz) / params_.expected_hz;
    if (rel > params_.rate_tolerance)
      problem(LidarCheckStatus::rate_mismatch,
              fmt("measured rotation %.3f Hz (%.0f rpm) differs from the expected %.4g Hz by %.1f %%", r.measured_hz,
                  r.measured_hz * 60.0, params_.expected_hz, 100.0 * rel));
  }
  if (!gaps_.empty())
    problem(LidarCheckStatus::packet_loss,
            fmt("%.0f gaps, about %.0f packets missing (first before packet %.0f: %.3f ms", double(gaps_.size()),
                double(r.missing_packets), double(gaps_[0].packet), gaps_[0].dt_s * 1e3) +
                fmt(", %.2f deg)", gaps_[0].azimuth_step_rad * 180.0 / pi_v<double>));
  if (duplicates_ > 0)
    problem(LidarCheckStatus::duplicate_packets,
            fmt("%.0f duplicated packets (first: packet %.0f)", double(duplicates_), double(first_duplicate_)));
  if (out_of_order_ > 0)
    problem(LidarCheckStatus::out_of_order,
            fmt("%.0f packets with a timestamp before their predecessor's", double(out_of_order_)));

  r.problem_count = problems_.size();
  if (problems_.empty()) {
    r.status = LidarCheckStatus::ok;
    why = fmt("rotation %.3f Hz matches the expected %.4g Hz; %.0f driver scans sweep one turn each", r.measured_hz,
              params_.expected_hz, double(scans_.size())) +
          fmt("; no gaps, duplicates or malformed packets in %.0f packets", double(r.packets));
  } else {
    r.status = *std::min_element(problems_.begin(), problems_.end(), [](LidarCheckStatus a, LidarCheckStatus b) {
      return int(a) < int(b);
    });
  }
  r.reason = lidar_check_reason(r.status);
  return r;
}

inline LidarCheckResult LidarCheck::evaluate_cloud(const PointView& cloud) {
  reset();
  signed_steps_ = true;
  if (!cloud.has_time()) {
    LidarCheckResult r = evaluate();
    if (!invalid_) message_ = "the cloud has no per-point time field";
    return r;
  }
  std::vector<std::pair<double, double>> tp;  // (time, azimuth)
  tp.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud.is_finite(i)) continue;
    const double t = cloud.time_at(i);
    const auto p = cloud.point<double>(i);
    if (!std::isfinite(t) || (p.x() == 0.0 && p.y() == 0.0)) continue;
    tp.push_back({t, std::atan2(-p.y(), p.x())});
  }
  std::stable_sort(tp.begin(), tp.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& s : tp) add_sample(s.first, s.second, 0);
  return evaluate();
}

}  // namespace lidarloc
