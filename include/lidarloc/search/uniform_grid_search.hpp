#pragma once
/// @file
/// UniformGridSearch — lidarloc's own fixed-radius neighbour search: a hashed uniform grid.
/// Implements the interface of neighbor_search.hpp (radius search, k-NN) and, for Euclidean
/// clustering, "consuming" radius queries that remove the points they accept.
///
/// Build: the finite points are copied (as Scalar), bucketed into cubic cells of edge
/// cell_size_factor · radius_m by a counting sort, and the occupied cells are put in a hash table
/// keyed by their packed cell coordinates — memory is proportional to the points, not to the
/// extent (a sparse 30 m scene at 0.84 m cells would need 10^5 dense cells for a few hundred
/// points). The coordinates are taken relative to the points' bounding box; when the extent
/// exceeds 2^21 − 2 cells the cells are enlarged to fit (correct for any extent, just slower for
/// absurd ones). A query of radius r visits the cells overlapping [q − r, q + r]³: with the
/// default factor 2, at most 8 cells for r = radius_m.
///
/// Heap: owns all buffers; after a build of n points from a view of N points, builds of ≤ n
/// points from views of ≤ N points allocate nothing. Queries never allocate (radius_search only
/// grows `out` to its largest result). No exceptions anywhere. Thread safety: const queries may
/// run concurrently; build / consume_* / restore need exclusive access.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/core/detail/id_table.hpp"
#include "lidarloc/search/neighbor_search.hpp"

namespace lidarloc {

struct UniformGridSearchParams {
  /// m, the query radius the grid is tuned for (> 0, finite). Other radii work too.
  double radius_m = 0.42;
  /// Cell edge = cell_size_factor · radius_m (> 0). 2 (default): a query of radius_m looks at
  /// ≤ 8 cells — fewest hash probes, best for sparse clouds and for clustering, where accepted
  /// points leave the grid. 1: ≤ 27 smaller cells — fewer distance tests in dense clouds.
  double cell_size_factor = 2.0;

  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    if (!std::isfinite(radius_m) || !(radius_m > 0.0)) return "UniformGridSearchParams.radius_m must be finite and > 0";
    if (!std::isfinite(cell_size_factor) || !(cell_size_factor > 0.0))
      return "UniformGridSearchParams.cell_size_factor must be finite and > 0";
    if (!std::isfinite(radius_m * cell_size_factor))
      return "UniformGridSearchParams.cell_size_factor: radius_m * cell_size_factor overflows";
    return nullptr;
  }
};

template <typename ScalarT>
class UniformGridSearch {
 public:
  using Scalar = ScalarT;
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;

  explicit UniformGridSearch(const UniformGridSearchParams& params = {}) { set_params(params); }

  const UniformGridSearchParams& params() const { return params_; }
  /// Replaces and re-validates the parameters; takes effect at the next build().
  void set_params(const UniformGridSearchParams& params) {
    params_ = params;
    invalid_ = params_.invalid_reason();
  }

  /// The indexed point with view index `index` (asserted to be indexed).
  Vector3 point(std::uint32_t index) const {
    LIDARLOC_ASSERT(index < pos_of_.size(), "point: index was not indexed");
    const Rec& p = recs_[pos_of_[index]];
    return {p.x, p.y, p.z};
  }

  SearchBuildResult build(const PointView& v) { return build_impl(v, nullptr); }
  SearchBuildResult build(const PointView& v, IndexSpan subset) { return build_impl(v, &subset); }

  std::size_t size() const { return recs_.size(); }
  bool empty() const { return recs_.empty(); }
  /// Occupied cells and the cell edge actually used (m).
  std::size_t cell_count() const { return cells_.size(); }
  double cell_size() const { return cell_size_; }

  /// fn(view_index, dist_sq) for every indexed point with |p − q| ≤ radius.
  template <typename Fn>
  void for_each_in_radius(const Vector3& q, Scalar radius, Fn&& fn) const {
    std::int64_t lo[3], hi[3];
    if (!(radius >= Scalar(0)) || !cell_range(q, radius, lo, hi)) return;
    const Scalar r2 = radius * radius;
    for (std::int64_t ix = lo[0]; ix <= hi[0]; ++ix)
      for (std::int64_t iy = lo[1]; iy <= hi[1]; ++iy)
        for (std::int64_t iz = lo[2]; iz <= hi[2]; ++iz) {
          const std::uint32_t c = table_.find(detail::pack_cell(std::uint64_t(ix), std::uint64_t(iy), std::uint64_t(iz)));
          if (c == detail::PackedKeyTable::kAbsent) continue;
          const Rec* p = recs_.data() + cells_[c].begin;
          const Rec* const e = recs_.data() + cells_[c].end;
          for (; p != e; ++p) {
            const Scalar d2 = detail::dist_sq(p->x, p->y, p->z, q.x(), q.y(), q.z());
            if (d2 <= r2) fn(p->index, d2);
          }
        }
  }

  /// View indices of the points within `radius` of q, in `out` (cleared first).
  std::size_t radius_search(const Vector3& q, Scalar radius, std::vector<std::uint32_t>& out) const {
    out.clear();
    for_each_in_radius(q, radius, [&out](std::uint32_t i, Scalar) { out.push_back(i); });
    return out.size();
  }

  /// The k nearest indexed points, ascending by (dist_sq, index); returns how many were written.
  /// Searches shells of cells outward from q's cell and stops once no unvisited cell can hold a
  /// closer point; falls back to a linear scan when the shells would visit more cells than the
  /// grid holds (query far outside the cloud, or k comparable to the cloud). No heap.
  std::size_t knn_search(const Vector3& q, std::size_t k, std::uint32_t* out_indices, Scalar* out_dist_sq) const {
    detail::KnnCollector<Scalar> best(k, out_indices, out_dist_sq);
    if (k == 0 || recs_.empty() || !std::isfinite(q.x()) || !std::isfinite(q.y()) || !std::isfinite(q.z())) return 0;
    std::int64_t c[3];
    bool inside = true;
    for (int a = 0; a < 3; ++a) {
      const double t = (double(q[a]) - min_[a]) * inv_cell_;
      inside = inside && t >= 0.0 && t < double(dims_[a]);
      c[a] = inside ? std::int64_t(t) : 0;
    }
    if (!inside || single_cell_ || k >= recs_.size()) {
      scan_all(q, best);
      return best.size();
    }
    const std::int64_t max_shell = std::max({c[0], dims_[0] - 1 - c[0], c[1], dims_[1] - 1 - c[1], c[2], dims_[2] - 1 - c[2]});
    std::size_t visited = 0;
    for (std::int64_t s = 0; s <= max_shell; ++s) {
      // A cell visit (one hash probe) costs about as much as testing two points: when the next
      // shell alone would cost more than scanning every point, scan instead.
      const auto shell_cells = std::size_t(s == 0 ? 1 : (2 * s + 1) * (2 * s + 1) * (2 * s + 1) - (2 * s - 1) * (2 * s - 1) * (2 * s - 1));
      if (s > 0 && 2 * (visited + shell_cells) > recs_.size() + 64) {
        detail::KnnCollector<Scalar> fresh(k, out_indices, out_dist_sq);
        scan_all(q, fresh);
        return fresh.size();
      }
      visit_shell(c, s, q, best, visited);
      // Every point in shell s + 1 or beyond is at least s cells away along some axis.
      if (best.full()) {
        const double reach = double(s) * cell_size_;
        if (double(best.worst()) < reach * reach) break;  // strict: a tie further out may win on index
      }
    }
    return best.size();
  }

  // ---- Clustering support: consuming queries ------------------------------------------------
  // Each indexed point is "live" until consumed. The ordinary queries above always see every
  // indexed point; these see and remove live points only. restore() makes all points live again;
  // build() does too.

  /// Removes the point with view index `index` (indexed and live: asserted).
  void consume(std::uint32_t index) {
    LIDARLOC_ASSERT(index < pos_of_.size(), "consume: index was not indexed");
    const std::uint32_t c = cell_of_[index];
    Cell& cell = cells_[c];
    const std::uint32_t pos = pos_of_[index];
    LIDARLOC_ASSERT(pos >= cell.begin && pos < cell.live_end && recs_[pos].index == index,
                    "consume: point is not live");
    remove_at(cell, pos);
  }

  /// For every live point with |p − q| ≤ radius, calls accept(view_index, dist_sq); the point is
  /// removed when accept returns true. Returns how many were removed. A cell emptied by earlier
  /// queries costs one comparison, so growing a cluster over a dense patch costs about one
  /// distance test per point and per rejected neighbour instead of one per neighbour pair.
  template <typename Accept>
  std::size_t consume_in_radius(const Vector3& q, Scalar radius, Accept&& accept) {
    std::int64_t lo[3], hi[3];
    if (!(radius >= Scalar(0)) || !cell_range(q, radius, lo, hi)) return 0;
    const Scalar r2 = radius * radius;
    std::size_t removed = 0;
    for (std::int64_t ix = lo[0]; ix <= hi[0]; ++ix)
      for (std::int64_t iy = lo[1]; iy <= hi[1]; ++iy)
        for (std::int64_t iz = lo[2]; iz <= hi[2]; ++iz) {
          const std::uint32_t c = table_.find(detail::pack_cell(std::uint64_t(ix), std::uint64_t(iy), std::uint64_t(iz)));
          if (c == detail::PackedKeyTable::kAbsent) continue;
          Cell& cell = cells_[c];
          std::uint32_t j = cell.begin;
          while (j < cell.live_end) {
            const Rec& p = recs_[j];
            const Scalar d2 = detail::dist_sq(p.x, p.y, p.z, q.x(), q.y(), q.z());
            if (d2 <= r2 && accept(p.index, d2)) {
              remove_at(cell, j);  // the last live point moves to j: test it next
              ++removed;
            } else {
              ++j;
            }
          }
        }
    return removed;
  }

  /// consume_in_radius around the indexed point `index` (live or not) — what region growing
  /// asks for. Faster: the query's cell is known, the occupied neighbour cells are looked up once
  /// per cell (consecutive queries from the same cell reuse them) and a neighbour cell whose
  /// points' bounding box lies farther than `radius` is skipped with one test. Needs radius a
  /// little below the cell edge (≤ (1 − 10⁻⁵)·edge, a margin for rounding; EuclideanCluster uses
  /// cell_size_factor 1.0001); larger radii take the general path.
  template <typename Accept>
  std::size_t consume_near(std::uint32_t index, Scalar radius, Accept&& accept) {
    LIDARLOC_ASSERT(index < pos_of_.size(), "consume_near: index was not indexed");
    const Rec& p = recs_[pos_of_[index]];
    const Vector3 q(p.x, p.y, p.z);
    if (!(radius >= Scalar(0))) return 0;
    if (single_cell_ || double(radius) > cell_size_ * (1.0 - 1e-5)) return consume_in_radius(q, radius, accept);
    const std::uint32_t c = cell_of_[index];
    if (c != near_cell_) load_neighbours(c);
    // Cells only lose points until the next build: once every neighbour cell of c is empty, all
    // later queries from c find nothing. Region growing asks from the same cell again and again
    // after the first query emptied it, so answer those without walking the neighbours.
    else if (!near_live_) return 0;
    const Scalar r2 = radius * radius;
    std::size_t removed = 0;
    bool live = false;
    for (std::uint32_t k = 0; k < near_count_; ++k) {
      Cell& cell = cells_[near_[k]];
      const bool empty = cell.live_end == cell.begin;
      if (empty || box_dist_sq(cell, q) > r2) {
        live = live || !empty;
        continue;
      }
      std::uint32_t j = cell.begin;
      while (j < cell.live_end) {
        const Rec& t = recs_[j];
        const Scalar d2 = detail::dist_sq(t.x, t.y, t.z, q.x(), q.y(), q.z());
        if (d2 <= r2 && accept(t.index, d2)) {
          remove_at(cell, j);
          ++removed;
        } else {
          ++j;
        }
      }
      live = live || cell.live_end != cell.begin;
    }
    near_live_ = live;
    return removed;
  }

  /// Makes every indexed point live again.
  void restore() {
    for (Cell& c : cells_) c.live_end = c.end;
    near_live_ = true;
  }

 private:
  using Rec = detail::IndexedPoint<Scalar>;
  struct Cell {
    std::uint32_t begin = 0, end = 0, live_end = 0;
    std::uint64_t key = 0;               // packed cell coordinates
    Scalar lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // bounding box of the cell's points
  };
  static constexpr std::int64_t kMaxDim = (std::int64_t(1) << 21) - 2;

  void remove_at(Cell& cell, std::uint32_t pos) {
    const std::uint32_t last = --cell.live_end;
    if (pos != last) {
      std::swap(recs_[pos], recs_[last]);
      pos_of_[recs_[pos].index] = pos;
      pos_of_[recs_[last].index] = last;
    }
  }

  /// Occupied cells among the 27 around cell c (including c).
  void load_neighbours(std::uint32_t c) {
    const std::uint64_t key = cells_[c].key;
    const std::int64_t cx = std::int64_t(key >> 42), cy = std::int64_t((key >> 21) & 0x1fffff), cz = std::int64_t(key & 0x1fffff);
    near_count_ = 0;
    for (std::int64_t ix = std::max<std::int64_t>(cx - 1, 0); ix <= std::min(cx + 1, dims_[0] - 1); ++ix)
      for (std::int64_t iy = std::max<std::int64_t>(cy - 1, 0); iy <= std::min(cy + 1, dims_[1] - 1); ++iy)
        for (std::int64_t iz = std::max<std::int64_t>(cz - 1, 0); iz <= std::min(cz + 1, dims_[2] - 1); ++iz) {
          const std::uint32_t n = table_.find(detail::pack_cell(std::uint64_t(ix), std::uint64_t(iy), std::uint64_t(iz)));
          if (n != detail::PackedKeyTable::kAbsent) near_[near_count_++] = n;
        }
    near_cell_ = c;
    near_live_ = true;
  }

  /// Squared distance from q to the cell's bounding box (0 inside). Rounding is monotone, so it
  /// never exceeds dist_sq to any point in the box.
  static Scalar box_dist_sq(const Cell& c, const Vector3& q) {
    Scalar d2 = 0;
    for (int a = 0; a < 3; ++a) {
      const Scalar below = c.lo[a] - q[a], above = q[a] - c.hi[a];
      const Scalar d = below > Scalar(0) ? below : (above > Scalar(0) ? above : Scalar(0));
      d2 += d * d;
    }
    return d2;
  }

  /// Cells overlapping [q − r, q + r]³ (clamped to the grid); false when none.
  bool cell_range(const Vector3& q, Scalar radius, std::int64_t* lo, std::int64_t* hi) const {
    if (recs_.empty()) return false;
    if (single_cell_) {
      for (int a = 0; a < 3; ++a) lo[a] = hi[a] = 0;
      return true;
    }
    for (int a = 0; a < 3; ++a) {
      // Padding covers rounding: a point accepted by the Scalar distance test may lie a few
      // ulps outside the exact ball; it must still fall in a visited cell.
      const double qa = double(q[a]);
      const double pad = double(radius) * (1.0 + 1e-5) + 1e-15 * (std::abs(qa) + std::abs(min_[a]));
      const double l = (qa - pad - min_[a]) * inv_cell_;
      const double h = (qa + pad - min_[a]) * inv_cell_;
      if (!(h >= 0.0) || !(l < double(dims_[a]))) return false;  // also NaN
      lo[a] = l <= 0.0 ? 0 : std::int64_t(l);
      hi[a] = h >= double(dims_[a] - 1) ? dims_[a] - 1 : std::int64_t(h);
    }
    return true;
  }

  SearchBuildResult build_impl(const PointView& v, const IndexSpan* subset) {
    recs_.clear();
    cells_.clear();
    SearchBuildResult r;
    if (invalid_) return SearchBuildResult::failure(SearchStatus::invalid_params, invalid_, subset ? subset->size() : v.size());
    if (!detail::gather_points(v, subset, tmp_, r)) return r;
    const std::size_t m = tmp_.size();
    if (m == 0) return r;

    // Bounding box → cell size and grid dimensions.
    Scalar x0 = tmp_[0].x, x1 = x0, y0 = tmp_[0].y, y1 = y0, z0 = tmp_[0].z, z1 = z0;
    for (const Rec& p : tmp_) {
      x0 = std::min(x0, p.x), x1 = std::max(x1, p.x);
      y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
      z0 = std::min(z0, p.z), z1 = std::max(z1, p.z);
    }
    min_[0] = x0, min_[1] = y0, min_[2] = z0;
    const double ext[3] = {double(x1) - x0, double(y1) - y0, double(z1) - z0};
    const double extent = std::max({ext[0], ext[1], ext[2]});
    cell_size_ = params_.radius_m * params_.cell_size_factor;
    single_cell_ = !std::isfinite(extent);
    if (!single_cell_ && extent / cell_size_ > double(kMaxDim)) cell_size_ = extent / double(kMaxDim);
    inv_cell_ = 1.0 / cell_size_;
    if (!std::isfinite(inv_cell_)) single_cell_ = true;  // denormal cell: extent is 0 anyway
    for (int a = 0; a < 3; ++a)
      dims_[a] = single_cell_ ? 1 : std::min<std::int64_t>(std::int64_t(ext[a] * inv_cell_) + 1, kMaxDim + 1);

    // Cell of every point (first-occurrence ids) and the counts.
    table_.begin_frame(m);
    cell_id_.resize(m);
    counts_.clear();
    keys_.clear();
    near_cell_ = detail::PackedKeyTable::kAbsent;
    const double mx0 = min_[0], my0 = min_[1], mz0 = min_[2], inv = inv_cell_;
    const std::int64_t dx1 = dims_[0] - 1, dy1 = dims_[1] - 1, dz1 = dims_[2] - 1;
    std::uint64_t last_key = ~std::uint64_t(0);
    std::uint32_t last_id = 0;
    for (std::size_t k = 0; k < m; ++k) {
      const Rec& p = tmp_[k];
      std::uint64_t key = 0;
      if (!single_cell_) {
        // p − min ≥ 0, so truncation is floor; the clamp absorbs rounding at the top edge.
        const auto ix = std::uint64_t(std::min(std::int64_t((double(p.x) - mx0) * inv), dx1));
        const auto iy = std::uint64_t(std::min(std::int64_t((double(p.y) - my0) * inv), dy1));
        const auto iz = std::uint64_t(std::min(std::int64_t((double(p.z) - mz0) * inv), dz1));
        key = detail::pack_cell(ix, iy, iz);
      }
      if (key != last_key) {  // neighbours in scan order often share a cell: skip the probe
        const auto fresh = static_cast<std::uint32_t>(counts_.size());
        last_id = table_.find_or_insert(key, fresh);
        if (last_id == fresh) {
          counts_.push_back(0);
          keys_.push_back(key);
        }
        last_key = key;
      }
      ++counts_[last_id];
      cell_id_[k] = last_id;
    }

    // Counting sort into cell order (stable), with the position and cell of each view index.
    const std::size_t nc = counts_.size();
    cells_.resize(nc);
    std::uint32_t start = 0;
    for (std::size_t c = 0; c < nc; ++c) {
      cells_[c].begin = start;
      start += counts_[c];
      cells_[c].end = cells_[c].live_end = start;
      cells_[c].key = keys_[c];
      counts_[c] = cells_[c].begin;  // reused as the write cursor
    }
    recs_.resize(m);
    if (pos_of_.size() < v.size()) {
      pos_of_.resize(v.size());
      cell_of_.resize(v.size());
    }
    for (std::size_t k = 0; k < m; ++k) {
      const std::uint32_t c = cell_id_[k];
      const std::uint32_t pos = counts_[c]++;
      recs_[pos] = tmp_[k];
      pos_of_[tmp_[k].index] = pos;
      cell_of_[tmp_[k].index] = c;
    }
    for (Cell& cell : cells_) {
      const Rec& f = recs_[cell.begin];
      cell.lo[0] = cell.hi[0] = f.x;
      cell.lo[1] = cell.hi[1] = f.y;
      cell.lo[2] = cell.hi[2] = f.z;
      for (std::uint32_t j = cell.begin + 1; j < cell.end; ++j) {
        const Rec& p = recs_[j];
        cell.lo[0] = std::min(cell.lo[0], p.x), cell.hi[0] = std::max(cell.hi[0], p.x);
        cell.lo[1] = std::min(cell.lo[1], p.y), cell.hi[1] = std::max(cell.hi[1], p.y);
        cell.lo[2] = std::min(cell.lo[2], p.z), cell.hi[2] = std::max(cell.hi[2], p.z);
      }
    }
    return r;
  }

  template <typename Collector>
  void scan_all(const Vector3& q, Collector& best) const {
    for (const Rec& p : recs_) best.add(p.index, detail::dist_sq(p.x, p.y, p.z, q.x(), q.y(), q.z()));
  }

  template <typename Collector>
  void scan_cell(std::int64_t ix, std::int64_t iy, std::int64_t iz, const Vector3& q, Collector& best) const {
    const std::uint32_t c = table_.find(detail::pack_cell(std::uint64_t(ix), std::uint64_t(iy), std::uint64_t(iz)));
    if (c == detail::PackedKeyTable::kAbsent) return;
    for (std::uint32_t j = cells_[c].begin; j < cells_[c].end; ++j) {
      const Rec& p = recs_[j];
      best.add(p.index, detail::dist_sq(p.x, p.y, p.z, q.x(), q.y(), q.z()));
    }
  }

  /// Cells at Chebyshev distance exactly s from c (clipped to the grid).
  template <typename Collector>
  void visit_shell(const std::int64_t* c, std::int64_t s, const Vector3& q, Collector& best, std::size_t& visited) const {
    const std::int64_t x0 = std::max<std::int64_t>(c[0] - s, 0), x1 = std::min(c[0] + s, dims_[0] - 1);
    const std::int64_t y0 = std::max<std::int64_t>(c[1] - s, 0), y1 = std::min(c[1] + s, dims_[1] - 1);
    const std::int64_t z0 = std::max<std::int64_t>(c[2] - s, 0), z1 = std::min(c[2] + s, dims_[2] - 1);
    for (std::int64_t ix = x0; ix <= x1; ++ix)
      for (std::int64_t iy = y0; iy <= y1; ++iy) {
        const bool face = std::abs(ix - c[0]) == s || std::abs(iy - c[1]) == s;
        if (face) {
          for (std::int64_t iz = z0; iz <= z1; ++iz, ++visited) scan_cell(ix, iy, iz, q, best);
        } else {
          if (c[2] - s >= 0) scan_cell(ix, iy, c[2] - s, q, best), ++visited;
          if (s > 0 && c[2] + s <= dims_[2] - 1) scan_cell(ix, iy, c[2] + s, q, best), ++visited;
        }
      }
  }

  UniformGridSearchParams params_;
  const char* invalid_ = nullptr;  // params_.invalid_reason()
  std::vector<Rec> recs_;   // indexed points, sorted by cell
  std::vector<Cell> cells_; // occupied cells, in first-occurrence order
  detail::PackedKeyTable table_;
  std::vector<std::uint32_t> pos_of_;  // view index → position in recs_ (indexed points only)
  std::vector<std::uint32_t> cell_of_; // view index → cell (indexed points only)
  double min_[3] = {0, 0, 0};
  double cell_size_ = 0, inv_cell_ = 0;
  std::int64_t dims_[3] = {1, 1, 1};
  bool single_cell_ = false;
  // Build scratch (kept between builds).
  std::vector<Rec> tmp_;
  std::vector<std::uint32_t> cell_id_;
  std::vector<std::uint32_t> counts_;
  std::vector<std::uint64_t> keys_;
  // consume_near's cache: the occupied neighbours of one cell.
  std::uint32_t near_cell_ = detail::PackedKeyTable::kAbsent;
  std::uint32_t near_[27] = {};
  std::uint32_t near_count_ = 0;
  bool near_live_ = true;  // false: every cell in near_ is empty (see consume_near)
};

using UniformGridSearchf = UniformGridSearch<float>;
using UniformGridSearchd = UniformGridSearch<double>;

}  // namespace lidarloc
