#pragma once
/// @file
/// GroundFilter — the local ground under a spinning LiDAR, each point's height above it, and
/// which points are ground (removed before line segmentation).
///
/// Why: the thesis's detector removed every point with z < −0.4 m in the sensor frame (the sensor
/// was 0.45 m above flat ground), and its main failure was the arena's slope: ground rising in
/// front of the robot, or the robot tilted on the slope, left ground rings in the cloud, and their
/// chords were taken for bricks (paper 002, §4.2, Table 4.2). `GroundMethod::fixed_z` is that
/// baseline; `GroundMethod::local_planes` (default) fits the ground locally:
///
///  - the sensor-frame xy plane is cut into `sectors` azimuth sectors × range bins
///    (`range_edges_m`; by default one VLP-16 ground ring per bin for a sensor 0.45 m above flat
///    ground);
///  - walking each sector outwards, a cell's candidates are the lowest points of the sub-bins
///    (`sub_sectors` × `sub_bins` per cell) of the cell and of the previous (inner) cell, within a
///    band around the previous cell's plane: the lowest point per sub-bin keeps a vertical face
///    (a brick, a person) down to its foot, and two bins hold at least two rings (one ring alone
///    leaves a plane's radial slope undetermined). A sub-bin whose points rise higher than the
///    steepest ground could over their radial spread (`vertical_extent_m`) holds a vertical
///    surface and gives no candidate: the foot of a box is not ground evidence. The first cell's prior
///    is the plane under the robot, `sensor_height_m` below the sensor. A RANSAC plane
///    (estimation/ransac.hpp over geometry's plane problem) is fitted to them, hypotheses steeper
///    than `max_slope_rad` or turned more than `max_slope_change_rad` from the prior rejected;
///  - the candidates' best plane parallel to the prior (a 1D consensus on the height) is the
///    default: a cell keeps the prior's slope unless the RANSAC plane explains the candidates
///    clearly better — an MSAC cost Σ min(r², t²) lower by the fraction `slope_gain`. The foot
///    of a brick is as good a third "ring" as the ground behind it, so a plane turned towards it
///    catches as many points, but loosely; a real change of slope fits far tighter;
///  - a turned plane is kept when its inliers span enough range, it continues the prior (its
///    height at the cell's inner edge within `max_step_m`) and it is the lowest surface (few
///    candidates clearly below it). Without support the prior plane is carried on ("inherited");
///  - a point's height is its signed distance to its cell's plane; it is ground below
///    `ground_threshold_m`.
/// The result reports what was removed (points, and how each cell was obtained).
///
/// Cost: one streaming pass bins every point (branch-free) and folds it into its sub-bin's
/// summary — the lowest point (by sensor z) and the z and range extent; the cell fits read only
/// these summaries (a sub-bin's candidate is its lowest point when that lies in the band), then
/// one pass gives the heights. ≈ 0.6 ms for a 17k-point VLP-16 frame on the 2-core VM
/// (docs/benchmarks.md).
///
/// Frame: the sensor's (REP-103), metres. Heap: the filter owns its buffers; after a frame of n
/// points, frames of ≤ n points allocate nothing. Deterministic (seeded RANSAC). Thread safety: one
/// filter per thread.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/detail/fast_math.hpp"
#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/estimation/ransac.hpp"
#include "lidarloc/geometry/plane.hpp"
#include "lidarloc/geometry/plane_ransac.hpp"

namespace lidarloc {

enum class GroundMethod {
  fixed_z,       ///< the thesis's baseline: z < fixed_z_m (sensor frame) is ground
  local_planes,  ///< a RANSAC plane per polar cell, chained outwards (default)
};

inline const char* to_string(GroundMethod m) { return m == GroundMethod::fixed_z ? "fixed_z" : "local_planes"; }

/// How a cell's plane was obtained.
enum class GroundCellStatus : std::uint8_t {
  fitted,       ///< RANSAC plane accepted
  offset_only,  ///< the prior's slope, height refitted to the inliers (one ring in the cell)
  inherited,    ///< no usable support: the previous cell's plane carried on
};

inline const char* to_string(GroundCellStatus s) {
  switch (s) {
    case GroundCellStatus::fitted: return "fitted";
    case GroundCellStatus::offset_only: return "offset_only";
    case GroundCellStatus::inherited: return "inherited";
  }
  return "unknown";
}

struct GroundFilterParams {
  GroundMethod method = GroundMethod::local_planes;
  double sensor_height_m = 0.45;   ///< sensor above the ground under the robot (thesis: 0.45 m)
  double fixed_z_m = -0.4;         ///< fixed_z: ground below this sensor-frame z (thesis §4.2)
  double ground_threshold_m = 0.05;  ///< local_planes: ground when the height is below this

  std::uint32_t sectors = 36;      ///< azimuth sectors (≥ 1, ≤ 720)
  /// Inner edges of the range bins (m, increasing, first ≥ 0); the last bin is unbounded. Default:
  /// midway between the ranges at which the VLP-16's eight lower rings (−15° … −1°) meet flat
  /// ground 0.45 m below (1.68, 1.95, 2.31, 2.84, 3.66, 5.14, 8.59, 25.8 m).
  std::array<double, 8> range_edges_m = {0.0, 1.8, 2.1, 2.55, 3.2, 4.3, 6.6, 14.0};
  std::uint32_t range_bins = 8;    ///< how many of range_edges_m are used (1 … 8)
  double max_slope_rad = deg_to_rad(20.0);  ///< steeper planes are not ground
  double max_slope_change_rad = deg_to_rad(12.0);  ///< between a cell's plane and its prior
  /// A fit with more than this fraction of its inlier count of candidates lying more than
  /// 1.5·inlier_distance_m below it is not the lowest surface (rejected).
  double max_below_fraction = 0.1;
  /// A turned plane's MSAC cost must be below (1 − slope_gain) × the prior-parallel plane's.
  double slope_gain = 0.3;
  double inlier_distance_m = 0.05;          ///< RANSAC threshold
  /// Candidates: within band_m (+ tan(max_slope)·(distance into the cell)) of the prior plane.
  double band_m = 0.25;
  double max_step_m = 0.15;        ///< fitted plane vs prior at the cell's inner edge
  double min_radial_extent_m = 0.2;  ///< inliers must span this range to fix the radial slope
  std::uint32_t min_inliers = 5;   ///< fewer → the prior is inherited
  std::uint32_t sub_sectors = 8;   ///< azimuth sub-bins per cell (lowest point each), 1 … 16
  std::uint32_t sub_bins = 4;      ///< range sub-bins per cell, 1 … 16 (the last cell: 4 m each)
  /// A sub-bin is a vertical surface when its points' z spread exceeds this plus
  /// tan(max_slope) × their radial spread.
  double vertical_extent_m = 0.1;
  std::uint32_t ransac_iterations = 40;
  std::uint64_t seed = 0x67726f756e64ULL;

  const char* invalid_reason() const {
    if (!std::isfinite(sensor_height_m) || sensor_height_m < 0.0) return "GroundFilterParams::sensor_height_m must be >= 0";
    if (!std::isfinite(fixed_z_m)) return "GroundFilterParams::fixed_z_m must be finite";
    if (!std::isfinite(ground_threshold_m)) return "GroundFilterParams::ground_threshold_m must be finite";
    if (sectors < 1 || sectors > 720) return "GroundFilterParams::sectors must be in [1, 720]";
    if (range_bins < 1 || range_bins > range_edges_m.size()) return "GroundFilterParams::range_bins must be in [1, 8]";
    if (!(range_edges_m[0] >= 0.0)) return "GroundFilterParams::range_edges_m[0] must be >= 0";
    for (std::uint32_t b = 1; b < range_bins; ++b)
      if (!(range_edges_m[b] > range_edges_m[b - 1]) || !std::isfinite(range_edges_m[b]))
        return "GroundFilterParams::range_edges_m must be finite and increasing";
    if (!(max_slope_rad > 0.0 && max_slope_rad < pi_v<double> / 2)) return "GroundFilterParams::max_slope_rad must be in (0, pi/2)";
    if (!(max_slope_change_rad > 0.0 && max_slope_change_rad < pi_v<double> / 2))
      return "GroundFilterParams::max_slope_change_rad must be in (0, pi/2)";
    if (!(max_below_fraction >= 0.0) || !std::isfinite(max_below_fraction))
      return "GroundFilterParams::max_below_fraction must be >= 0";
    if (!(slope_gain >= 0.0 && slope_gain < 1.0)) return "GroundFilterParams::slope_gain must be in [0, 1)";
    if (!(inlier_distance_m > 0.0) || !std::isfinite(inlier_distance_m)) return "GroundFilterParams::inlier_distance_m must be > 0";
    if (!(band_m > 0.0) || !std::isfinite(band_m)) return "GroundFilterParams::band_m must be > 0";
    if (!(max_step_m > 0.0) || !std::isfinite(max_step_m)) return "GroundFilterParams::max_step_m must be > 0";
    if (!(min_radial_extent_m >= 0.0) || !std::isfinite(min_radial_extent_m))
      return "GroundFilterParams::min_radial_extent_m must be >= 0";
    if (min_inliers < 3) return "GroundFilterParams::min_inliers must be >= 3";
    if (!(vertical_extent_m > 0.0) || !std::isfinite(vertical_extent_m)) return "GroundFilterParams::vertical_extent_m must be > 0";
    if (sub_sectors < 1 || sub_sectors > 16 || sub_bins < 1 || sub_bins > 16)
      return "GroundFilterParams::sub_sectors and sub_bins must be in [1, 16]";
    if (2 * sub_sectors * sub_bins < min_inliers) return "GroundFilterParams: 2 * sub_sectors * sub_bins must be >= min_inliers";
    if (ransac_iterations < 1) return "GroundFilterParams::ransac_iterations must be >= 1";
    return nullptr;
  }
  Status validate() const {
    if (const char* why = invalid_reason()) return {ErrorCode::invalid_argument, why};
    return {};
  }
};

enum class GroundFilterStatus {
  ok = 0,
  invalid_params,
  empty_input,  ///< no finite point
};

inline const char* to_string(GroundFilterStatus s) {
  switch (s) {
    case GroundFilterStatus::ok: return "ok";
    case GroundFilterStatus::invalid_params: return "invalid_params";
    case GroundFilterStatus::empty_input: return "empty_input";
  }
  return "unknown";
}

struct GroundFilterResult {
  GroundFilterStatus status = GroundFilterStatus::empty_input;
  const char* reason = "no points";
  GroundMethod method = GroundMethod::local_planes;
  std::size_t points = 0;         ///< finite points
  std::size_t ground_points = 0;  ///< removed as ground
  std::size_t n_non_finite = 0;
  std::size_t cells_fitted = 0, cells_offset_only = 0, cells_inherited = 0;
  double max_fitted_slope_rad = 0.0;  ///< steepest accepted plane

  bool ok() const { return status == GroundFilterStatus::ok; }
};

template <typename Scalar = float>
class GroundFilter {
 public:
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;

  struct Cell {
    Plane<Scalar> plane;  ///< normal up (n_z > 0); height(p) = n·p + d
    GroundCellStatus status = GroundCellStatus::inherited;
    std::uint32_t inliers = 0;
  };

  /// Estimates the ground of one frame (sensor frame). Heights and the ground mask are indexed
  /// like the view (non-finite points: NaN height, not ground).
  GroundFilterResult apply(const PointView& view, const GroundFilterParams& params) {
    GroundFilterResult res;
    res.method = params.method;
    const std::size_t n = view.size();
    heights_.assign(n, std::numeric_limits<Scalar>::quiet_NaN());
    ground_.assign(n, 0u);
    cells_.clear();
    if (const char* why = params.invalid_reason()) {
      res.status = GroundFilterStatus::invalid_params;
      res.reason = why;
      return res;
    }
    params_ = params;
    prepare_bins(params);
    if (params.method == GroundMethod::fixed_z) {
      apply_fixed(view, params, res);
    } else {
      apply_planes(view, params, res);
    }
    if (res.points == 0) {
      res.status = GroundFilterStatus::empty_input;
      res.reason = n == 0 ? "no points" : "every point is non-finite";
      return res;
    }
    res.status = GroundFilterStatus::ok;
    res.reason = "";
    return res;
  }

  /// Height above the ground of each view point (m); NaN for non-finite points.
  const std::vector<Scalar>& heights() const { return heights_; }
  /// 1 where the point is ground.
  const std::vector<std::uint8_t>& ground_mask() const { return ground_; }
  bool is_ground(std::size_t i) const { return ground_[i] != 0; }

  /// Height above the local ground of any sensor-frame point (after apply()).
  Scalar height_of(const Vec3& p) const {
    if (params_.method == GroundMethod::fixed_z || cells_.empty()) return p.z() + Scalar(params_.sensor_height_m);
    const Plane<Scalar>& pl = cells_[cell_index(p)].plane;
    return pl.normal.dot(p) + pl.offset;
  }

  /// Cells (local_planes): index sector · range_bins + bin.
  const std::vector<Cell>& cells() const { return cells_; }

 private:
  /// RANSAC over candidate points: geometry's plane problem, minus planes steeper than max slope.
  struct GroundPlaneProblem {
    using Model = Plane<Scalar>;
    static constexpr std::size_t sample_size = 3;
    PlaneRansacProblem<Scalar> base;
    Scalar min_nz = 0;           ///< cos(max_slope)
    Vec3 prior_normal = Vec3::UnitZ();
    Scalar min_prior_dot = 0;    ///< cos(max_slope_change)
    bool acceptable(Model& m) const {
      if (m.normal.z() < Scalar(0)) m = m.flipped();
      return m.normal.z() >= min_nz && m.normal.dot(prior_normal) >= min_prior_dot;
    }
    std::size_t size() const { return base.size(); }
    std::size_t fit_sample(const std::uint32_t* ids, Model* out) const {
      if (base.fit_sample(ids, out) == 0) return 0;
      return acceptable(out[0]) ? 1 : 0;
    }
    Scalar residual(const Model& m, std::uint32_t i) const { return base.residual(m, i); }
    bool refit(Span<const std::uint32_t> inliers, Model& m) const {
      Model r = m;
      if (!base.refit(inliers, r) || !acceptable(r)) return false;
      m = r;
      return true;
    }
  };

  /// Cell (sector · range_bins + bin) and sub-bin (azimuth slot · sub_bins + range slot) of a
  /// point from its azimuth and xy range — one atan2 per point serves both. Branch-free: the
  /// points of one VLP-16 column fall into different range bins in turn, so a search loop over
  /// the edges mispredicts about once per point. The table is a value (copied into the binning
  /// loop: read through `this`, GCC reloaded every field per point).
  struct BinTable {
    Scalar sector_scale = 1;
    std::uint32_t sectors = 1, range_bins = 1, sub_sectors = 1, sub_bins = 1;
    std::array<Scalar, 8> edges{}, sub_scale{};
    void bin(Scalar az, Scalar rho, std::uint32_t& cell, std::uint32_t& sub) const {
      const Scalar sec = (az + pi_v<Scalar>) * sector_scale;  // > 0: az in (−π, π]
      const std::uint32_t s_raw = std::uint32_t(sec);
      const Scalar frac = sec - Scalar(s_raw);
      const std::uint32_t s = std::min(s_raw, sectors - 1);
      std::uint32_t b = 0;
      for (std::size_t k = 1; k < edges.size(); ++k) b += rho >= edges[k] ? 1u : 0u;  // unused edges: +inf
      const std::uint32_t a = std::min(std::uint32_t(frac * Scalar(sub_sectors)), sub_sectors - 1);
      const std::int32_t r = std::int32_t((rho - edges[b]) * sub_scale[b]);
      const std::uint32_t rc = std::uint32_t(std::max(0, std::min(std::int32_t(sub_bins) - 1, r)));
      cell = s * range_bins + b;
      sub = a * sub_bins + rc;
    }
  };
  void bin_of(Scalar az, Scalar rho, std::uint32_t& cell, std::uint32_t& sub) const { bins_.bin(az, rho, cell, sub); }
  std::size_t cell_of(Scalar az, Scalar rho) const {
    std::uint32_t c = 0, sb = 0;
    bin_of(az, rho, c, sb);
    return c;
  }
  std::size_t cell_index(const Vec3& p) const {
    return cell_of(detail::fast_atan2(p.y(), p.x()), std::sqrt(p.x() * p.x() + p.y() * p.y()));
  }
  /// The Scalar copies of the range edges and the sub-bin scales (once per frame).
  void prepare_bins(const GroundFilterParams& p) {
    bins_.sector_scale = Scalar(double(p.sectors) / (2.0 * pi_v<double>));
    bins_.sectors = p.sectors;
    bins_.range_bins = p.range_bins;
    bins_.sub_sectors = p.sub_sectors;
    bins_.sub_bins = p.sub_bins;
    bins_.edges.fill(std::numeric_limits<Scalar>::infinity());
    bins_.sub_scale.fill(Scalar(0));
    for (std::uint32_t b = 0; b < p.range_bins; ++b) {
      bins_.edges[b] = Scalar(p.range_edges_m[b]);
      const double width = b + 1 < p.range_bins ? p.range_edges_m[b + 1] - p.range_edges_m[b] : double(4 * p.sub_bins);
      bins_.sub_scale[b] = Scalar(double(p.sub_bins) / width);
    }
  }
  void apply_fixed(const PointView& view, const GroundFilterParams& p, GroundFilterResult& res) {
    const Scalar fz = Scalar(p.fixed_z_m), h = Scalar(p.sensor_height_m);
    visit_xyz(view, [&](const auto& xyz) {
      for (std::size_t i = 0; i < view.size(); ++i) {
        const Vec3 q = xyz.template operator[]<Scalar>(i);
        if (!q.allFinite()) {
          ++res.n_non_finite;
          continue;
        }
        ++res.points;
        heights_[i] = q.z() + h;
        if (q.z() < fz) {
          ground_[i] = 1;
          ++res.ground_points;
        }
      }
    });
  }

  void apply_planes(const PointView& view, const GroundFilterParams& p, GroundFilterResult& res) {
    const std::size_t n = view.size();
    const std::size_t n_cells = std::size_t(p.sectors) * p.range_bins;
    const std::size_t n_sub = std::size_t(p.sub_sectors) * p.sub_bins;
    // Pass 1, the only pass over the points before the heights: cell of every finite point, the
    // count per cell, and a summary per sub-bin — the z and range extent (the vertical-surface
    // test) and the lowest point. The cell fits read these summaries (≤ 2 · sub_sectors ·
    // sub_bins per cell), not the points: no sort, no second scan.
    cell_of_.resize(n);
    pts_.resize(n);
    sub_of_.resize(n);
    rho_.resize(n);
    counts_.assign(n_cells, 0u);
    subs_.assign(n_cells * n_sub, SubBin{});
    visit_xyz(view, [&](const auto& xyz) {
      // Locals, not members, in the loop (GCC reloaded the members after every store).
      const BinTable bins = bins_;
      std::uint32_t* const cell_of = cell_of_.data();
      std::uint16_t* const sub_of = sub_of_.data();
      Vec3* const pts = pts_.data();
      Scalar* const rho_of = rho_.data();
      std::size_t finite = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const Vec3 q = xyz.template operator[]<Scalar>(i);
        if (!q.allFinite()) {
          cell_of[i] = kNone;
          continue;
        }
        ++finite;
        pts[i] = q;
        const Scalar az = detail::fast_atan2(q.y(), q.x());
        const Scalar rho = std::sqrt(q.x() * q.x() + q.y() * q.y());
        std::uint32_t c = 0, sb = 0;
        bins.bin(az, rho, c, sb);
        cell_of[i] = c;
        sub_of[i] = std::uint16_t(sb);
        rho_of[i] = rho;
      }
      res.points += finite;
      res.n_non_finite += n - finite;
    });
    // The summaries in a second, short loop: it keeps the arithmetic above free of the table's
    // load–compare–store chains.
    {
      // (Local pointers: through the members, GCC reloaded every vector's data pointer per point.)
      const std::uint32_t* const cell_of = cell_of_.data();
      const std::uint16_t* const sub_of = sub_of_.data();
      const Vec3* const pts = pts_.data();
      const Scalar* const rho = rho_.data();
      std::uint32_t* const counts = counts_.data();
      SubBin* const subs = subs_.data();
      for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t c = cell_of[i];
        if (c == kNone) continue;
        ++counts[c];
        subs[c * n_sub + sub_of[i]].add(pts[i].z(), rho[i], std::uint32_t(i));
      }
    }

    // Planes, sector by sector, outwards.
    cells_.resize(n_cells);
    Rng rng(p.seed);
    const Scalar tan_slope = Scalar(std::tan(p.max_slope_rad));
    Plane<Scalar> ground_under_robot;
    ground_under_robot.normal = Vec3::UnitZ();
    ground_under_robot.offset = Scalar(p.sensor_height_m);  // height = z + h
    for (std::uint32_t s = 0; s < p.sectors; ++s) {
      Plane<Scalar> prior = ground_under_robot;
      const Scalar az_mid = Scalar((double(s) + 0.5) / double(p.sectors) * 2.0 * pi_v<double> - pi_v<double>);
      for (std::uint32_t b = 0; b < p.range_bins; ++b) {
        const std::size_t c = std::size_t(s) * p.range_bins + b;
        const Scalar edge = Scalar(p.range_edges_m[b]);
        const Vec3 ref(edge * std::cos(az_mid), edge * std::sin(az_mid), Scalar(0));
        Cell& cell = cells_[c];
        fit_cell(view, p, c, prior, ref, edge, tan_slope, rng, cell);
        switch (cell.status) {
          case GroundCellStatus::fitted:
            ++res.cells_fitted;
            res.max_fitted_slope_rad =
                std::max(res.max_fitted_slope_rad, std::acos(std::min(1.0, double(cell.plane.normal.z()))));
            break;
          case GroundCellStatus::offset_only: ++res.cells_offset_only; break;
          case GroundCellStatus::inherited: ++res.cells_inherited; break;
        }
        prior = cell.plane;
      }
    }
    // Pass 2: heights and the ground mask.
    // (Locals again; the mask is a store, not a branch: a column's rings alternate between ground
    // and not.)
    const Scalar thr = Scalar(p.ground_threshold_m);
    {
      const std::uint32_t* const cell_of = cell_of_.data();
      const Vec3* const pts = pts_.data();
      const Cell* const cells = cells_.data();
      Scalar* const heights = heights_.data();
      std::uint8_t* const ground = ground_.data();
      std::size_t n_ground = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t c = cell_of[i];
        if (c == kNone) continue;
        const Plane<Scalar>& pl = cells[c].plane;
        const Scalar h = pl.normal.dot(pts[i]) + pl.offset;
        heights[i] = h;
        const bool g = h < thr;
        ground[i] = std::uint8_t(g);
        n_ground += g ? 1u : 0u;
      }
      res.ground_points += n_ground;
    }
  }

  /// Height of the plane's surface above the point (x, y, ·): z where n·p + d = 0.
  static Scalar plane_z(const Plane<Scalar>& pl, Scalar x, Scalar y) {
    return -(pl.normal.x() * x + pl.normal.y() * y + pl.offset) / pl.normal.z();
  }

  void fit_cell(const PointView& /*view*/, const GroundFilterParams& p, std::size_t c, const Plane<Scalar>& prior,
                const Vec3& ref, Scalar edge, Scalar tan_slope, Rng& rng, Cell& cell) {
    cell.plane = prior;
    cell.status = GroundCellStatus::inherited;
    cell.inliers = 0;
    // Candidates near the prior (points are relative to `ref` for a well-conditioned fit).
    cand_.clear();
    cand_rho_.clear();
    // This cell and the previous one of the sector.
    const bool first_bin = c % p.range_bins == 0;
    const std::uint32_t total = counts_[c] + (first_bin ? 0u : counts_[c - 1]);
    if (counts_[c] == 0 || total < p.min_inliers) return;
    // The lowest point of every sub-bin of the two cells, when its sub-bin is not a vertical
    // surface and it lies in the band around the prior.
    const std::size_t n_sub = std::size_t(p.sub_sectors) * p.sub_bins;
    const Scalar band = Scalar(p.band_m), vext = Scalar(p.vertical_extent_m);
    for (std::size_t half = 0; half < 2; ++half) {
      if (half == 0 && first_bin) continue;
      const SubBin* sub = subs_.data() + (half == 0 ? c - 1 : c) * n_sub;
      for (std::size_t sb = 0; sb < n_sub; ++sb) {
        const SubBin& sp = sub[sb];
        if (sp.low == kNone) continue;
        if (sp.z1 - sp.z0 > vext + tan_slope * (sp.r1 - sp.r0)) continue;  // a vertical surface
        const Vec3& q = pts_[sp.low];
        const Scalar h = prior.normal.dot(q) + prior.offset;
        const Scalar low_rho = rho_[sp.low];
        if (std::abs(h) > band + tan_slope * std::max(Scalar(0), low_rho - edge)) continue;
        cand_.push_back(q - ref);
        cand_rho_.push_back(low_rho);
      }
    }
    if (cand_.size() < p.min_inliers) return;
    const Scalar thr = Scalar(p.inlier_distance_m);
    // The plane parallel to the prior: the height band of width 2·thr holding most candidates
    // (a sliding window over the sorted heights; ties to the lower surface), its mean the offset.
    std::size_t par_count = 0;
    Scalar par_offset = 0;
    {
      cand_h_.clear();
      for (const Vec3& q : cand_) cand_h_.push_back(prior.normal.dot(q + ref) + prior.offset);
      sort_heights();
      std::size_t j = 0, best_i = 0, best_j = 0;
      for (std::size_t i = 0; i < cand_h_.size(); ++i) {
        if (j < i) j = i;
        while (j + 1 < cand_h_.size() && cand_h_[j + 1] <= cand_h_[i] + Scalar(2) * thr) ++j;
        if (j - i + 1 > best_j - best_i + 1 || par_count == 0) {
          best_i = i;
          best_j = j;
          par_count = j - i + 1;
        }
      }
      Scalar sum = 0;
      for (std::size_t k = best_i; k <= best_j; ++k) sum += cand_h_[k];
      par_offset = sum / Scalar(par_count);
    }
    const bool par_ok = par_count >= p.min_inliers && std::abs(par_offset) / prior.normal.z() <= Scalar(p.max_step_m);
    auto use_parallel = [&]() {
      if (!par_ok) return;
      cell.plane.normal = prior.normal;
      cell.plane.offset = prior.offset - par_offset;
      cell.status = GroundCellStatus::offset_only;
      cell.inliers = std::uint32_t(par_count);
    };

    GroundPlaneProblem problem;
    problem.base.points = cand_.data();
    problem.base.count = cand_.size();
    problem.min_nz = Scalar(std::cos(p.max_slope_rad));
    problem.prior_normal = prior.normal;
    problem.min_prior_dot = Scalar(std::cos(p.max_slope_change_rad));
    RansacParams rp;
    rp.threshold = p.inlier_distance_m;
    rp.max_iterations = p.ransac_iterations;
    rp.min_inliers = p.min_inliers;
    // MSAC: among planes with similar inlier counts, the tightest.
    rp.score = RansacScore::msac;
    const auto r = run_ransac(problem, rp, rng, inliers_);
    if (r.status != RansacStatus::ok) {
      use_parallel();
      return;
    }
    // MSAC costs of the turned plane and of the prior-parallel one over the same candidates.
    const Scalar t2 = thr * thr;
    Scalar cost_turned = 0, cost_parallel = 0;
    for (const Vec3& q : cand_) {
      const Scalar dt = r.model.normal.dot(q) + r.model.offset;
      const Scalar dp = prior.normal.dot(q + ref) + prior.offset - par_offset;
      cost_turned += std::min(dt * dt, t2);
      cost_parallel += std::min(dp * dp, t2);
    }
    if (par_ok && cost_turned > Scalar(1.0 - p.slope_gain) * cost_parallel) {
      use_parallel();
      return;
    }
    // Local plane n·(q − ref) + d_l = 0  ⇒  n·q + (d_l − n·ref) = 0.
    Plane<Scalar> fitted;
    fitted.normal = r.model.normal;
    fitted.offset = r.model.offset - r.model.normal.dot(ref);
    Scalar rho_min = std::numeric_limits<Scalar>::infinity(), rho_max = -rho_min;
    for (const std::uint32_t k : inliers_) {
      rho_min = std::min(rho_min, cand_rho_[k]);
      rho_max = std::max(rho_max, cand_rho_[k]);
    }
    const Scalar step = std::abs(plane_z(fitted, ref.x(), ref.y()) - plane_z(prior, ref.x(), ref.y()));
    // The lowest surface: few candidates clearly below the plane.
    std::size_t below = 0;
    const Scalar deep = Scalar(-1.5 * p.inlier_distance_m);
    for (const Vec3& q : cand_) below += (r.model.normal.dot(q) + r.model.offset) < deep ? 1u : 0u;
    if (double(below) > p.max_below_fraction * double(inliers_.size()) ||
        rho_max - rho_min < Scalar(p.min_radial_extent_m) || step > Scalar(p.max_step_m)) {
      use_parallel();
      return;
    }
    cell.plane = fitted;
    cell.status = GroundCellStatus::fitted;
    cell.inliers = std::uint32_t(inliers_.size());
  }

  static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

  /// A sub-bin's points: z and range extent, and the lowest one (view index; its range is
  /// rho_[low]). 20 bytes for float: the table (cells × 32 sub-bins) is written once per frame.
  struct SubBin {
    Scalar z0 = std::numeric_limits<Scalar>::infinity(), z1 = -std::numeric_limits<Scalar>::infinity();
    Scalar r0 = std::numeric_limits<Scalar>::infinity(), r1 = -std::numeric_limits<Scalar>::infinity();
    std::uint32_t low = kNone;
    void add(Scalar z, Scalar r, std::uint32_t i) {
      // Which point is lowest is noise: an integer mask, not `lower ? i : low`, which GCC -O2
      // compiled into a branch that mispredicted about every other point (perf: the loop's
      // hottest instructions sat right behind it).
      const std::uint32_t mask = 0u - std::uint32_t(z < z0);
      low = (i & mask) | (low & ~mask);
      z0 = std::min(z0, z);  // (z < z0 ? z : z0, as before)
      z1 = std::max(z1, z);
      r0 = std::min(r0, r);
      r1 = std::max(r1, r);
    }
  };

  GroundFilterParams params_{};
  BinTable bins_;
  std::vector<SubBin> subs_;  ///< cell · (sub_sectors · sub_bins) + sub-bin
  /// cand_h_ in ascending order. Up to 64 candidates (2 × 32 sub-bins, the defaults): by rank,
  /// branch-free — element i goes to slot #{j < i: h_j ≤ h_i} + #{j > i: h_j < h_i}, a
  /// permutation for finite heights — where std::sort's compares mispredict on heights in noise
  /// order (perf: ≈ 6 % of the colour frame's cycles in std::sort). The same sorted values
  /// (equal heights are equal floats; ±0 sum alike), so every cell is bit-identical. More
  /// candidates, or a non-finite height: std::sort.
  void sort_heights() {
    const std::size_t n = cand_h_.size();
    const Scalar* h = cand_h_.data();
    bool finite = n <= 64;
    for (std::size_t i = 0; i < n && finite; ++i) finite = std::isfinite(h[i]);
    if (!finite) {
      std::sort(cand_h_.begin(), cand_h_.end());
      return;
    }
    cand_sorted_.resize(n);
    Scalar* out = cand_sorted_.data();
    for (std::size_t i = 0; i < n; ++i) {
      const Scalar hi = h[i];
      std::size_t r = 0;
      for (std::size_t j = 0; j < i; ++j) r += std::size_t(h[j] <= hi);
      for (std::size_t j = i + 1; j < n; ++j) r += std::size_t(h[j] < hi);
      out[r] = hi;
    }
    cand_h_.swap(cand_sorted_);
  }

  std::vector<Scalar> heights_, rho_, cand_rho_, cand_h_, cand_sorted_;
  std::vector<std::uint16_t> sub_of_;
  std::vector<std::uint8_t> ground_;
  std::vector<std::uint32_t> cell_of_, counts_, inliers_;
  std::vector<Vec3> cand_, pts_;  ///< pts_: the frame's points (Scalar), indexed like the view
  std::vector<Cell> cells_;
};

}  // namespace lidarloc
