#pragma once
/// @file
/// DynamicFilter — multi-frame range differencing for moving obstacles (paper 001 §2.1.3): with
/// the current scan R_c and M history scans R_hm of the same (stationary) sensor,
///   Δr_im = |r_ci − r_hmi|                                                 (eq. (6))
/// and beam i is potentially dynamic when, for some m, Σ_{j ∈ N_i} I(Δr_jm > T) ≥ 1 over its
/// neighbourhood N_i = {i − n, …, i + n} (the indicator rule, which also catches the edges of a
/// moving person whose own range barely changed).
///
/// The paper's exception for a beam that newly sees the static background once an obstacle has
/// moved away ("sudden increase followed by stabilization"): a flagged beam is kept as static when
/// its own range only ever increased (r_ci − r_hmi > T for some m, and never r_hmi − r_ci > T —
/// an obstacle can only shorten a beam) and the increase has stabilised: the newest
/// `stable_frames` history ranges (at most M − 1) agree with the current one within T. A person walking away
/// radially keeps increasing and stays dynamic. (The paper's additional scan-angle analysis is not
/// specified enough to reproduce; it is not implemented.)
///
/// "No return" beams (NaN, ±∞, outside [range_min, range_max]) count as range `range_max` — a
/// person stepping into an empty beam is a decrease from "far". Scans must share the beam
/// geometry; otherwise nothing is flagged and the result says why.
/// Heap: the result's per-beam vector and an M × beams scratch buffer grow once, then are reused.
/// Thread safety: one filter per thread.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/core/laser_scan.hpp"

namespace lidarloc {

struct DynamicFilterParams {
  double threshold_m = 0.3;         ///< T of the indicator I(Δr > T)
  int neighborhood = 1;             ///< n: N_i = {i−n … i+n}
  bool revealed_background_exception = true;
  std::size_t stable_frames = 1;    ///< newest history frames that must agree for the exception
  std::size_t max_history = 8;      ///< M: at most this many (newest) history scans are used

  Status validate() const {
    if (!(threshold_m > 0)) return {ErrorCode::invalid_argument, "DynamicFilterParams.threshold_m must be > 0"};
    if (neighborhood < 0) return {ErrorCode::invalid_argument, "DynamicFilterParams.neighborhood must be >= 0"};
    if (max_history < 1) return {ErrorCode::invalid_argument, "DynamicFilterParams.max_history must be >= 1"};
    return {};
  }
};

enum class DynamicFilterStatus { ok, no_history, geometry_mismatch, invalid_params };

inline const char* to_string(DynamicFilterStatus s) {
  switch (s) {
    case DynamicFilterStatus::ok: return "ok";
    case DynamicFilterStatus::no_history: return "no_history";
    case DynamicFilterStatus::geometry_mismatch: return "geometry_mismatch";
    case DynamicFilterStatus::invalid_params: return "invalid_params";
  }
  return "unknown";
}

struct DynamicFilterResult {
  DynamicFilterStatus status = DynamicFilterStatus::no_history;
  const char* reason = "";
  std::vector<std::uint8_t> dynamic;  ///< per beam of the current scan: 1 = dynamic (drop it)
  std::size_t dynamic_count = 0;      ///< valid beams flagged dynamic
  std::size_t revealed_count = 0;     ///< flagged by the indicator rule but kept (exception)
  std::size_t history_used = 0;       ///< M
};

class DynamicFilter {
 public:
  explicit DynamicFilter(const DynamicFilterParams& params = {}) : params_(params) {}
  const DynamicFilterParams& params() const { return params_; }

  /// Flags the dynamic beams of `current` against `history` (oldest first; the newest
  /// params.max_history are used). Without history nothing is flagged (status no_history).
  void filter(const LaserScan& current, Span<const LaserScan> history, DynamicFilterResult& out) {
    const std::size_t n = current.size();
    out.dynamic.assign(n, 0);
    out.dynamic_count = out.revealed_count = out.history_used = 0;
    if (!params_.validate().ok()) {
      out.status = DynamicFilterStatus::invalid_params;
      out.reason = "invalid DynamicFilterParams (call validate())";
      return;
    }
    if (history.empty() || n == 0) {
      out.status = DynamicFilterStatus::no_history;
      out.reason = "no history scan to compare with";
      return;
    }
    const std::size_t M = std::min(history.size(), params_.max_history);
    const std::size_t first = history.size() - M;
    for (std::size_t m = first; m < history.size(); ++m) {
      const LaserScan& h = history[m];
      if (h.size() != n || std::abs(h.angle_min - current.angle_min) > 1e-4f ||
          std::abs(h.angle_increment - current.angle_increment) > 1e-6f) {
        out.status = DynamicFilterStatus::geometry_mismatch;
        out.reason = "history scans must have the current scan's beam count, angle_min and angle_increment";
        return;
      }
    }
    out.history_used = M;
    const float T = float(params_.threshold_m);
    const int nb = params_.neighborhood;
    // changed[m][i] = I(Δr_im > T) (eq. (6)), built once per history frame.
    changed_.assign(M * n, 0);
    for (std::size_t m = 0; m < M; ++m) {
      const LaserScan& h = history[first + m];
      for (std::size_t i = 0; i < n; ++i)
        changed_[m * n + i] = std::abs(range_of(current, i) - range_of(h, i)) > T ? 1 : 0;
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (!current.is_valid(i)) continue;  // no end point to drop
      bool flagged = false;
      for (std::size_t m = 0; m < M && !flagged; ++m) {
        const std::size_t lo = i >= std::size_t(nb) ? i - std::size_t(nb) : 0;
        const std::size_t hi = std::min(n - 1, i + std::size_t(nb));
        for (std::size_t j = lo; j <= hi; ++j)
          if (changed_[m * n + j]) {
            flagged = true;
            break;
          }
      }
      if (!flagged) continue;
      if (params_.revealed_background_exception && revealed_background(current, history, first, M, i)) {
        ++out.revealed_count;
        continue;
      }
      out.dynamic[i] = 1;
      ++out.dynamic_count;
    }
    out.status = DynamicFilterStatus::ok;
    out.reason = "";
  }

 private:
  static float range_of(const LaserScan& s, std::size_t i) {
    const float r = s.ranges[i];
    return s.is_valid_range(r) ? r : s.range_max;
  }

  bool revealed_background(const LaserScan& cur, Span<const LaserScan> history, std::size_t first, std::size_t M,
                           std::size_t i) const {
    const float T = float(params_.threshold_m);
    const float rc = range_of(cur, i);
    bool increased = false;
    for (std::size_t m = 0; m < M; ++m) {
      const float rh = range_of(history[first + m], i);
      if (rh - rc > T) return false;  // shorter than before: something is in front now
      if (rc - rh > T) increased = true;
    }
    if (!increased) return false;
    // At least one older frame must remain to show the increase.
    const std::size_t stable = std::min(params_.stable_frames, M - 1);
    for (std::size_t m = M - stable; m < M; ++m)
      if (std::abs(range_of(history[first + m], i) - rc) > T) return false;
    return true;
  }

  DynamicFilterParams params_;
  std::vector<std::uint8_t> changed_;  // scratch, M × beams
};

}  // namespace lidarloc
