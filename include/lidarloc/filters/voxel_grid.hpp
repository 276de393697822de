#pragma once
/// @file
/// VoxelGrid — centroid-per-voxel downsampling (Reflective Fiducials, §III-A.2 "voxel grid
/// down-sample", leaf ≈ 0.1·min(h, w)): every occupied cube of edge `leaf_size_m` becomes one point
/// at the mean of its points' x, y, z (and intensity, when the view has it). Bounds the point count
/// at close range, where a stripe returns hundreds of points, while keeping far, sparse stripes
/// intact.
///
/// Voxels are the cubes [i·leaf, (i+1)·leaf) × … in the view's frame (aligned to its origin, so a
/// static scene voxelises the same way frame after frame). Correct for any extent and leaf: a
/// voxel's coordinates are kept as floor(p / leaf) in double, never packed into a fixed-width
/// integer (PCL's VoxelGrid silently returns its input when extent / leaf exceeds int32); only a
/// quotient beyond the double range (|p| / leaf > 1.8e308) is refused, with a clear status.
/// Non-finite points are skipped and counted.
///
/// `apply(view)` or `apply(view, subset)` → VoxelGridResult by value. The outputs stay valid until
/// the next apply(): the centroids (cloud()), the points per voxel (counts()) and, when
/// params.keep_source_indices, the view indices of each voxel's points in input order
/// (source_indices(v)). Voxels come in order of their first point in the input (scan order is
/// preserved), so the output is deterministic.
///
/// Precision: any view (float or double coordinates); sums and means in double; the centroids
/// stored as float (a LiDAR's own precision). A centroid beyond the float range is refused with
/// coordinate_overflow, like a quotient beyond the double range.
///
/// Method: hash-based (one table probe per point, O(n)); the sort-based alternative and its
/// figures are in docs/algorithms/filters.md.
/// Heap: the object owns every buffer; after a frame of n points, frames of ≤ n points allocate
/// nothing. Thread safety: one object per thread; const accessors are safe.
/// Reference (Reflective Fiducials): "Reflective Fiducials for Localization With 3D Light Detection
///   and Ranging Scanners".

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/filters/detail/select.hpp"
#include "lidarloc/filters/detail/voxel_hash.hpp"

namespace lidarloc {

struct VoxelGridParams {
  /// m, edge of the cubic voxel; > 0 and finite. The beacon pipeline uses 0.1·min(h, w)
  /// (≈ 0.017 m for the 6 m VLP-16 design).
  double leaf_size_m = 0.05;
  /// Voxels with fewer points are dropped (counted in the result). ≥ 1.
  std::uint32_t min_points_per_voxel = 1;
  /// Also record, per voxel, the view indices of its points (source_indices()).
  bool keep_source_indices = false;

  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    if (!std::isfinite(leaf_size_m) || !(leaf_size_m > 0.0))
      return "VoxelGridParams.leaf_size_m must be finite and > 0";
    if (!std::isfinite(1.0 / leaf_size_m))
      return "VoxelGridParams.leaf_size_m must be large enough that 1 / leaf is finite";
    if (min_points_per_voxel < 1) return "VoxelGridParams.min_points_per_voxel must be >= 1";
    return nullptr;
  }
};

#define LIDARLOC_VOXEL_GRID_STATUS(X)                                                         \
  X(ok)                                                                                       \
  X(invalid_params)      /* a parameter is out of range (the reason names the field) */      \
  X(index_out_of_range)  /* the index subset names a point the view does not have */         \
  X(coordinate_overflow) /* |p| / leaf exceeds the double range, or a centroid the float one */
LIDARLOC_ENUM(VoxelGridStatus, std::uint8_t, LIDARLOC_VOXEL_GRID_STATUS)

struct VoxelGridResult {
  VoxelGridStatus status = VoxelGridStatus::ok;
  const char* reason = "";               ///< static text; "" when ok
  std::size_t input_count = 0;           ///< points examined (view or subset size)
  std::size_t non_finite_count = 0;      ///< skipped: x, y or z NaN/inf
  std::size_t voxel_count = 0;           ///< voxels in the output
  std::size_t dropped_voxel_count = 0;   ///< voxels below min_points_per_voxel
  std::size_t dropped_point_count = 0;   ///< points in those voxels

  bool ok() const { return status == VoxelGridStatus::ok; }
};

namespace detail {
/// floor() without a library call (why: docs/algorithms/filters.md).
/// Doubles of magnitude ≥ 2^52 are already integers; NaN/inf pass through.
inline double fast_floor(double q) {
  if (!(std::abs(q) < 4503599627370496.0)) return q;
  const double t = static_cast<double>(static_cast<std::int64_t>(q));
  return t > q ? t - 1.0 : t;
}
}  // namespace detail

class VoxelGrid {
 public:
  explicit VoxelGrid(const VoxelGridParams& params = {}) { set_params(params); }

  const VoxelGridParams& params() const { return params_; }
  /// Replaces and re-validates the parameters.
  void set_params(const VoxelGridParams& params) {
    params_ = params;
    invalid_ = params_.invalid_reason();
  }

  /// Downsamples every point of `v`.
  VoxelGridResult apply(const PointView& v) { return run(v, detail::AllIndices{v.size()}); }

  /// Downsamples the points `subset` of `v` (view indices); an empty subset gives no voxels.
  VoxelGridResult apply(const PointView& v, IndexSpan subset) {
    if (!detail::subset_in_range(subset, v.size())) {
      clear_output(v);
      VoxelGridResult r;
      r.status = VoxelGridStatus::index_out_of_range;
      r.reason = "voxel grid: the index subset names a point outside the view";
      r.input_count = subset.size();
      return r;
    }
    return run(v, detail::SubsetIndices{subset.data(), subset.size()});
  }

  /// Centroids of the last apply() (has_intensity when the input view had intensity).
  const PointCloud<float>& cloud() const { return cloud_; }
  std::size_t size() const { return cloud_.size(); }
  /// Points per output voxel.
  Span<const std::uint32_t> counts() const { return {counts_.data(), counts_.size()}; }
  /// View indices of voxel `v`'s points, in input order (needs params.keep_source_indices).
  IndexSpan source_indices(std::size_t v) const {
    LIDARLOC_ASSERT(params_.keep_source_indices, "source_indices() needs VoxelGridParams.keep_source_indices");
    LIDARLOC_ASSERT(v + 1 < source_offsets_.size(), "voxel index out of range");
    return {source_indices_.data() + source_offsets_[v], source_offsets_[v + 1] - source_offsets_[v]};
  }
  /// All source indices, voxel after voxel, and the offsets (size() + 1 of them) delimiting them.
  IndexSpan all_source_indices() const { return {source_indices_.data(), source_indices_.size()}; }
  Span<const std::uint32_t> source_offsets() const { return {source_offsets_.data(), source_offsets_.size()}; }

 private:
  static constexpr std::uint32_t kNone = 0xffffffffu;
  static constexpr double kFloatMax = double(std::numeric_limits<float>::max());

  struct Cell {
    double sx = 0, sy = 0, sz = 0, si = 0;
    std::uint32_t count = 0;
  };

  /// Intensity reader for views without intensity.
  struct NoIntensity {
    double operator[](std::size_t) const { return 0.0; }
  };

  void clear_output(const PointView& v) {
    cloud_.clear();
    cloud_.has_intensity = v.has_intensity();
    cloud_.has_ring = false;
    cloud_.has_time = false;
    counts_.clear();
    source_indices_.clear();
    source_offsets_.assign(1, 0u);
  }

  /// Calls fn(xyz accessor, intensity accessor): one dispatch per frame on the stored types.
  template <typename Fn>
  static void visit_xyzi(const PointView& v, Fn&& fn) {
    visit_xyz(v, [&](const auto& acc) {
      if (v.has_intensity()) visit_field(v.intensity, [&](const auto& f) { fn(acc, f); });
      else fn(acc, NoIntensity{});
    });
  }

  enum class Pass { done, needs_general, overflow };

  /// Makes room for `n` points and up to `n` cells. The buffers only grow (value-initialised
  /// once, when a frame is larger than any before), so the hot loops write through raw pointers
  /// that stay valid for the whole frame.
  void prepare_buffers(std::size_t n) {
    if (cells_.size() < n) cells_.resize(n);
    if (point_cell_.size() < n) point_cell_.resize(n);
    num_cells_ = 0;
  }

  /// floor of |q| < 2^20 as an integer, branch-free (int conversion truncates toward zero).
  static LIDARLOC_ALWAYS_INLINE std::int64_t floor_i(double q) {
    const auto t = static_cast<std::int64_t>(q);
    return t - (static_cast<double>(t) > q ? 1 : 0);
  }

  /// Fast path: every |floor(p / leaf)| < 2^20 (a sensor-frame cloud at any practical leaf), one
  /// packed 64-bit key per point. Returns needs_general at the first finite point outside that
  /// range, so the general path redoes the frame (same grouping, same order).
  template <typename Ids>
  Pass accumulate_packed(const PointView& v, const Ids& ids, double inv_leaf, std::size_t& non_finite) {
    packed_table_.begin_frame(ids.size());
    Pass pass = Pass::done;
    visit_xyzi(v, [&](const auto& acc, const auto& in) { pass = packed_loop(acc, in, ids, inv_leaf, non_finite); });
    return pass;
  }

  // Accessors are taken by value so that their pointers and strides live in registers.
  template <typename Acc, typename In, typename Ids>
  Pass packed_loop(const Acc acc, const In in, const Ids ids, const double inv_leaf, std::size_t& non_finite) {
    using Table = detail::PackedVoxelKey;
    constexpr double kLimit = double(Table::kHalf);
    Cell* const cells = cells_.data();
    std::uint32_t* const point_cell = point_cell_.data();
    detail::PackedKeyTable& table = packed_table_;
    std::uint32_t num_cells = 0;
    std::size_t bad = 0;
    std::uint64_t last_key = ~std::uint64_t(0);  // no packed key has all 64 bits set
    std::uint32_t last_id = kNone;
    const std::size_t n = ids.size();
    Pass pass = Pass::done;
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t idx = ids[k];
      const auto p = acc.template operator[]<double>(idx);
      const double qx = p.x() * inv_leaf, qy = p.y() * inv_leaf, qz = p.z() * inv_leaf;
      // One test catches NaN/inf points and those outside the packed range.
      if ((int(std::abs(qx) < kLimit) & int(std::abs(qy) < kLimit) & int(std::abs(qz) < kLimit)) == 0) {
        if (detail::finite3(p.x(), p.y(), p.z())) {
          pass = Pass::needs_general;
          break;
        }
        point_cell[k] = kNone;
        ++bad;
        continue;
      }
      const std::uint64_t key = Table::pack(floor_i(qx), floor_i(qy), floor_i(qz));
      // Scan order puts consecutive returns of a ring in the same voxel more often than not at
      // close range: reuse the previous point's voxel without probing the table.
      if (key != last_key) {
        last_id = table.find_or_insert(key, num_cells);
        if (last_id == num_cells) cells[num_cells++] = Cell{};
        last_key = key;
      }
      Cell& c = cells[last_id];
      c.sx += p.x();
      c.sy += p.y();
      c.sz += p.z();
      c.si += static_cast<double>(in[idx]);
      ++c.count;
      point_cell[k] = last_id;
    }
    num_cells_ = num_cells;
    non_finite = bad;
    return pass;
  }

  /// General path: keys are the doubles floor(p / leaf) themselves (any finite extent). Rare,
  /// so written for clarity.
  template <typename Ids>
  Pass accumulate_general(const PointView& v, const Ids& ids, double inv_leaf, std::size_t& non_finite) {
    Pass pass = Pass::done;
    general_table_.begin_frame(ids.size());
    num_cells_ = 0;
    non_finite = 0;
    visit_xyzi(v, [&](const auto& acc, const auto& in) {
      for (std::size_t k = 0; k < ids.size(); ++k) {
        const std::uint32_t idx = ids[k];
        const auto p = acc.template operator[]<double>(idx);
        if (!detail::finite3(p.x(), p.y(), p.z())) {
          point_cell_[k] = kNone;
          ++non_finite;
          continue;
        }
        const double qx = detail::fast_floor(p.x() * inv_leaf);
        const double qy = detail::fast_floor(p.y() * inv_leaf);
        const double qz = detail::fast_floor(p.z() * inv_leaf);
        if (!detail::finite3(qx, qy, qz)) {
          pass = Pass::overflow;
          return;
        }
        const detail::VoxelKey key = detail::voxel_key(qx, qy, qz);
        const auto fresh = static_cast<std::uint32_t>(num_cells_);
        const std::uint32_t id = general_table_.find_or_insert(key, fresh);
        if (id == fresh) cells_[num_cells_++] = Cell{};
        Cell& c = cells_[id];
        c.sx += p.x();
        c.sy += p.y();
        c.sz += p.z();
        c.si += static_cast<double>(in[idx]);
        ++c.count;
        point_cell_[k] = id;
      }
    });
    return pass;
  }

  template <typename Ids>
  VoxelGridResult run(const PointView& v, const Ids& ids) {
    VoxelGridResult r;
    r.input_count = ids.size();
    clear_output(v);
    if (invalid_) {
      r.status = VoxelGridStatus::invalid_params;
      r.reason = invalid_;
      return r;
    }
    const std::size_t n = ids.size();
    if (n == 0) return r;

    prepare_buffers(n);
    const double inv_leaf = 1.0 / params_.leaf_size_m;
    std::size_t non_finite = 0;
    Pass pass = accumulate_packed(v, ids, inv_leaf, non_finite);
    if (pass == Pass::needs_general) pass = accumulate_general(v, ids, inv_leaf, non_finite);
    r.non_finite_count = non_finite;
    if (pass == Pass::overflow) {
      num_cells_ = 0;
      r.status = VoxelGridStatus::coordinate_overflow;
      r.reason = "voxel grid: |coordinate| / leaf_size_m exceeds the double range";
      return r;
    }

    // Output voxels in first-occurrence order; cells below the minimum are dropped.
    const std::uint32_t min_pts = params_.min_points_per_voxel;
    std::size_t m = 0;
    for (std::size_t c = 0; c < num_cells_; ++c) m += cells_[c].count >= min_pts ? 1u : 0u;
    cloud_.resize(m);
    counts_.resize(m);
    const bool remap = m != num_cells_;
    if (remap) out_of_cell_.resize(num_cells_);
    std::size_t o = 0;
    for (std::size_t c = 0; c < num_cells_; ++c) {
      const Cell& cell = cells_[c];
      if (cell.count < min_pts) {
        if (remap) out_of_cell_[c] = kNone;
        ++r.dropped_voxel_count;
        r.dropped_point_count += cell.count;
        continue;
      }
      if (remap) out_of_cell_[c] = static_cast<std::uint32_t>(o);
      const double inv_n = 1.0 / cell.count;
      const double cx = cell.sx * inv_n, cy = cell.sy * inv_n, cz = cell.sz * inv_n;
      if (!(std::abs(cx) <= kFloatMax && std::abs(cy) <= kFloatMax && std::abs(cz) <= kFloatMax)) {
        clear_output(v);
        num_cells_ = 0;
        r = VoxelGridResult{};
        r.input_count = ids.size();
        r.status = VoxelGridStatus::coordinate_overflow;
        r.reason = "voxel grid: a centroid exceeds the float range of the output cloud";
        return r;
      }
      cloud_.x[o] = static_cast<float>(cx);
      cloud_.y[o] = static_cast<float>(cy);
      cloud_.z[o] = static_cast<float>(cz);
      if (cloud_.has_intensity) cloud_.intensity[o] = static_cast<float>(cell.si * inv_n);
      counts_[o] = cell.count;
      ++o;
    }
    r.voxel_count = m;
    if (params_.keep_source_indices) fill_source_indices(ids, remap);
    return r;
  }

  /// Counting sort of the points by output voxel (stable: input order within a voxel).
  template <typename Ids>
  void fill_source_indices(const Ids& ids, bool remap) {
    const std::size_t m = counts_.size();
    source_offsets_.resize(m + 1);
    source_offsets_[0] = 0;
    for (std::size_t o = 0; o < m; ++o) source_offsets_[o + 1] = source_offsets_[o] + counts_[o];
    source_indices_.resize(source_offsets_[m]);
    cursor_.assign(source_offsets_.begin(), source_offsets_.end() - 1);
    for (std::size_t k = 0; k < ids.size(); ++k) {
      std::uint32_t c = point_cell_[k];
      if (c == kNone) continue;
      if (remap) c = out_of_cell_[c];
      if (c == kNone) continue;
      source_indices_[cursor_[c]++] = ids[k];
    }
  }

  VoxelGridParams params_;
  const char* invalid_ = nullptr;  // params_.invalid_reason()
  PointCloud<float> cloud_;
  std::vector<std::uint32_t> counts_;
  std::vector<std::uint32_t> source_indices_;
  std::vector<std::uint32_t> source_offsets_ = {0u};
  // Work buffers (kept between frames).
  detail::PackedKeyTable packed_table_;
  detail::VoxelIdTable general_table_;
  std::vector<Cell> cells_;  // grow-only; the first num_cells_ are this frame's
  std::size_t num_cells_ = 0;
  std::vector<std::uint32_t> point_cell_;  // grow-only; cell of each input point (or kNone)
  std::vector<std::uint32_t> out_of_cell_;
  std::vector<std::uint32_t> cursor_;
};

}  // namespace lidarloc
