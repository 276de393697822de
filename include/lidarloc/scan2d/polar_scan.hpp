#pragma once
/// @file
/// PolarScan — the points of a planar scan kept in angular bins, in counter-clockwise order, with
/// the "jump tables" of Censi's correspondence search (Censi 2008, §V; csm's up_bigger /
/// up_smaller / down_bigger / down_smaller).
///
/// Bin k covers the bearing angle_min + k·angle_increment (angle_increment > 0; clockwise scans
/// are reversed on assignment). A bin holds at most one point at its exact Cartesian position, so
/// the bearings are non-decreasing with k — the property the search relies on. Two sources:
///  - `assign(LaserScan)`: one bin per beam (exact beam geometry);
///  - `begin_render` / `render` / `end_render`: points from other frames (a local map of several
///    keyframes) drawn into the bins, keeping the nearest point per bin (a z-buffer), so surfaces
///    hidden from this origin drop out.
/// A scan covering the full circle is marked `circular()`: the search then wraps around.
///
/// Heap: grows its vectors to the largest bin count seen; same-size reuse allocates nothing.
/// Not thread-safe for writes; const access is safe.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/laser_scan.hpp"

namespace lidarloc {

template <typename Scalar>
class PolarScan {
 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;

  /// One bin per beam of `scan` (reversed when angle_increment < 0). Invalid ranges → empty bins.
  Status assign(const LaserScan& scan) {
    Status st = scan.validate();
    if (!st.ok()) return st;
    const std::size_t n = scan.size();
    const bool reversed = scan.angle_increment < 0.f;
    const double inc = std::abs(double(scan.angle_increment));
    const double a0 = reversed ? double(scan.angle_min) + double(scan.angle_increment) * double(n ? n - 1 : 0)
                               : double(scan.angle_min);
    resize_(n, Scalar(a0), Scalar(inc));
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t src = reversed ? n - 1 - k : k;
      const float r = scan.ranges[src];
      if (!scan.is_valid_range(r)) continue;
      const double a = a0 + double(k) * inc;
      set_bin_(k, Scalar(r), Scalar(a), Vec2(Scalar(r * std::cos(a)), Scalar(r * std::sin(a))));
    }
    finish_();
    return {};
  }

  /// Starts an empty scan of `bins` bins at angle_min + k·increment (increment > 0, radians).
  void begin_render(std::size_t bins, Scalar angle_min, Scalar increment, Scalar range_min,
                    Scalar range_max) {
    LIDARLOC_ASSERT(increment > Scalar(0), "PolarScan::begin_render: increment must be > 0");
    resize_(bins, angle_min, increment);
    render_range_min_ = range_min;
    render_range_max_ = range_max;
  }

  /// Draws points given in frame f (T_this_f maps them into this scan's frame). A point replaces a
  /// bin's earlier point only when it is nearer by more than `replace_margin` (0: the nearest
  /// wins; > 0: what was drawn first wins unless it is occluded — draw the oldest data first to keep
  /// a map stable). Points outside the angular span or the range limits are ignored.
  void render(const Vec2* points, std::size_t count, const Pose2<Scalar>& T_this_f, Scalar replace_margin = 0) {
    for (std::size_t i = 0; i < count; ++i) {
      const Vec2 p = T_this_f * points[i];
      const Scalar r = p.norm();
      if (!(r >= render_range_min_ && r <= render_range_max_) || r <= Scalar(0)) continue;
      const Scalar a = std::atan2(p.y(), p.x());
      const long k = bin_of(a);
      if (k < 0) continue;
      const auto ku = std::size_t(k);
      if (!valid_[ku] || r < range_[ku] - replace_margin) set_bin_(ku, r, a, p);
    }
  }

  /// Finishes a render: computes the jump tables.
  void end_render() { finish_(); }

  std::size_t size() const { return valid_.size(); }
  std::size_t valid_count() const { return valid_count_; }
  Scalar angle_min() const { return angle_min_; }
  Scalar angle_increment() const { return increment_; }
  /// True when the bins cover the whole circle (the search wraps around).
  bool circular() const { return circular_; }

  bool valid(std::size_t k) const { return valid_[k] != 0; }
  Scalar range(std::size_t k) const { return range_[k]; }
  /// Exact bearing of the point in bin k (only meaningful for valid bins).
  Scalar bearing(std::size_t k) const { return bearing_[k]; }
  const Vec2& point(std::size_t k) const { return point_[k]; }
  /// Unit vector of the exact bearing of bin k's point (nominal bearing for empty bins): lets the
  /// search bound ρ·sin Δθ be a cross product instead of a sine.
  const Vec2& direction(std::size_t k) const { return dir_[k]; }
  const std::vector<Vec2>& points() const { return point_; }

  /// Bin whose nominal bearing is nearest to `a` (radians, any wrap), or −1 outside a
  /// non-circular span (beyond half a bin from the ends).
  long bin_of(Scalar a) const {
    const std::size_t n = size();
    if (n == 0) return -1;
    Scalar rel = a - angle_min_;
    if (circular_) {
      rel = rel - Scalar(2) * pi_v<Scalar> * std::floor(rel / (Scalar(2) * pi_v<Scalar>));
      long k = long(std::lround(rel / increment_));
      k %= long(n);
      return k < 0 ? k + long(n) : k;
    }
    // Non-circular: bring `a` to the branch nearest the span's centre.
    const Scalar centre = increment_ * Scalar(n - 1) / Scalar(2);
    rel = centre + wrap_angle<Scalar>(rel - centre);
    const Scalar kf = rel / increment_;
    if (kf < Scalar(-0.5) || kf > Scalar(n) - Scalar(0.5)) return -1;
    const long k = long(std::lround(kf));
    return k < 0 ? 0 : (k >= long(n) ? long(n) - 1 : k);
  }

  /// Nominal bearing of bin k unwrapped into a continuous sequence (for circular scans, virtual
  /// bins below 0 or ≥ size() are the neighbouring turns).
  Scalar nominal_bearing(long k) const { return angle_min_ + Scalar(k) * increment_; }

  // Jump tables (Censi 2008 §V): from bin k, how many bins to move to reach the next valid bin
  // whose range is bigger / smaller than range(k). Positive for "up", negative for "down".
  int up_bigger(std::size_t k) const { return up_bigger_[k]; }
  int up_smaller(std::size_t k) const { return up_smaller_[k]; }
  int down_bigger(std::size_t k) const { return down_bigger_[k]; }
  int down_smaller(std::size_t k) const { return down_smaller_[k]; }

  /// Next valid bin above / below k (wrapping when circular), or −1. Table look-ups (built with
  /// the jump tables): PLICP asks for both neighbours of every correspondence's j1.
  long next_valid_up(std::size_t k) const { return next_up_[k]; }
  long next_valid_down(std::size_t k) const { return next_down_[k]; }

  /// Range bounds for exact skips in the correspondence search: any point at range ρ is at least
  /// max(lo − ρ, ρ − hi) from every valid point of the bins counted (triangle inequality).
  /// Bins are grouped in blocks of `range_block` (8); a block's bounds are the smallest and
  /// largest valid range in it, (+∞, −∞) when it has none.
  static constexpr std::size_t range_block = 8;
  Scalar block_range_min(std::size_t k) const { return blk_min_[k / range_block]; }
  Scalar block_range_max(std::size_t k) const { return blk_max_[k / range_block]; }
  /// The same over all blocks meeting bins [a, b] (a ≤ b < size(); a superset of [a, b], so
  /// conservative), in O(1) from a sparse table built with the jump tables.
  void range_bounds(std::size_t a, std::size_t b, Scalar& lo, Scalar& hi) const {
    const std::size_t b0 = a / range_block, b1 = b / range_block;
    const std::size_t l = std::size_t(log2_[b1 - b0 + 1]);
    const std::size_t nb = blocks_;
    const std::size_t i0 = l * nb + b0, i1 = l * nb + b1 + 1 - (std::size_t(1) << l);
    lo = std::min(blk_min_[i0], blk_min_[i1]);
    hi = std::max(blk_max_[i0], blk_max_[i1]);
  }

 private:
  void resize_(std::size_t n, Scalar angle_min, Scalar increment) {
    angle_min_ = angle_min;
    increment_ = increment;
    circular_ = n > 2 && Scalar(n) * increment >= Scalar(2) * pi_v<Scalar> - Scalar(0.5) * increment;
    valid_.assign(n, 0);
    range_.assign(n, Scalar(0));
    bearing_.resize(n);
    dir_.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      bearing_[k] = angle_min + Scalar(k) * increment;
      dir_[k] = Vec2(std::cos(bearing_[k]), std::sin(bearing_[k]));
    }
    point_.assign(n, Vec2::Zero());
    up_bigger_.resize(n);
    up_smaller_.resize(n);
    down_bigger_.resize(n);
    down_smaller_.resize(n);
    next_up_.resize(n);
    next_down_.resize(n);
    valid_count_ = 0;
  }

  void set_bin_(std::size_t k, Scalar r, Scalar a, const Vec2& p) {
    valid_[k] = 1;
    range_[k] = r;
    // Keep the bearing within the bin's own turn so the sequence stays monotone.
    const Scalar nominal = angle_min_ + Scalar(k) * increment_;
    bearing_[k] = nominal + wrap_angle<Scalar>(a - nominal);
    point_[k] = p;
    dir_[k] = p / r;
  }

  // next_up_ / next_down_: the nearest valid bin strictly above / below k, wrapping around a
  // circular scan (never k itself: a lone valid bin has no neighbour), −1 when there is none.
  void next_valid_tables_() {
    const long n = long(size());
    long first = -1, last = -1;  // lowest and highest valid bins
    for (long k = 0; k < n; ++k)
      if (valid_[std::size_t(k)]) {
        if (first < 0) first = k;
        last = k;
      }
    long above = -1;
    for (long k = n - 1; k >= 0; --k) {
      long j = above;
      if (j < 0 && circular_ && first >= 0 && first != k) j = first;  // wrap to the lowest valid bin
      next_up_[std::size_t(k)] = int(j);
      if (valid_[std::size_t(k)]) above = k;
    }
    long below = -1;
    for (long k = 0; k < n; ++k) {
      long j = below;
      if (j < 0 && circular_ && last >= 0 && last != k) j = last;
      next_down_[std::size_t(k)] = int(j);
      if (valid_[std::size_t(k)]) below = k;
    }
  }

  // Jump tables by a monotonic stack, O(n) (a plain walk per bin is O(n²) on flat runs).
  // For dir = +1 and `bigger`: table[k] = (first j > k that is invalid or has range > range(k)) − k;
  // invalid bins act as barriers (range ±∞). Circular scans walk at most one turn.
  void jump_table_(int dir, bool bigger, std::vector<int>& table) {
    const long n = long(size());
    const long total = circular_ ? 2 * n : n;
    const Scalar inf = std::numeric_limits<Scalar>::infinity();
    auto eff = [&](long v) {
      const std::size_t j = std::size_t(((v % n) + n) % n);
      return valid_[j] ? range_[j] : (bigger ? inf : -inf);
    };
    auto breaks = [&](Scalar candidate, Scalar r) { return bigger ? candidate > r : candidate < r; };
    stack_.clear();
    // Walk against `dir` so the stack holds the bins that lie ahead in direction `dir`.
    for (long s = 0; s < total; ++s) {
      const long v = dir > 0 ? total - 1 - s : s - (circular_ ? n : 0);
      const Scalar r = eff(v);
      while (!stack_.empty() && !breaks(eff(stack_.back()), r)) stack_.pop_back();
      const bool home = circular_ ? (v >= 0 && v < n) : true;
      if (home) {
        long jump = stack_.empty() ? (dir > 0 ? (circular_ ? n : n - v) : (circular_ ? n : v + 1))
                                   : std::abs(stack_.back() - v);
        if (jump > n) jump = n;
        table[std::size_t(v)] = int(dir * jump);
      }
      stack_.push_back(v);
    }
  }

  void finish_() {
    const std::size_t n = size();
    valid_count_ = 0;
    for (std::size_t k = 0; k < n; ++k) valid_count_ += valid_[k] ? 1u : 0u;
    if (n == 0) return;
    next_valid_tables_();
    jump_table_(+1, true, up_bigger_);
    jump_table_(+1, false, up_smaller_);
    jump_table_(-1, true, down_bigger_);
    jump_table_(-1, false, down_smaller_);
    range_blocks_();
  }

  // Per-block range bounds and their sparse table: level l, block b covers blocks [b, b + 2^l).
  void range_blocks_() {
    const std::size_t n = size();
    const std::size_t nb = (n + range_block - 1) / range_block;
    std::size_t levels = 1;
    while ((std::size_t(1) << levels) <= nb) ++levels;
    blocks_ = nb;
    const Scalar inf = std::numeric_limits<Scalar>::infinity();
    blk_min_.assign(levels * nb, inf);
    blk_max_.assign(levels * nb, -inf);
    for (std::size_t k = 0; k < n; ++k) {
      if (!valid_[k]) continue;
      const std::size_t b = k / range_block;
      blk_min_[b] = std::min(blk_min_[b], range_[k]);
      blk_max_[b] = std::max(blk_max_[b], range_[k]);
    }
    for (std::size_t l = 1; l < levels; ++l) {
      const std::size_t half = std::size_t(1) << (l - 1);
      for (std::size_t b = 0; b + (std::size_t(1) << l) <= nb; ++b) {
        blk_min_[l * nb + b] = std::min(blk_min_[(l - 1) * nb + b], blk_min_[(l - 1) * nb + b + half]);
        blk_max_[l * nb + b] = std::max(blk_max_[(l - 1) * nb + b], blk_max_[(l - 1) * nb + b + half]);
      }
    }
    log2_.resize(nb + 1);
    log2_[0] = 0;
    for (std::size_t m = 1; m <= nb; ++m) log2_[m] = m == 1 ? 0 : log2_[m / 2] + 1;
  }

  Scalar angle_min_ = 0, increment_ = 1;
  Scalar render_range_min_ = 0, render_range_max_ = 0;
  bool circular_ = false;
  std::size_t valid_count_ = 0;
  std::vector<std::uint8_t> valid_;
  std::vector<Scalar> range_, bearing_;
  std::vector<Vec2> point_, dir_;
  std::vector<int> up_bigger_, up_smaller_, down_bigger_, down_smaller_;
  std::vector<int> next_up_, next_down_;
  std::vector<Scalar> blk_min_, blk_max_;  // range_blocks_: [level · blocks_ + block]
  std::vector<std::uint8_t> log2_;         // ⌊log2 m⌋ for m ≤ blocks_
  std::size_t blocks_ = 0;
  std::vector<long> stack_;
};

}  // namespace lidarloc
