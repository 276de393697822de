#pragma once
/// @file
/// PLICP — Censi's point-to-line ICP for planar scans (A. Censi, "An ICP variant using a
/// point-to-line metric", ICRA 2008), with a point-to-point variant for comparison and the
/// closed-form covariance of A. Censi, "An accurate closed-form estimate of ICP's covariance",
/// ICRA 2007.
///
/// Frames: `match(reference, sensor, T_ref_sens_guess)` returns T_ref_sens, the pose of the sensor
/// scan's frame in the reference scan's frame (p_ref = T_ref_sens · p_sens). Defaults are the
/// laser_scan_matcher values of Table 4.1 of the paper in ../papers (004): 40 iterations, 0.4 m
/// correspondence distance, 45° / 0.5 m maximum correction, 1e-6 stopping thresholds, 90 % of
/// the correspondences kept.
///
/// Each iteration (Censi 2008, §III–VI):
///  1. project the sensor points with the current estimate;
///  2. for each, find the nearest reference point j1 with the angular-order search of §V (start
///     at the bearing's bin, or one past the previous point's match, walk both ways, stop a
///     direction when ρ·sin Δθ exceeds the best distance, skip runs with the jump tables) and the
///     nearer neighbour j2 of j1: the correspondence is the segment j1–j2;
///  3. drop doubles (several points on one j1: only those within 3× the best survive) and trim
///     to the best `outliers_max_perc` (and to `outliers_adaptive_mult` × the
///     `outliers_adaptive_order` quantile, as csm does);
///  4. minimise Σ (n_kᵀ(R p_k + t − q_k))² exactly: the Lagrange-multiplier solution of §VI
///     (detail/constrained_solver.hpp);
///  5. stop when the step is below ε_xy and ε_θ, or when a set of correspondences repeats (PLICP
///     then cannot move any more: it converges in finitely many steps, §IV).
///
/// Workspace: a PlicpMatcher owns every buffer; after the first match of a given scan size it
/// allocates nothing. Not thread-safe: one matcher per thread.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/geometry/symmetric_eigen.hpp"
#include "lidarloc/scan2d/detail/constrained_solver.hpp"
#include "lidarloc/core/laser_scan.hpp"
#include "lidarloc/scan2d/polar_scan.hpp"

namespace lidarloc {

enum class IcpMetric {
  point_to_line,   ///< Censi's PLICP: distance to the segment's line
  point_to_point,  ///< classic ICP (Besl & McKay): distance to the nearest point
};

/// IRLS weighting of the residuals (an extension; Censi's PLICP is `none`).
enum class RobustKernel { none, huber, cauchy };

struct PlicpParams {
  int max_iterations = 40;                 ///< Table 4.1: max_iterations
  double max_correspondence_dist_m = 0.4;  ///< Table 4.1: max_correspondence_dist
  double max_angular_correction_deg = 45.0;  ///< Table 4.1: limits the search window and the result
  double max_linear_correction_m = 0.5;    ///< Table 4.1: limits the search window and the result
  double epsilon_xy_m = 1e-6;              ///< Table 4.1: stop when the step is below both ε
  double epsilon_theta_rad = 1e-6;         ///< Table 4.1
  double outliers_max_perc = 0.90;         ///< Table 4.1: fraction of correspondences kept
  double outliers_adaptive_order = 0.7;    ///< csm: quantile for the adaptive limit
  double outliers_adaptive_mult = 2.0;     ///< csm: adaptive limit = mult × that quantile (≤ 0: off)
  bool outliers_remove_doubles = true;     ///< csm: several points on one j1 → keep the near ones
  IcpMetric metric = IcpMetric::point_to_line;
  bool use_jump_tables = true;             ///< false: brute-force nearest search (an oracle)
  /// A correspondence whose segment j1–j2 is longer than this is dropped (it spans a depth
  /// discontinuity, not a surface). ≤ 0: no limit (Censi's original).
  double max_segment_length_m = 0.0;
  RobustKernel kernel = RobustKernel::none;
  double kernel_scale_m = 0.05;            ///< Huber threshold / Cauchy scale
  double min_valid_fraction = 0.05;        ///< fail below this fraction of sensor points matched (csm)
  int min_correspondences = 5;             ///< …or below this count
  int sensor_stride = 1;                   ///< use every k-th sensor point (sub-sampling)
  /// Coarse to fine (speed only): first iterate on every k-th sensor point until that problem
  /// converges, then on all of them from its answer with the same convergence test, so the answer
  /// is a full-resolution fixed point. k = min(coarse_stride, points / coarse_min_points); k ≤ 1:
  /// no coarse phase (Censi's PLICP from the guess). The coarse problem must keep enough points
  /// for its answer to be a better start than the guess: on the Intel log (180 beams) coarse
  /// sets of 30–90 points doubled the relation error (docs/algorithms/scan2d.md, "Speed"), so
  /// with the defaults 180-beam scans run without it, 360 beams at k = 3, 1081 at k = 6.
  int coarse_stride = 6;
  int coarse_min_points = 120;
  /// The coarse answer is used only when its translation is well constrained: λ_min / λ_max of
  /// the translation block of its last step's normal matrix (Σ n nᵀ) at least this; otherwise the
  /// full problem starts at the guess (a weakly constrained coarse answer sent one of the 16
  /// benchmark pairs at 1081 beams into a wrong fixed point, 0.18 m off, at k = 4).
  double coarse_min_conditioning = 0.25;
  bool compute_covariance = true;
  double range_sigma_m = 0.01;             ///< range noise σ for the covariance (Censi 2007)

  // Dense scans (docs/algorithms/scan2d.md, "Dense scans"; all off by default, which is Censi's
  // PLICP). They change the problem, not only its cost: see dense_scan() for the measured set.
  /// Density rule for the sensor scan: a point is used only when its bearing is at least this far
  /// [deg] from the last one used (after sensor_stride; an invalid bin does not count, so gaps
  /// are filled by the next valid point). The reference keeps its full resolution. 0: every point.
  double min_point_spacing_deg = 0.0;
  /// Correspondence line: 2 = Censi's segment j1–j2 (the nearer neighbour). An odd k ≥ 3: the
  /// total-least-squares line through j1 and its (k − 1) / 2 nearest valid bins on each side
  /// (a side stops at a depth jump, see normal_max_step_factor); residual and trimming distance
  /// are to that line. Fewer than 3 points gathered: Censi's segment.
  int normal_points = 2;
  /// Depth-jump guard of the k-point fit: a side stops at a step between consecutive reference
  /// points longer than this × (the step from j1 to its nearer neighbour) + 2 cm.
  double normal_max_step_factor = 3.0;
  /// Alternative stop (0: off): also converged when the trimmed mean residual (mean_error_m of
  /// the kept correspondences at the current estimate) decreased by less than this fraction of
  /// its previous value in each of two consecutive iterations (it is flat once PLICP only wanders
  /// between neighbouring correspondence sets).
  double min_relative_error_decrease = 0.0;

  /// The measured option set for dense (≥ 720-beam), noisy scans, chosen by accuracy against
  /// ground truth on simulated pairs (docs/algorithms/scan2d.md, "Dense scans"; figures there and
  /// in docs/benchmarks.md). Table 4.1's six values are unchanged; see dense_scan()'s body for
  /// what it changes.
  static PlicpParams dense_scan();

  Status validate() const {
    auto bad = [](const char* what) { return Status(ErrorCode::invalid_argument, what); };
    if (max_iterations < 1) return bad("PlicpParams.max_iterations must be >= 1");
    if (!(max_correspondence_dist_m > 0)) return bad("PlicpParams.max_correspondence_dist_m must be > 0");
    if (!(max_angular_correction_deg > 0 && max_angular_correction_deg <= 180))
      return bad("PlicpParams.max_angular_correction_deg must be in (0, 180]");
    if (!(max_linear_correction_m > 0)) return bad("PlicpParams.max_linear_correction_m must be > 0");
    if (!(epsilon_xy_m >= 0)) return bad("PlicpParams.epsilon_xy_m must be >= 0");
    if (!(epsilon_theta_rad >= 0)) return bad("PlicpParams.epsilon_theta_rad must be >= 0");
    if (!(outliers_max_perc > 0 && outliers_max_perc <= 1)) return bad("PlicpParams.outliers_max_perc must be in (0, 1]");
    if (!(outliers_adaptive_order > 0 && outliers_adaptive_order <= 1))
      return bad("PlicpParams.outliers_adaptive_order must be in (0, 1]");
    if (!std::isfinite(outliers_adaptive_mult)) return bad("PlicpParams.outliers_adaptive_mult must be finite");
    if (!std::isfinite(max_segment_length_m)) return bad("PlicpParams.max_segment_length_m must be finite");
    if (!(kernel_scale_m > 0)) return bad("PlicpParams.kernel_scale_m must be > 0");
    if (!(min_valid_fraction >= 0 && min_valid_fraction <= 1)) return bad("PlicpParams.min_valid_fraction must be in [0, 1]");
    if (min_correspondences < 3) return bad("PlicpParams.min_correspondences must be >= 3");
    if (sensor_stride < 1) return bad("PlicpParams.sensor_stride must be >= 1");
    if (coarse_stride < 0 || coarse_stride > 64) return bad("PlicpParams.coarse_stride must be in [0, 64]");
    if (coarse_min_points < 1) return bad("PlicpParams.coarse_min_points must be >= 1");
    if (!(coarse_min_conditioning >= 0 && coarse_min_conditioning <= 1))
      return bad("PlicpParams.coarse_min_conditioning must be in [0, 1]");
    if (!(range_sigma_m > 0)) return bad("PlicpParams.range_sigma_m must be > 0");
    if (!(min_point_spacing_deg >= 0 && min_point_spacing_deg <= 90))
      return bad("PlicpParams.min_point_spacing_deg must be in [0, 90]");
    if (!(normal_points == 2 || (normal_points >= 3 && normal_points <= 31 && normal_points % 2 == 1)))
      return bad("PlicpParams.normal_points must be 2 or odd in [3, 31]");
    if (!(normal_max_step_factor > 0 && std::isfinite(normal_max_step_factor)))
      return bad("PlicpParams.normal_max_step_factor must be > 0 and finite");
    if (!(min_relative_error_decrease >= 0 && min_relative_error_decrease < 1))
      return bad("PlicpParams.min_relative_error_decrease must be in [0, 1)");
    return {};
  }
};

/// What the preset changes (docs/algorithms/scan2d.md, "Dense scans": measured on 5 × 16
/// simulated pairs against the truth). Table 4.1's six values, the matcher (Censi's PLICP with
/// its search, doubles and trimming) and the coarse-to-fine phase stay. Three changes of the
/// problem: (a) the sensor scan is thinned to one query point per 0.75° (≈ 360 of a 1081-beam
/// 270° scan, every second bin of a 360-beam 180° scan); the reference keeps every bin; (b) the
/// correspondence line is fitted over j1 ± 4 reference bins instead of the two-point segment,
/// whose normal is mostly noise when the points are ≈ 1 cm apart with 1 cm range noise; (c) the
/// iteration also stops when the trimmed mean residual stops decreasing (relative decrease
/// < 1e-3 in two consecutive iterations), which ends the wandering between neighbouring
/// correspondence sets. Simulated 1081-beam pairs: CPU ≈ 0.25 × the defaults' (≈ 0.28 ms instead
/// of ≈ 1.1 ms), translation error vs truth 1.33 → 1.35 mm mean, 4.3 → 2.7 mm max at 1 cm noise,
/// better at 2 cm and with partial overlap, worse at 0.5 cm (0.55 → 0.70 mm mean). For dense
/// (≥ 720-beam) scans; not validated on real dense logs (real 512-beam Hokuyo pairs: less
/// repeatable than the defaults), and harmful on 180-beam logs (Intel, ACES).
inline PlicpParams PlicpParams::dense_scan() {
  PlicpParams p;
  p.min_point_spacing_deg = 0.75;
  p.normal_points = 9;
  p.min_relative_error_decrease = 1e-3;
  return p;
}

enum class PlicpStatus {
  converged,                ///< the step fell below ε, or the correspondences repeated
  max_iterations,           ///< iteration limit reached; the estimate is the last one (usable)
  too_few_correspondences,  ///< fewer matches than min_valid_fraction / min_correspondences
  correction_exceeded,      ///< the result moved farther from the guess than the max corrections
  solver_failed,            ///< the closed-form step was singular or not finite
  invalid_input,            ///< bad parameters, empty scans or a non-finite guess
};

inline const char* to_string(PlicpStatus s) {
  switch (s) {
    case PlicpStatus::converged: return "converged";
    case PlicpStatus::max_iterations: return "max_iterations";
    case PlicpStatus::too_few_correspondences: return "too_few_correspondences";
    case PlicpStatus::correction_exceeded: return "correction_exceeded";
    case PlicpStatus::solver_failed: return "solver_failed";
    case PlicpStatus::invalid_input: return "invalid_input";
  }
  return "unknown";
}

template <typename Scalar>
struct PlicpResult {
  PlicpStatus status = PlicpStatus::invalid_input;
  const char* reason = "not run";      ///< static text saying why (never allocated)
  Pose2<Scalar> T_ref_sens;            ///< the answer (also set, as last estimate, on failure)
  int iterations = 0;                  ///< full-resolution iterations
  int coarse_iterations = 0;           ///< iterations of the coarse phase (PlicpParams::coarse_stride)
  int valid_correspondences = 0;       ///< kept after trimming, last iteration
  int candidate_correspondences = 0;   ///< found before doubles/trimming, last iteration
  int sensor_points = 0;               ///< valid sensor points considered
  double mean_error_m = 0;             ///< mean distance of the kept correspondences (point-to-line or -point)
  double total_error_m = 0;            ///< their sum (csm's "error")
  /// Covariance of (x, y, yaw) of T_ref_sens [m², m·rad, rad²] by Censi 2007 with range noise
  /// range_sigma_m; zero when not computed. A direction the scans do not constrain (a corridor's
  /// axis) shows as a huge variance there.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  /// Eigenvalues (ascending) of the cost's Hessian ∂²J/∂x²: the information per direction. The
  /// smallest over the largest is a confidence measure (≈ 0: degenerate geometry).
  Eigen::Vector3d hessian_eigenvalues = Eigen::Vector3d::Zero();

  bool ok() const { return status == PlicpStatus::converged || status == PlicpStatus::max_iterations; }
  /// λ_min / λ_max of the translation block of the Hessian: 1 = isotropic, ≈ 0 = slides freely.
  double translation_conditioning = 0;
};

template <typename Scalar = double>
class PlicpMatcher {
 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;

  explicit PlicpMatcher(const PlicpParams& params = {}) : params_(params) {}

  const PlicpParams& params() const { return params_; }
  void set_params(const PlicpParams& p) { params_ = p; }

  /// Matches two LaserScans (converted into the matcher's own PolarScan buffers).
  PlicpResult<Scalar> match(const LaserScan& reference, const LaserScan& sensor,
                            const Pose2<Scalar>& T_ref_sens_guess) {
    PlicpResult<Scalar> res;
    res.T_ref_sens = T_ref_sens_guess;
    Status st = ref_buf_.assign(reference);
    if (st.ok()) st = sens_buf_.assign(sensor);
    if (!st.ok()) return fail_(res, PlicpStatus::invalid_input, "scan metadata invalid (LaserScan::validate)");
    return match(ref_buf_, sens_buf_, T_ref_sens_guess);
  }

  /// Matches prepared scans (keep one PolarScan per keyframe to avoid rebuilding its tables).
  PlicpResult<Scalar> match(const PolarScan<Scalar>& ref, const PolarScan<Scalar>& sens,
                            const Pose2<Scalar>& T_ref_sens_guess) {
    PlicpResult<Scalar> res;
    res.T_ref_sens = T_ref_sens_guess;
    if (!params_.validate().ok()) return fail_(res, PlicpStatus::invalid_input, "parameters invalid (PlicpParams::validate)");
    if (!T_ref_sens_guess.is_finite()) return fail_(res, PlicpStatus::invalid_input, "initial guess not finite");
    if (ref.valid_count() < 3 || sens.valid_count() < 3)
      return fail_(res, PlicpStatus::invalid_input, "a scan has fewer than 3 valid points");
    prepare_(ref, sens);
    res.sensor_points = int(sens_idx_.size());

    // Coarse to fine: iterate on every coarse_stride-th sensor point until that problem
    // converges, then on all of them from its answer. The answer is still a fixed point of the
    // full-resolution iteration (same Table 4.1 convergence test); the coarse phase only buys a
    // start near it for ≈ 1/coarse_stride of the cost per iteration.
    Pose2d x = T_ref_sens_guess.template cast<double>();
    res.coarse_iterations = 0;
    const std::size_t coarse_step = std::min(std::size_t(std::max(1, params_.coarse_stride)),
                                             sens_idx_.size() / std::size_t(params_.coarse_min_points));
    if (coarse_step > 1) {
      set_active_(coarse_step);
      Pose2d xc = x;
      const Phase ph = iterate_(ref, sens, xc, res);
      res.coarse_iterations = ph.iterations;
      // A failed or out-of-bounds coarse phase is ignored: the full problem starts at the guess.
      if (ph.fail == PlicpStatus::converged && within_corrections_(xc, T_ref_sens_guess) &&
          solver_translation_conditioning_() >= params_.coarse_min_conditioning)
        x = xc;
      set_active_(1);
    }
    const Phase ph = iterate_(ref, sens, x, res);
    res.iterations = ph.iterations;
    res.T_ref_sens = x.template cast<Scalar>();
    if (ph.fail != PlicpStatus::converged) return fail_(res, ph.fail, ph.why);
    const bool converged = ph.converged;
    const Pose2d x_new = x;
    res.mean_error_m = mean_error_;
    res.total_error_m = total_error_;
    if (params_.compute_covariance) covariance_(ref, sens, x_new, res);

    if (!within_corrections_(x_new, T_ref_sens_guess))
      return fail_(res, PlicpStatus::correction_exceeded, "result farther from the guess than the max corrections");
    res.status = converged ? PlicpStatus::converged : PlicpStatus::max_iterations;
    res.reason = converged ? "converged" : "iteration limit reached";
    return res;
  }

  /// Index j1 matched to sensor bin i in the last iteration of the last match (−1: none). For
  /// tests and diagnostics.
  int correspondence(std::size_t sensor_bin) const {
    for (std::size_t k = 0; k < sens_idx_.size(); ++k)
      if (sens_idx_[k] == sensor_bin) return corr_[k].valid ? corr_[k].j1 : -1;
    return -1;
  }

  /// Certified correspondences (speed only; on by default): a sensor point whose previous j1 is
  /// provably still the nearest valid reference point of its search window — by the distance
  /// bounds its last search established and how far the point has moved since — keeps j1 without
  /// a search. The search would return the same j1 (it starts there and nothing in the window is
  /// nearer), so every result is bit-identical with it off; off = search every point every
  /// iteration (for tests that compare the two).
  void set_certified_search(bool on) { certify_ = on; }
  /// Correspondence searches run / skipped by certification over the matcher's lifetime.
  struct SearchStats {
    long searched = 0;
    long certified = 0;
  };
  const SearchStats& search_stats() const { return search_stats_; }

 private:
  // One run of the iteration (steps 1–5 above) on the active sensor points from x; x ends as the
  // last estimate (on failure: the one before the failed step). `fail` is `converged` when the
  // run ended normally (converged or at the iteration limit, see `converged`).
  struct Phase {
    int iterations = 0;
    bool converged = false;
    PlicpStatus fail = PlicpStatus::converged;
    const char* why = nullptr;
  };
  Phase iterate_(const PolarScan<Scalar>& ref, const PolarScan<Scalar>& sens, Pose2d& x, PlicpResult<Scalar>& res) {
    Phase ph;
    Pose2d x_old = x;
    Pose2d x_new = x_old;
    int it = 0;
    double prev_err = 0;  // trimmed mean residual of the previous iteration (min_relative_error_decrease)
    int flat_run = 0;     // consecutive iterations without a relative decrease ≥ the threshold
    auto failed = [&](PlicpStatus s, const char* why) {
      ph.iterations = it + 1;
      ph.fail = s;
      ph.why = why;
      x = x_old;
      return ph;
    };
    for (; it < params_.max_iterations; ++it) {
      project_(sens, x_old);
      // Certificates pay only when the points moved little since the last search (late
      // iterations: 1e-5–1e-3 m); after a larger step nearly all would fail and their test costs
      // a mispredicted branch per point. Speed only: a certificate tried or not, the answer is
      // the search's.
      const bool cert = certify_ && it > 0 && last_motion_ < kCertMotionGate;
      if (!params_.use_jump_tables) find_correspondences_brute_(ref);
      else if (ref.circular()) cert ? find_correspondences_jump_<true, true>(ref) : find_correspondences_jump_<true, false>(ref);
      else cert ? find_correspondences_jump_<false, true>(ref) : find_correspondences_jump_<false, false>(ref);
      const int found = count_valid_();
      res.candidate_correspondences = found;
      if (too_few_(found)) return failed(PlicpStatus::too_few_correspondences, "too few correspondences before trimming");
      if (params_.outliers_remove_doubles) kill_doubles_(ref.size());
      trim_(ref);
      const int kept = count_valid_();
      res.valid_correspondences = kept;
      if (too_few_(kept)) return failed(PlicpStatus::too_few_correspondences, "too few correspondences after trimming");
      if (!solve_(ref, sens, x_old, x_new)) return failed(PlicpStatus::solver_failed, "closed-form step singular or not finite");
      const double dxy = std::hypot(x_new.x - x_old.x, x_new.y - x_old.y);
      const double dth = std::abs(angle_diff(x_new.yaw, x_old.yaw));
      last_motion_ = dxy + dth * sens_rho_max_;  // bounds every sensor point's move
      const std::uint64_t h = hash_correspondences_();
      bool repeated = false;
      for (int a = 0; a < it; ++a) repeated = repeated || hashes_[std::size_t(a)] == h;
      hashes_[std::size_t(it)] = h;
      x_old = x_new;
      // The documented alternative stop (off by default): the trimmed cost no longer decreases.
      const bool no_gain = it > 0 && prev_err - mean_error_ < params_.min_relative_error_decrease * prev_err;
      flat_run = no_gain ? flat_run + 1 : 0;
      // Two iterations in a row: after one, the set of kept correspondences can still change
      // while the pose moves (on the real 512-beam Hokuyo pairs of bench_plicp, stopping after one
      // doubled the forward-backward inconsistency; docs/algorithms/scan2d.md, "Dense scans").
      const bool flat = params_.min_relative_error_decrease > 0 && flat_run >= 2;
      prev_err = mean_error_;
      if ((dxy < params_.epsilon_xy_m && dth < params_.epsilon_theta_rad) ||
          (repeated && params_.metric == IcpMetric::point_to_line) || flat) {
        ph.converged = true;
        ++it;
        break;
      }
    }
    ph.iterations = std::min(it, params_.max_iterations);
    x = x_new;
    return ph;
  }

  // λ_min / λ_max of the translation block of the last step's normal matrix (1: isotropic).
  double solver_translation_conditioning_() const {
    const Eigen::Matrix2d A = solver_.M.template topLeftCorner<2, 2>();
    const Eigen::Vector2d ev = symmetric_eigen2<double>(A).values;  // λ1 ≥ λ2
    return ev(0) > 0 ? std::max(0.0, ev(1)) / ev(0) : 0.0;
  }

  bool within_corrections_(const Pose2d& x, const Pose2<Scalar>& guess) const {
    const double lin = std::hypot(x.x - double(guess.x), x.y - double(guess.y));
    const double ang = std::abs(angle_diff(x.yaw, double(guess.yaw)));
    return lin <= params_.max_linear_correction_m && ang <= deg_to_rad(params_.max_angular_correction_deg);
  }

  // Makes every step-th point of the prepared sensor points active (1: all). The buffers were
  // sized for all of them by prepare_, so shrinking and regrowing allocates nothing. Going back
  // to all points, each inherits the warm start (previous j1) of the coarse point before it: it
  // changes only where the search starts, not what it finds.
  void set_active_(std::size_t step) {
    const std::size_t m_prev = sens_idx_.size();
    const std::size_t step_prev = active_step_;
    sens_idx_.clear();
    for (std::size_t k = 0; k < all_idx_.size(); k += step) sens_idx_.push_back(all_idx_[k]);
    const std::size_t m = sens_idx_.size();
    pw_.resize(m);
    corr_.resize(m);
    window_.resize(m);
    weights_.resize(m);
    sort_buf_.resize(m);
    select_buf_.resize(m);
    select_cls_.resize(m);
    if (step == 1 && step_prev > 1) {
      prev_j1_.resize(m);
      for (std::size_t k = m; k-- > 0;) prev_j1_[k] = prev_j1_[std::min(k / step_prev, m_prev - 1)];
    } else {
      prev_j1_.assign(m, -1);
    }
    cert_.assign(m, Cert{});  // (anchors belong to the previous active set)
    have_quantile_hint_ = false;
    active_step_ = step;
  }

  struct Window {  // one sensor point's search window (find_correspondences_jump_, pass 1)
    double rho = 0;
    long start_cell = 0, from = 0, to = 0;
    long range = 0;     // half-width before the clamps (certificates: how far the window may move)
    double seam = 0;    // π − |bearing − centre|: how far the bearing is from its wrap
    double d2 = 0;      // fast certificate: d² to j1
    int fast = 0;       // pass 1 certified it: 1 = no match, 2 = j1 (its window was not needed)
    bool usable = false;
  };

  // Certification anchor of one sensor point (find_correspondences_jump_): at its last search the
  // point was at a = (ax, ay), the search found j1 (at d1) and every other valid reference point
  // of the bins [from, to] (virtual) was at least B away. While the point stays within δ of a,
  // with d1 + 2δ < B (move2 = the square of that δ, less the rounding margin), j1 stays the
  // unique nearest: d(p, j1) ≤ d1 + δ < B − δ ≤ d(p, q) for every other q. ok = false: no
  // anchor (no search yet, or its correspondence was not valid).
  struct Cert {
    double ax = 0, ay = 0;
    double move2 = 0;  // the squared distance from a below which the certificate holds
    double fast2 = -1; // …and below which the window provably stays inside [from, to] and the
                       // search's start at j1v (pass 1 then certifies without the window)
    long from = 0, to = -1;
    long j1v = 0;      // j1's virtual index at the anchor (the search's start while fast2 holds)
    int j1 = -1;       // −1: the search found no point within max_d
    bool ok = false;
  };

  struct LineFit {  // normal_points > 2: one reference bin's fitted line (line_fit_)
    double nx = 0, ny = 0, nq = 0;
    std::uint32_t stamp = 0;  // == fit_stamp_: computed in this match
    long lo = 0;              // the fit's points: count valid bins up from lo
    int count = 0;
    bool ok = false;
  };

  struct Corr {
    int j1 = -1, j2 = -1;
    double dist2 = 0;   // squared distance to j1
    double dist = 0;    // trimmed metric: distance to segment (p2l) or to j1 (p2p)
    double nx = 0, ny = 0;  // p2l: unit normal of the segment j1–j2 (set by trim_, used by solve_)
    double nq = 0;          // normal_points > 2: the line's offset n·q (solve_)
    bool valid = false;
    bool fitted = false;    // normal_points > 2: the line is j1's k-point fit (else the segment)
  };

  PlicpResult<Scalar>& fail_(PlicpResult<Scalar>& r, PlicpStatus s, const char* why) const {
    r.status = s;
    r.reason = why;
    return r;
  }

  bool too_few_(int n) const {
    return n < params_.min_correspondences ||
           double(n) < params_.min_valid_fraction * double(sens_idx_.size());
  }

  void prepare_(const PolarScan<Scalar>& ref, const PolarScan<Scalar>& sens) {
    sens_idx_.clear();
    const std::size_t stride = std::size_t(params_.sensor_stride);
    // Density rule (min_point_spacing_deg): bearings relative to bin 0 (bins are uniform); the
    // tolerance of 1e-3 bin keeps a spacing of exactly m bins from dropping to m + 1 by rounding.
    const double spacing = deg_to_rad(params_.min_point_spacing_deg);
    const double inc = double(sens.angle_increment());
    double last = -std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < sens.size(); k += stride) {
      if (!sens.valid(k)) continue;
      if (spacing > 0) {
        const double b = double(k) * inc;
        if (b < last + spacing - 1e-3 * inc) continue;
        last = b;
      }
      sens_idx_.push_back(k);
    }
    if (params_.normal_points > 2) {
      fits_.resize(ref.size());
      if (++fit_stamp_ == 0) {  // (after 2³² matches) stamps from before would look current
        for (LineFit& f : fits_) f.stamp = 0;
        fit_stamp_ = 1;
      }
    }
    sens_rho_max_ = 0;
    for (const std::size_t k : sens_idx_) sens_rho_max_ = std::max(sens_rho_max_, double(sens.range(k)));
    all_idx_ = sens_idx_;  // (no allocation once its capacity suffices)
    active_step_ = 1;
    const std::size_t m = sens_idx_.size();
    pw_.resize(m);
    corr_.resize(m);
    window_.resize(m);
    prev_j1_.assign(m, -1);
    cert_.assign(m, Cert{});
    sort_buf_.resize(m);
    select_buf_.resize(m);
    select_cls_.resize(m);
    have_quantile_hint_ = false;
    weights_.resize(m);
    best_per_ref_.resize(ref.size());
    cov_cols_.resize(ref.size());
    cov_unit_.resize(ref.size());
    cov_unit_stamp_.resize(ref.size(), 0u);
    cov_col_stamp_.resize(ref.size(), 0u);
    hashes_.resize(std::size_t(params_.max_iterations));
  }

  void project_(const PolarScan<Scalar>& sens, const Pose2d& x) {
    const double c = std::cos(x.yaw), s = std::sin(x.yaw);
    for (std::size_t k = 0; k < sens_idx_.size(); ++k) {
      const auto& p = sens.point(sens_idx_[k]);
      pw_[k] = Eigen::Vector2d(x.x + c * double(p.x()) - s * double(p.y()), x.y + s * double(p.x()) + c * double(p.y()));
    }
  }

  static double dist2_(const Eigen::Vector2d& a, const Vec2& b) {
    const double dx = a.x() - double(b.x()), dy = a.y() - double(b.y());
    return dx * dx + dy * dy;
  }

  // j2: the nearer valid neighbour of j1 (csm); false if none or the segment is too long.
  // (Inlined into the search: GCC at -O2 called it once per matched point.)
#if defined(__GNUC__) || defined(__clang__)
  __attribute__((always_inline))
#endif
  bool pick_j2_(const PolarScan<Scalar>& ref, const Eigen::Vector2d& p, int j1, int& j2) const {
    const long up = ref.next_valid_up(std::size_t(j1));
    const long down = ref.next_valid_down(std::size_t(j1));
    if (up < 0 && down < 0) return false;
    if (up < 0) j2 = int(down);
    else if (down < 0) j2 = int(up);
    else {
      // Which neighbour is nearer is a coin flip: a select, not a branch.
      const double d_up = dist2_(p, ref.point(std::size_t(up))), d_down = dist2_(p, ref.point(std::size_t(down)));
      const bool take_up = d_up < d_down;
      j2 = int(take_up) * int(up) + int(!take_up) * int(down);
    }
    if (params_.max_segment_length_m > 0) {
      const Vec2 d = ref.point(std::size_t(j1)) - ref.point(std::size_t(j2));
      if (double(d.norm()) > params_.max_segment_length_m) return false;
    }
    return true;
  }

  // normal_points > 2: the reference bins of j1's line fit — j1 and up to (k − 1) / 2 valid
  // neighbours on each side; a side stops at a step longer than normal_max_step_factor × the step
  // from j1 to its nearer neighbour + 2 cm (a depth jump: the points beyond lie on another
  // surface). The set is consecutive valid bins: `lo` (the lowest reached) and the count give it
  // back by walking next_valid_up (the covariance does). Squared distances: one square root.
  // The points gathered are left in fit_x_/fit_y_ in ascending bin order (from lo), so line_fit_
  // sums them without walking the bins a second time.
  int fit_bins_(const PolarScan<Scalar>& ref, int j1, long& lo) {
    using V2 = Eigen::Vector2d;
    const auto q = [&](long j) -> V2 { return ref.point(std::size_t(j)).template cast<double>(); };
    lo = j1;
    const long up0 = ref.next_valid_up(std::size_t(j1)), dn0 = ref.next_valid_down(std::size_t(j1));
    double d0sq = std::numeric_limits<double>::infinity();
    const V2 q1 = q(j1);
    if (up0 >= 0) d0sq = (q(up0) - q1).squaredNorm();
    if (dn0 >= 0) d0sq = std::min(d0sq, (q(dn0) - q1).squaredNorm());
    if (!std::isfinite(d0sq)) return 1;
    const double max_step = params_.normal_max_step_factor * std::sqrt(d0sq) + 0.02;
    const double max_step2 = max_step * max_step;
    const int half = (params_.normal_points - 1) / 2;
    int cnt = 1;
    fit_x_[kFitMid] = q1.x();
    fit_y_[kFitMid] = q1.y();
    int n_up = 0, n_dn = 0;
    for (int side = 0; side < 2; ++side) {
      long prev = j1;
      V2 qp = q1;
      for (int i = 0; i < half; ++i) {
        const long nxt = side == 0 ? ref.next_valid_up(std::size_t(prev)) : ref.next_valid_down(std::size_t(prev));
        if (nxt < 0 || nxt == j1) break;
        if (cnt >= int(ref.valid_count())) break;  // a small circular scan: the two sides meet
        const V2 qn = q(nxt);
        if ((qn - qp).squaredNorm() > max_step2) break;
        ++cnt;
        prev = nxt;
        qp = qn;
        const int slot = side == 0 ? kFitMid + ++n_up : kFitMid - ++n_dn;
        fit_x_[slot] = qn.x();
        fit_y_[slot] = qn.y();
        if (side == 1) lo = nxt;
      }
    }
    fit_first_ = kFitMid - n_dn;
    return cnt;
  }

  // j1's total-least-squares line (normal = the eigenvector of the smallest eigenvalue of the
  // points' scatter matrix, through their centroid), computed once per reference bin and match.
  // (Split so that the memoised case, ≈ 4 of 5 calls, inlines into trim_: the call itself was a
  // visible share of a dense-preset match.)
  const LineFit& line_fit_(const PolarScan<Scalar>& ref, int j1) {
    LineFit& f = fits_[std::size_t(j1)];
    if (f.stamp == fit_stamp_) return f;
    return compute_line_fit_(ref, j1, f);
  }
  const LineFit& compute_line_fit_(const PolarScan<Scalar>& ref, int j1, LineFit& f) {
    f.stamp = fit_stamp_;
    f.ok = false;
    long lo = j1;
    const int cnt = fit_bins_(ref, j1, lo);
    if (cnt < 3) return f;
    // Sums about j1 (not the origin): the scatter matrix then loses no digits to the ranges.
    const double ox = double(ref.point(std::size_t(j1)).x()), oy = double(ref.point(std::size_t(j1)).y());
    double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
    for (int a = 0; a < cnt; ++a) {  // (from lo up, the order of the bins: the same sums)
      const double dx = fit_x_[fit_first_ + a] - ox, dy = fit_y_[fit_first_ + a] - oy;
      sx += dx;
      sy += dy;
      sxx += dx * dx;
      sxy += dx * dy;
      syy += dy * dy;
    }
    const double inv_n = 1.0 / cnt;
    const double mx = sx * inv_n, my = sy * inv_n;
    sxx -= sx * mx;
    sxy -= sx * my;
    syy -= sy * my;
    const double lmin = 0.5 * (sxx + syy) - std::sqrt(0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy);
    // Two candidate eigenvectors of [sxx sxy; sxy syy] for λmin; the longer is the stable one.
    const double ax = sxy, ay = lmin - sxx, bx = lmin - syy, by = sxy;
    const double na = ax * ax + ay * ay, nb = bx * bx + by * by;
    const double vx = na >= nb ? ax : bx, vy = na >= nb ? ay : by, nv = std::max(na, nb);
    if (!(nv > 0)) return f;  // isotropic scatter (coincident points): no line
    const double inv = 1.0 / std::sqrt(nv);
    f.nx = vx * inv;
    f.ny = vy * inv;
    f.nq = f.nx * (ox + mx) + f.ny * (oy + my);
    f.lo = lo;
    f.count = cnt;
    f.ok = true;
    return f;
  }

  using Ref = PolarScan<Scalar>;

  // True when every point with a range in [lo, hi] is farther from a point at range ρ than √best:
  // |p − q| ≥ |ρ − |q|| (triangle inequality). The margin (1e-5 relative, ≫ the rounding of
  // float points' norms against their stored ranges) keeps the test exact.
  static bool ranges_beyond_(Scalar lo, Scalar hi, double rho, double best) {
    const double gap = std::max(double(lo) - rho, rho - double(hi)) - 1e-5 * (1.0 + rho);
    return gap > 0 && gap * gap > best;
  }
  // Bin k's range block holds no nearer point: the walk may pass the block.
  static bool skip_block_(const Ref& ref, std::size_t k, double rho, double best) {
    return ranges_beyond_(ref.block_range_min(k), ref.block_range_max(k), rho, best);
  }
  // No block meeting bins [a, b] holds a nearer point: the walk can stop there.
  static bool range_stop_(const Ref& ref, std::size_t a, std::size_t b, double rho, double best) {
    Scalar lo, hi;
    ref.range_bounds(a, b, lo, hi);
    return ranges_beyond_(lo, hi, rho, best);
  }

  // Censi 2008 §V: the search in the reference's angular order, starting where the previous sensor
  // point matched, with the early-stop bound ρ·sin Δθ and the jump tables. `circ` (the scan wraps
  // around) is a template parameter: the wrap tests sit in the innermost loops, and with them
  // compiled out the -O2 build runs as fast as -O3's loop unswitching made it (measured).
  template <bool circ, bool cert>
  void find_correspondences_jump_(const PolarScan<Scalar>& ref) {
    const long n = long(ref.size());
    const double inc = double(ref.angle_increment());
    const double a0 = double(ref.angle_min());
    const double inv_inc = 1.0 / inc;
    const double max_d = params_.max_correspondence_dist_m;
    const double max_d2 = max_d * max_d;
    const double max_ang = deg_to_rad(params_.max_angular_correction_deg);
    // Virtual index → bin. The window spans at most one turn around a start in [−1, n], so one
    // conditional wrap suffices (no integer division in the inner loop).
    auto real = [&](long v) {
      if constexpr (circ) v = v < 0 ? v + n : (v >= n ? v - n : v);
      return std::size_t(v);
    };
    // Pass 1: each point's window (bearing bin and csm's possible_interval). No unpredictable
    // branch, so the divisions and the atan2 polynomial of successive points overlap in the
    // pipeline; inside the search loop below (whose branches mispredict) they stalled it. Same
    // arithmetic as before, so the same windows.
    const double centre = a0 + inc * double(n - 1) / 2.0;
    const double max_d2_pass1 = params_.max_correspondence_dist_m * params_.max_correspondence_dist_m;
    for (std::size_t k = 0; k < sens_idx_.size(); ++k) {
      const Eigen::Vector2d& p = pw_[k];
      Window& w = window_[k];
      if constexpr (cert) {
        // A certificate whose radius also keeps the window inside the certified bins and the
        // search's start at j1 (Cert::fast2) needs no window: decided here, before its arithmetic.
        w.fast = 0;
        const Cert& ce = cert_[k];
        if (ce.ok) {
          const double dx = p.x() - ce.ax, dy = p.y() - ce.ay;
          if (dx * dx + dy * dy < ce.fast2) {
            if (ce.j1 < 0) {
              w.fast = 1;
              continue;
            }
            if (prev_j1_[k] == ce.j1) {
              const double d2 = dist2_(p, ref.point(std::size_t(ce.j1)));
              if (d2 < max_d2_pass1) {
                w.fast = 2;
                w.d2 = d2;
                continue;
              }
            }
          }
        }
      }
      const double rho = p.norm();
      w.rho = rho;
      w.usable = rho > 0;
      if (!w.usable) continue;  // (a predictable branch: such points are rare)
      // Bearing in the reference's unwrapped angular coordinate, near the span (or any turn). Only
      // the start bin and the window depend on it, so a fast atan2 (error < 1e-5 rad) is enough:
      // the stopping bound below is exact geometry.
      double phi = detail::fast_atan2(p.y(), p.x());
      const double off = wrap_angle(phi - centre);
      phi = centre + off;
      w.seam = pi_v<double> - std::abs(off);
      const long start_cell = detail::round_to_long((phi - a0) * inv_inc);
      w.start_cell = start_cell;
      // csm's possible_interval: the bins reachable within the maximum corrections
      // (atan(x) <= x keeps the window conservative without a transcendental call).
      const double delta = max_ang + std::min(0.5 * pi_v<double>, params_.max_linear_correction_m / rho);
      long range = detail::ceil_to_long(delta * inv_inc) + 1;
      w.range = range;
      if constexpr (circ) {
        range = std::min(range, n / 2);
        w.from = start_cell - range;
        w.to = start_cell + range;
      } else {
        w.from = std::max(0L, start_cell - range);
        w.to = std::min(n - 1, start_cell + range);
        w.usable = w.usable && w.from <= w.to;
      }
    }
    // Pass 2: the search, or its answer certified (set_certified_search). A certificate is
    // exact: when the point's last search, at the anchor a, found j1 and showed every other valid
    // point of its window at least B from a, and the point is now δ = |p − a| from there, every
    // other point is at least B − δ from p (triangle inequality). If d(p, j1) < B − δ and the
    // window lies inside the anchor's, j1 is the unique nearest point of the window; the search
    // starts at j1 (the warm start below) and keeps a point only when strictly nearer, so it
    // returns j1 with best = the same dist2_ value. The margins cover rounding (points and
    // bearings are Scalar; float coordinates carry ≈ 6e-8 relative error).
    constexpr double cert_rel = std::is_same<Scalar, float>::value ? 1e-5 : 1e-9;
    constexpr double inf = std::numeric_limits<double>::infinity();
    // A stop's bound ρ·sin Δθ (ρ past 90°) holds beyond the window too, out to Δθ = π: a walk
    // that stopped covers half a turn from the bearing's bin, less two bins for the bearing's
    // rounding and the points' offsets within their bins (the window of a later iteration may
    // then shift without losing the certificate). A walk that reached the window's end covers
    // the window only.
    const long half_turn = std::max(0L, long(std::floor(pi_v<double> * inv_inc)) - 2);
    long last_best = 0;  // virtual index of the previous point's j1
    bool have_last = false;
    for (std::size_t k = 0; k < sens_idx_.size(); ++k) {
      Corr& c = corr_[k];
      c.valid = false;
      const Window& w = window_[k];
      if constexpr (cert) {
        if (w.fast == 1) {
          ++search_stats_.certified;
          continue;
        }
        if (w.fast == 2) {
          // (pass 1's certificate: the search would start at j1's virtual index and return it)
          ++search_stats_.certified;
          const Cert& ce = cert_[k];
          int j2 = -1;
          if (!pick_j2_(ref, pw_[k], ce.j1, j2)) continue;  // (never: it depends on j1 only)
          last_best = ce.j1v;
          have_last = true;
          c.j1 = ce.j1;
          c.j2 = j2;
          c.dist2 = w.d2;
          c.valid = true;
          continue;
        }
      }
      if (!w.usable) continue;
      const Eigen::Vector2d& p = pw_[k];
      const double rho = w.rho;
      const long start_cell = w.start_cell, from = w.from, to = w.to;
      // Start where this point matched in the previous iteration (the pose moved little, so the
      // best is found at once and both directions stop after a step), else one past the previous
      // point's match (csm's last_best), else at the bearing's bin. The start changes only the
      // work, not the answer: the stopping bound and the jumps apply beyond start_cell.
      long start = start_cell;
      if (prev_j1_[k] >= 0 || have_last) {
        long lb = prev_j1_[k] >= 0 ? prev_j1_[k] : last_best + 1;
        if constexpr (circ) lb += n * detail::round_to_long(double(start_cell - lb) / double(n));
        start = lb;
      }
      start = std::min(std::max(start, from), to);
      long j1 = std::numeric_limits<long>::min();
      double best = max_d2;
      Cert& ce = cert_[k];
      bool certified = false;
      if (!cert) {
      } else if (ce.ok && from >= ce.from && to <= ce.to && ce.j1 < 0) {
        // The last search found nothing within max_d: if every point is still at least max_d
        // away, this one finds nothing either (whatever its start).
        const double dx = p.x() - ce.ax, dy = p.y() - ce.ay;
        if (dx * dx + dy * dy < ce.move2) {
          ++search_stats_.certified;
          continue;
        }
      } else if (ce.ok && prev_j1_[k] == ce.j1 && from >= ce.from && to <= ce.to && long(real(start)) == ce.j1) {
        const double d2 = dist2_(p, ref.point(std::size_t(ce.j1)));
        if (d2 < max_d2) {
          const double dx = p.x() - ce.ax, dy = p.y() - ce.ay;
          if (dx * dx + dy * dy < ce.move2) {
            certified = true;
            best = d2;
            j1 = start;
          }
        }
      }
      // The certificate of this search: sec2 = the smallest d² of the visited points other than
      // the best (capped at max_d2: a lower bound is all that is needed), lb = a lower bound on
      // the distance of every point of the window passed without a visit: beyond a stop, ρ·sin Δθ
      // (or ρ); inside a jump, see jump_bound_; a range skip gives up (lb = 0, rare).
      double sec2 = inf, lb = inf;
      long cover_from = from, cover_to = to;  // the bins the certificate speaks for
      if (!certified) {
        // One direction after the other (csm alternates them to find a good bound early; with the
        // warm start the best is usually the first point visited, and the alternation's
        // data-dependent branches cost more than they save). The answer does not depend on the
        // order: the bound ρ·sin Δθ holds for every point beyond, whatever its range, and the jumps
        // do not depend on the best distance.
        //
        // Long walks (a start far from the bearing's bin: the near side has no bound; points so
        // near the sensor that ρ·sin Δθ ≤ ρ stays below √best; points with no match, which walk
        // until the bound reaches the maximum distance) get exact skips by range once they have
        // visited long_walk bins: a block of range_block bins (or the rest of the window) none of
        // whose ranges lies within √best of ρ holds no nearer point (|p − q| ≥ |ρ − |q||), so the
        // walk passes it. Shorter walks — nearly all — do not pay for the test.
        constexpr int long_walk = 16;
        int steps = 0;
        for (long down = start; down >= from;) {
          const std::size_t j = real(down);
          if (!ref.valid(j)) { --down; continue; }
          const double d2 = dist2_(p, ref.point(j));
          if constexpr (cert) {
            if (d2 < best) { sec2 = std::min(sec2, best); best = d2; j1 = down; }
            else sec2 = std::min(sec2, d2);
          } else {
            if (d2 < best) { best = d2; j1 = down; }
          }
          if (down < start_cell) {
            // Every point further down is at least ρ·sin Δθ away (ρ when Δθ > 90°): the cross and
            // dot products of p with the bin's bearing give it without trigonometry.
            const auto& u = ref.direction(j);
            const double dot = double(u.x()) * p.x() + double(u.y()) * p.y();
            const double min_d = dot < 0 ? rho : double(u.x()) * p.y() - double(u.y()) * p.x();
            if (min_d > 0 && min_d * min_d > best) {
              if constexpr (cert) {
                lb = std::min(lb, circ || down >= 1 ? std::max(min_d, beyond_bound_(ref, real(down - 1), p, rho, false)) : inf);
                cover_from = start_cell - half_turn;
              }
              break;
            }
            const double rj = double(ref.range(j));
            const int jump = rj < rho ? ref.down_bigger(j) : ref.down_smaller(j);
            // (selects, not branches: whether a jump passes points is a coin flip)
            if constexpr (cert) {
              const double jb = jump_bound_(min_d, dot, rj, rho, d2);
              lb = std::min(lb, jump < -1 ? jb : inf);
            }
            down += jump;
          } else {
            --down;
          }
          if constexpr (!circ) {
            if (++steps > long_walk && down >= from) {
              if (range_stop_(ref, std::size_t(from), std::size_t(down), rho, best)) {
                if constexpr (cert) lb = std::min(lb, range_gap_(ref, std::size_t(from), std::size_t(down), rho));
                break;
              }
              // Pass the rest of down's block, but not start_cell from above: the bound and the
              // jumps start below it, so the walk must reach start_cell − 1 as before.
              if (skip_block_(ref, std::size_t(down), rho, best)) {
                if constexpr (cert) lb = std::min(lb, range_gap_(ref, std::size_t(down), std::size_t(down), rho));
                const long block_lo = long(std::size_t(down) / Ref::range_block * Ref::range_block);
                down = (down >= start_cell ? std::max(block_lo, start_cell) : block_lo) - 1;
              }
            }
          }
        }
        steps = 0;
        for (long up = start + 1; up <= to;) {
          const std::size_t j = real(up);
          if (!ref.valid(j)) { ++up; continue; }
          const double d2 = dist2_(p, ref.point(j));
          if constexpr (cert) {
            if (d2 < best) { sec2 = std::min(sec2, best); best = d2; j1 = up; }
            else sec2 = std::min(sec2, d2);
          } else {
            if (d2 < best) { best = d2; j1 = up; }
          }
          if (up > start_cell) {
            const auto& u = ref.direction(j);
            const double dot = double(u.x()) * p.x() + double(u.y()) * p.y();
            const double min_d = dot < 0 ? rho : double(u.y()) * p.x() - double(u.x()) * p.y();
            if (min_d > 0 && min_d * min_d > best) {
              if constexpr (cert) {
                lb = std::min(lb, circ || up + 1 < n ? std::max(min_d, beyond_bound_(ref, real(up + 1), p, rho, true)) : inf);
                cover_to = start_cell + half_turn;
              }
              break;
            }
            const double rj = double(ref.range(j));
            const int jump = rj < rho ? ref.up_bigger(j) : ref.up_smaller(j);
            if constexpr (cert) {
              const double jb = jump_bound_(min_d, dot, rj, rho, d2);
              lb = std::min(lb, jump > 1 ? jb : inf);
            }
            up += jump;
          } else {
            ++up;
          }
          if constexpr (!circ) {
            if (++steps > long_walk && up <= to) {
              if (range_stop_(ref, std::size_t(up), std::size_t(to), rho, best)) {
                if constexpr (cert) lb = std::min(lb, range_gap_(ref, std::size_t(up), std::size_t(to), rho));
                break;
              }
              if (skip_block_(ref, std::size_t(up), rho, best)) {
                if constexpr (cert) lb = std::min(lb, range_gap_(ref, std::size_t(up), std::size_t(up), rho));
                const long block_hi = long(std::size_t(up) / Ref::range_block * Ref::range_block + Ref::range_block - 1);
                up = (up <= start_cell ? std::min(block_hi, start_cell) : block_hi) + 1;
              }
            }
          }
        }
        ++search_stats_.searched;
      } else {
        ++search_stats_.certified;
      }
      if constexpr (cert) ce.ok = false;
      if (j1 == std::numeric_limits<long>::min()) {
        if constexpr (!cert) continue;
        // (certified points always have a j1) An anchor for "nothing within max_d".
        ce.ax = p.x();
        ce.ay = p.y();
        ce.move2 = move2_(std::min(std::sqrt(sec2), lb), max_d, rho, cert_rel, false);
        ce.from = cover_from;
        ce.to = cover_to;
        ce.fast2 = fast2_<circ>(w, cover_from, cover_to, 0, false, n, inv_inc, ce.move2);
        ce.j1 = -1;
        ce.ok = true;
        continue;
      }
      const int j1r = int(real(j1));
      if (!circ && (j1r == 0 || j1r == n - 1)) continue;  // csm: the ends have one-sided lines
      int j2 = -1;
      if (!pick_j2_(ref, p, j1r, j2)) continue;
      last_best = j1;
      have_last = true;
      prev_j1_[k] = long(j1r);
      c.j1 = j1r;
      c.j2 = j2;
      c.dist2 = best;
      c.valid = true;
      if constexpr (!cert) {
      } else if (certified) {
        ce.ok = true;  // the anchor stays
      } else {
        ce.ax = p.x();
        ce.ay = p.y();
        ce.move2 = move2_(std::min(std::sqrt(sec2), lb), std::sqrt(best), rho, cert_rel, true);
        ce.from = cover_from;
        ce.to = cover_to;
        ce.fast2 = fast2_<circ>(w, cover_from, cover_to, j1, true, n, inv_inc, ce.move2);
        ce.j1v = j1;
        ce.j1 = j1r;
        ce.ok = true;
      }
    }
  }

  // Lower bound on the distance from p to every point a jump from bin j passes (their ranges are
  // all ≤ r_j when r_j < ρ, ≥ r_j otherwise, and their bearings lie beyond j's, Δθ ≥ Δθ_j). With
  // d² = ρ² + r² − 2ρr cos Δθ, nondecreasing in Δθ on [0, π]: for r ≥ r_j ≥ ρ (also increasing
  // in r) the nearest such place is q_j itself; for r ≤ r_j < ρ it is q_j when ρ cos Δθ_j ≥ r_j,
  // else the foot of p on j's ray (ρ sin Δθ_j, or ρ past 90°). When the bound of the walk is not
  // positive (j is not yet beyond p's bearing): the ranges alone, |ρ − r_j|.
  static double jump_bound_(double min_d, double dot, double rj, double rho, double d2) {
    const double d = std::sqrt(d2), gap = std::abs(rho - rj);
    const double on_ray = (int(rj >= rho) | int(dot >= rj)) ? d : min_d;
    return min_d > 0 ? on_ray : gap;
  }

  // The walk's stop bound (ρ·sin Δθ, ρ past 90°) of the first bin beyond the stop (`up`: the
  // direction), valid for every point from that bin on (bearings are monotone in the bin index;
  // an invalid bin has its nominal bearing); ≤ 0 (no bound) when that bin is not beyond p's
  // bearing. Only for the certificate: the walk itself stops as before.
  static double beyond_bound_(const Ref& ref, std::size_t j, const Eigen::Vector2d& p, double rho, bool up) {
    const auto& u = ref.direction(j);
    const double dot = double(u.x()) * p.x() + double(u.y()) * p.y();
    const double cross = up ? double(u.y()) * p.x() - double(u.x()) * p.y() : double(u.x()) * p.y() - double(u.y()) * p.x();
    return dot < 0 ? rho : cross;
  }

  // Pass 1's certificate radius (Cert::fast2): δ small enough that, without computing the new
  // window, it provably lies inside the certified bins [cover_from, cover_to] and (found) still
  // holds j1v, and (circular) the warm start still maps j1 to j1v. From the anchor's window w:
  // the bearing moves by ≤ asin(δ/ρ) ≤ (π/2)·δ/ρ (+ 2e-5 for the fast atan2 at both ends;
  // the wrap at centre ± π is excluded by w.seam), so the start bin by ≤ that / inc + 1; the
  // half-width ceil((max_ang + min(π/2, lin/ρ)) / inc) + 1 by ≤ lin·δ / (ρ(ρ − δ)) / inc + 1
  // ≤ 2·lin·δ/ρ² / inc + 1 for δ ≤ ρ/2. One more bin for safety. −1: none.
  template <bool circ>
  double fast2_(const Window& w, long cover_from, long cover_to, long j1v, bool found, long n, double inv_inc,
                double move2) const {
    if (!(move2 > 0)) return -1.0;
    constexpr double inf = std::numeric_limits<double>::infinity();
    const long sc = w.start_cell, R = w.range;
    // Bins between the unclamped window and the certified bins on each side; a walk that ended
    // at the window's end leaves none, unless that end is the scan's (a clamped linear window).
    auto slack = [&](bool lo) -> double {
      if (lo) {
        if (cover_from != w.from) return double((sc - R) - cover_from);
        return (!circ && sc - R <= 0) ? inf : 0.0;
      }
      if (cover_to != w.to) return double(cover_to - (sc + R));
      return (!circ && sc + R >= n - 1) ? inf : 0.0;
    };
    double bins = std::min(slack(true), slack(false));
    if (found) bins = std::min(bins, double(std::min(j1v - w.from, w.to - j1v)));
    const double rho = w.rho, lin = params_.max_linear_correction_m;
    const double half_pi = 0.5 * pi_v<double>;
    const double per_m = (half_pi / rho + 2.0 * lin / (rho * rho)) * inv_inc;  // bins per metre
    const double fixed = 3.0 + 2e-5 * inv_inc;
    double d = std::isinf(bins) ? inf : (bins - fixed) / per_m;
    d = std::min(d, 0.5 * rho);
    d = std::min(d, (w.seam - 2e-5 - 1e-6) * rho / half_pi);
    if (circ && found) {
      // |start bin − j1v| < n/2: the warm start's turn (round((sc − j1) / n)) is unchanged.
      const double room = double(n / 2 - 1 - std::abs(sc - j1v)) - 1.0 - 2e-5 * inv_inc;
      d = std::min(d, room / inv_inc * rho / half_pi);
    }
    if (!(d > 0)) return -1.0;
    return std::min(move2, d * d * (1 - 1e-9));
  }

  // The certificate's radius: the point may move δ with d1 + 2δ < B (found a j1 at d1) or
  // max_d + δ < B (found none: every point stays beyond max_d), less a margin for rounding.
  static double move2_(double bound, double d1, double rho, double rel, bool found) {
    const double b = bound * (1 - 1e-9) - rel * (1 + rho) - 1e-12;
    const double delta = found ? 0.5 * (b - d1 * (1 + 1e-9)) : b - d1 * (1 + 1e-9);
    return delta > 0 ? delta * delta * (1 - 1e-9) : -1.0;
  }

  // Lower bound on the distance from a point at range ρ to every valid point of the blocks meeting
  // bins [a, b] (as ranges_beyond_, with its margin); ≤ 0: none.
  static double range_gap_(const Ref& ref, std::size_t a, std::size_t b, double rho) {
    Scalar lo, hi;
    ref.range_bounds(a, b, lo, hi);
    return std::max(double(lo) - rho, rho - double(hi)) - 1e-5 * (1.0 + rho);
  }

  void find_correspondences_brute_(const PolarScan<Scalar>& ref) {
    const double max_d2 = params_.max_correspondence_dist_m * params_.max_correspondence_dist_m;
    const long n = long(ref.size());
    for (std::size_t k = 0; k < sens_idx_.size(); ++k) {
      Corr& c = corr_[k];
      c.valid = false;
      double best = max_d2;
      long j1 = -1;
      for (long j = 0; j < n; ++j) {
        if (!ref.valid(std::size_t(j))) continue;
        const double d2 = dist2_(pw_[k], ref.point(std::size_t(j)));
        if (d2 < best) { best = d2; j1 = j; }
      }
      if (j1 < 0) continue;
      if (!ref.circular() && (j1 == 0 || j1 == n - 1)) continue;
      int j2 = -1;
      if (!pick_j2_(ref, pw_[k], int(j1), j2)) continue;
      c.j1 = int(j1);
      c.j2 = j2;
      c.dist2 = best;
      c.valid = true;
    }
  }

  int count_valid_() const {
    int n = 0;
    for (const Corr& c : corr_) n += c.valid ? 1 : 0;
    return n;
  }

  void kill_doubles_(std::size_t ref_size) {
    std::fill(best_per_ref_.begin(), best_per_ref_.begin() + long(ref_size), std::numeric_limits<double>::infinity());
    for (const Corr& c : corr_)
      if (c.valid) best_per_ref_[std::size_t(c.j1)] = std::min(best_per_ref_[std::size_t(c.j1)], c.dist2);
    for (Corr& c : corr_)
      if (c.valid && c.dist2 > 9.0 * best_per_ref_[std::size_t(c.j1)]) c.valid = false;  // csm: threshold 3
  }

  void trim_(const PolarScan<Scalar>& ref) {
    std::size_t m = 0;
    for (std::size_t k = 0; k < corr_.size(); ++k) {
      Corr& c = corr_[k];
      if (!c.valid) continue;
      c.fitted = false;
      if (params_.metric == IcpMetric::point_to_line && params_.normal_points > 2) {
        const LineFit& f = line_fit_(ref, c.j1);
        if (f.ok) {
          c.fitted = true;
          c.nx = f.nx;
          c.ny = f.ny;
          c.nq = f.nq;
          c.dist = std::abs(f.nx * pw_[k].x() + f.ny * pw_[k].y() - f.nq);
          sort_buf_[m++] = c.dist;
          continue;
        }
      }
      if (params_.metric == IcpMetric::point_to_line) {
        // Distance to the segment through its unit normal, which solve_ reuses: one square root
        // per correspondence instead of three (the endpoint case needs a second one).
        const Eigen::Vector2d a = ref.point(std::size_t(c.j1)).template cast<double>();
        const Eigen::Vector2d ab = ref.point(std::size_t(c.j2)).template cast<double>() - a;
        const Eigen::Vector2d ap = pw_[k] - a;
        const double l2 = ab.squaredNorm();
        if (l2 > 0) {
          const double inv_l = 1.0 / std::sqrt(l2);
          c.nx = -ab.y() * inv_l;
          c.ny = ab.x() * inv_l;
          const double u = ap.dot(ab);
          if (u <= 0) c.dist = ap.norm();
          else if (u >= l2) c.dist = (ap - ab).norm();
          else c.dist = std::abs(c.nx * ap.x() + c.ny * ap.y());
        } else {
          c.nx = c.ny = 0;  // a degenerate segment contributes a zero row (as normalized() gave)
          c.dist = ap.norm();
        }
        if (params_.normal_points > 2) c.nq = c.nx * a.x() + c.ny * a.y();
      } else {
        c.dist = std::sqrt(c.dist2);
      }
      sort_buf_[m++] = c.dist;
    }
    if (m == 0) return;
    // Two limits (csm's kill_outliers_trim): the outliers_max_perc quantile and an adaptive one.
    // The lower quantile is selected first; the higher one then only needs the part above it.
    const auto order = std::size_t(std::min<double>(double(m - 1), std::floor(double(m) * params_.outliers_max_perc)));
    double limit;
    if (params_.outliers_adaptive_mult > 0) {
      const auto order2 = std::size_t(std::min<double>(double(m - 1), std::floor(double(m) * params_.outliers_adaptive_order)));
      const std::size_t lo = std::min(order, order2), hi = std::max(order, order2);
      double q_lo, q_hi;
      select_two_(m, lo, hi, q_lo, q_hi);
      const double q_perc = order <= order2 ? q_lo : q_hi, q_adapt = order <= order2 ? q_hi : q_lo;
      limit = std::min(q_perc, params_.outliers_adaptive_mult * q_adapt);
    } else {
      double q;
      select_two_(m, order, order, q, q);
      limit = q;
    }
    total_error_ = 0;
    int kept = 0;
    for (std::size_t k = 0; k < corr_.size(); ++k) {
      Corr& c = corr_[k];
      if (!c.valid) continue;
      if (c.dist > limit) {
        c.valid = false;
        continue;
      }
      total_error_ += c.dist;
      ++kept;
      double w = 1.0;
      if (params_.kernel == RobustKernel::huber) w = c.dist <= params_.kernel_scale_m ? 1.0 : params_.kernel_scale_m / c.dist;
      else if (params_.kernel == RobustKernel::cauchy) w = 1.0 / (1.0 + (c.dist / params_.kernel_scale_m) * (c.dist / params_.kernel_scale_m));
      weights_[k] = w;
    }
    mean_error_ = kept ? total_error_ / kept : 0.0;
  }

  // The values of ranks lo ≤ hi among sort_buf_[0, m) (what std::nth_element gives: exact, any
  // hint). The trimming quantiles move little from one iteration to the next, so a bracket of
  // ±3 % around each of the last ones (merged when they overlap) splits the values into five
  // classes — below, around q_lo, between, around q_hi, above — in one branch-free counting pass
  // and one scatter, and nth_element then runs on the class holding each rank: a few dozen
  // values instead of all of them (nth_element's comparisons mispredict about every other
  // time). A rank outside its bracket is still found exactly, in the larger class it fell in.
  void select_two_(std::size_t m, std::size_t lo, std::size_t hi, double& q_lo, double& q_hi) {
    double* const buf = sort_buf_.data();
    if (!have_quantile_hint_) {
      std::nth_element(buf, buf + lo, buf + m);
      q_lo = buf[lo];  // the second selection may move it
      std::nth_element(buf + lo, buf + hi, buf + m);
      q_hi = buf[hi];
    } else {
      // Class bounds e[0] ≤ … ≤ e[3]: class c holds e[c−1] ≤ x < e[c] (e[−1] = −∞, e[4] = +∞).
      double e[4] = {0.97 * hint_lo_, 1.03 * hint_lo_, 0.97 * hint_hi_, 1.03 * hint_hi_};
      if (e[2] < e[1]) e[2] = e[1];  // overlapping brackets: an empty middle class
      std::size_t cnt[5] = {0, 0, 0, 0, 0};
      for (std::size_t i = 0; i < m; ++i) {
        const double x = buf[i];
        const std::size_t c = std::size_t(x >= e[0]) + std::size_t(x >= e[1]) + std::size_t(x >= e[2]) + std::size_t(x >= e[3]);
        select_cls_[i] = std::uint8_t(c);
        ++cnt[c];
      }
      std::size_t beg[6];
      beg[0] = 0;
      for (int c = 0; c < 5; ++c) beg[c + 1] = beg[c] + cnt[c];
      std::size_t pos[5] = {beg[0], beg[1], beg[2], beg[3], beg[4]};
      double* const out = select_buf_.data();
      for (std::size_t i = 0; i < m; ++i) out[pos[select_cls_[i]]++] = buf[i];
      auto cls = [&](std::size_t r) {
        int c = 0;
        while (r >= beg[c + 1]) ++c;
        return c;
      };
      const int cl = cls(lo), ch = cls(hi);
      std::nth_element(out + beg[cl], out + lo, out + beg[cl + 1]);
      q_lo = out[lo];
      // Everything in lo's class below position lo is ≤ q_lo, so hi (≥ lo) is found from lo on.
      const std::size_t hb = beg[ch] > lo ? beg[ch] : lo;
      std::nth_element(out + hb, out + hi, out + beg[ch + 1]);
      q_hi = out[hi];
    }
    hint_lo_ = q_lo;
    hint_hi_ = q_hi;
    have_quantile_hint_ = true;
  }

  bool solve_(const PolarScan<Scalar>& ref, const PolarScan<Scalar>& sens, const Pose2d& x_old, Pose2d& x_new) {
    solver_.clear();
    using Vec4 = detail::ConstrainedSolver4::Vec4;
    for (std::size_t k = 0; k < corr_.size(); ++k) {
      const Corr& c = corr_[k];
      if (!c.valid) continue;
      const Eigen::Vector2d p = sens.point(sens_idx_[k]).template cast<double>();
      const Eigen::Vector2d q1 = ref.point(std::size_t(c.j1)).template cast<double>();
      const double w = weights_[k];
      if (params_.metric == IcpMetric::point_to_line) {
        const Eigen::Vector2d nn(c.nx, c.ny);  // unit normal of j1–j2 (Censi 2008 eq. 3: C_k = n nᵀ), from trim_
        // Residual nᵀ(R p + t − q1) = aᵀx − nᵀq1 with x = (t_x, t_y, cos θ, sin θ).
        // (normal_points > 2: the line's offset n·q, q on the fitted line; k = 2 as before.)
        solver_.add_row(Vec4(nn.x(), nn.y(), nn.x() * p.x() + nn.y() * p.y(), nn.y() * p.x() - nn.x() * p.y()),
                        params_.normal_points > 2 ? c.nq : nn.dot(q1), w);
      } else {
        solver_.add_row(Vec4(1, 0, p.x(), -p.y()), q1.x(), w);
        solver_.add_row(Vec4(0, 1, p.y(), p.x()), q1.y(), w);
      }
    }
    // A weak prior on the translation at the current estimate keeps the step defined when the
    // scene constrains only one translation direction (a corridor): there the estimate stays put
    // instead of sliding, and the covariance reports the missing information.
    const double prior = 1e-9 * std::max(1.0, solver_.weight_sum);
    solver_.add_row(Vec4(1, 0, 0, 0), x_old.x, prior);
    solver_.add_row(Vec4(0, 1, 0, 0), x_old.y, prior);
    double tx, ty, th;
    if (!solver_.solve(tx, ty, th)) return false;
    x_new = Pose2d(tx, ty, th);
    return true;
  }

  std::uint64_t hash_correspondences_() const {
    std::uint64_t h = 1469598103934665603ULL;  // FNV-1a over (j1, j2) of the kept set
    for (const Corr& c : corr_) {
      const std::uint64_t v = c.valid ? (std::uint64_t(std::uint32_t(c.j1)) << 32 | std::uint32_t(c.j2)) : ~0ULL;
      h = (h ^ v) * 1099511628211ULL;
    }
    return h;
  }

  // D += u vᵀ inline, with Eigen's outer-product arithmetic (D(i, j) += v_j · u_i, u evaluated
  // once), so the same bits; GCC at -O2 called Eigen's product kernel out of line per update.
#if defined(__GNUC__) || defined(__clang__)
  __attribute__((always_inline))
#endif
  static void add_outer_(Eigen::Matrix3d& D, const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
    D.col(0) += v(0) * u;
    D.col(1) += v(1) * u;
    D.col(2) += v(2) * u;
  }

  // Censi 2007: cov(x) ≈ (∂²J/∂x²)⁻¹ (∂²J/∂z∂x) Σ_z (∂²J/∂z∂x)ᵀ (∂²J/∂x²)⁻¹, z = the ranges of both
  // scans, Σ_z = σ² I. Derivatives in closed form for J = Σ w d_k², d_k the point-to-line (or
  // point-to-point) residual; a reference range used by several correspondences gets one column.
  void covariance_(const PolarScan<Scalar>& ref, const PolarScan<Scalar>& sens, const Pose2d& x,
                   PlicpResult<Scalar>& res) {
    using V3 = Eigen::Vector3d;
    const double c = std::cos(x.yaw), s = std::sin(x.yaw);
    const Eigen::Vector2d t(x.x, x.y);
    auto rot = [&](const Eigen::Vector2d& v) { return Eigen::Vector2d(c * v.x() - s * v.y(), s * v.x() + c * v.y()); };
    auto rot_d = [&](const Eigen::Vector2d& v) { return Eigen::Vector2d(-s * v.x() - c * v.y(), c * v.x() - s * v.y()); };
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d G = Eigen::Matrix3d::Zero();  // Σ_z g_z g_zᵀ
    const bool fitted_lines = params_.metric == IcpMetric::point_to_line && params_.normal_points > 2;
    // Per match: each reference bin's unit bearing q/|q| (the same expression as before, so the
    // same bits) computed once — a fitted line's bins recurred in up to k correspondences, each
    // paying a square root and two divisions — and, with fitted lines, the columns touched
    // (the others are zero: they added +0 to every entry of G, which is never −0, so skipping
    // them leaves G's bits as they were).
    if (++cov_stamp_ == 0) {  // (after 2³² matches) stamps from before would look current
      std::fill(cov_unit_stamp_.begin(), cov_unit_stamp_.end(), 0u);
      std::fill(cov_col_stamp_.begin(), cov_col_stamp_.end(), 0u);
      cov_stamp_ = 1;
    }
    auto unit = [&](std::size_t j) -> const Eigen::Vector2d& {
      if (cov_unit_stamp_[j] != cov_stamp_) {
        const Eigen::Vector2d q = ref.point(j).template cast<double>();
        cov_unit_[j] = q / q.norm();
        cov_unit_stamp_[j] = cov_stamp_;
      }
      return cov_unit_[j];
    };
    auto column = [&](std::size_t j) -> V3& {
      if (fitted_lines && cov_col_stamp_[j] != cov_stamp_) {
        cov_cols_[j].setZero();
        cov_col_stamp_[j] = cov_stamp_;
      }
      return cov_cols_[j];
    };
    if (!fitted_lines) {  // (fitted lines zero their columns on first touch: column())
      for (std::size_t k = 0; k < corr_.size(); ++k) {
        const Corr& cr = corr_[k];
        if (cr.valid) {
          cov_cols_[std::size_t(cr.j1)].setZero();
          cov_cols_[std::size_t(cr.j2)].setZero();
        }
      }
    }
    for (std::size_t k = 0; k < corr_.size(); ++k) {
      const Corr& cr = corr_[k];
      if (!cr.valid) continue;
      const double w = weights_[k];
      const std::size_t bi = sens_idx_[k];
      const Eigen::Vector2d p = sens.point(bi).template cast<double>();
      const Eigen::Vector2d vi = p / double(sens.range(bi));
      const Eigen::Vector2d q1 = ref.point(std::size_t(cr.j1)).template cast<double>();
      const Eigen::Vector2d& v1 = unit(std::size_t(cr.j1));
      const Eigen::Vector2d Rp = rot(p), Rdp = rot_d(p);
      if (cr.fitted) {
        // k-point line n·x = nq: the same H and sensor-range terms with d = n·(Rp + t) − nq. A
        // reference range ρ_j of the fit moves the centroid by v_j / count (∂d/∂ρ_j = −n·v_j /
        // count); the normal's own derivative (O(1 / (count · span)) smaller) is neglected.
        const Eigen::Vector2d nn(cr.nx, cr.ny);
        const double d = nn.dot(Rp + t) - cr.nq;
        const V3 grad(nn.x(), nn.y(), nn.dot(Rdp));
        add_outer_(H, 2.0 * w * grad, grad);
        H(2, 2) += 2.0 * w * d * nn.dot(-Rp);
        const V3 gi = 2.0 * w * (nn.dot(rot(vi)) * grad + d * V3(0, 0, nn.dot(rot_d(vi))));
        add_outer_(G, gi, gi);
        const LineFit& f = fits_[std::size_t(cr.j1)];  // (computed by trim_ in this match)
        long j = f.lo;
        for (int a = 0; a < f.count; ++a) {
          column(std::size_t(j)) += 2.0 * w * (-nn.dot(unit(std::size_t(j))) / double(f.count)) * grad;
          j = ref.next_valid_up(std::size_t(j));
        }
      } else if (params_.metric == IcpMetric::point_to_line) {
        const Eigen::Vector2d q2 = ref.point(std::size_t(cr.j2)).template cast<double>();
        const Eigen::Vector2d& v2 = unit(std::size_t(cr.j2));
        const Eigen::Vector2d u = q2 - q1;
        const double L = u.norm();
        const Eigen::Vector2d uh = u / L;
        const Eigen::Vector2d nn(-uh.y(), uh.x());
        const Eigen::Vector2d e = Rp + t - q1;
        const double d = nn.dot(e);
        const V3 grad(nn.x(), nn.y(), nn.dot(Rdp));
        add_outer_(H, 2.0 * w * grad, grad);
        H(2, 2) += 2.0 * w * d * nn.dot(-Rp);
        // Sensor range ρ_i.
        const V3 gi = 2.0 * w * (nn.dot(rot(vi)) * grad + d * V3(0, 0, nn.dot(rot_d(vi))));
        add_outer_(G, gi, gi);
        // Reference ranges ρ_j1, ρ_j2 move the line: dn/dρ_j1 = û (n·v_j1)/L, dn/dρ_j2 = −û (n·v_j2)/L.
        const Eigen::Vector2d dn1 = uh * (nn.dot(v1) / L);
        const Eigen::Vector2d dn2 = -uh * (nn.dot(v2) / L);
        column(std::size_t(cr.j1)) += 2.0 * w * ((dn1.dot(e) - nn.dot(v1)) * grad + d * V3(dn1.x(), dn1.y(), dn1.dot(Rdp)));
        column(std::size_t(cr.j2)) += 2.0 * w * (dn2.dot(e) * grad + d * V3(dn2.x(), dn2.y(), dn2.dot(Rdp)));
      } else {
        const Eigen::Vector2d e = Rp + t - q1;
        Eigen::Matrix<double, 2, 3> Je;
        Je << 1, 0, Rdp.x(), 0, 1, Rdp.y();
        H += 2.0 * w * Je.transpose() * Je;
        H(2, 2) += 2.0 * w * e.dot(-Rp);
        const V3 gi = 2.0 * w * (Je.transpose() * rot(vi) + V3(0, 0, e.dot(rot_d(vi))));
        add_outer_(G, gi, gi);
        column(std::size_t(cr.j1)) += 2.0 * w * (Je.transpose() * (-v1));
      }
    }
    if (fitted_lines) {
      for (std::size_t j = 0; j < ref.size(); ++j)
        if (cov_col_stamp_[j] == cov_stamp_) add_outer_(G, cov_cols_[j], cov_cols_[j]);
    }
    for (std::size_t k = 0; k < corr_.size() && !fitted_lines; ++k) {
      const Corr& cr = corr_[k];
      if (!cr.valid) continue;
      // Each reference column once: zero it after use.
      for (int jj : {cr.j1, cr.j2}) {
        V3& col = cov_cols_[std::size_t(jj)];
        if (col.squaredNorm() > 0) {
          add_outer_(G, col, col);
          col.setZero();
        }
      }
    }
    // symmetric_eigen3 sorts descending; the result reports them ascending (as Eigen's solver did).
    const SymmetricEigen3<double> es = symmetric_eigen3(H);
    const Eigen::Vector3d ev(es.values(2), es.values(1), es.values(0));
    Eigen::Matrix3d evec;
    evec << es.vectors.col(2), es.vectors.col(1), es.vectors.col(0);
    res.hessian_eigenvalues = ev;
    const double floor_ev = std::max(1e-300, 1e-12 * std::abs(ev(2)));
    Eigen::Vector3d inv_ev;
    for (int i = 0; i < 3; ++i) inv_ev(i) = 1.0 / std::max(ev(i), floor_ev);
    const Eigen::Matrix3d Hinv = evec * inv_ev.asDiagonal() * evec.transpose();
    const double sigma2 = params_.range_sigma_m * params_.range_sigma_m;
    res.covariance = sigma2 * Hinv * G * Hinv;
    const Eigen::Matrix2d Ht = H.topLeftCorner<2, 2>();
    const Eigen::Vector2d tev = symmetric_eigen2<double>(Ht).values;  // λ1 ≥ λ2
    res.translation_conditioning = tev(0) > 0 ? std::max(0.0, tev(1)) / tev(0) : 0.0;
  }

  PlicpParams params_;
  PolarScan<Scalar> ref_buf_, sens_buf_;
  std::vector<std::size_t> sens_idx_;  // the active sensor points (bins), see set_active_
  std::vector<std::size_t> all_idx_;   // every valid sensor point (after sensor_stride)
  std::size_t active_step_ = 1;
  std::vector<long> prev_j1_;  // per sensor point: its j1 (bin) in the previous iteration, −1: none
  std::vector<Cert> cert_;     // per sensor point: its certification anchor
  bool certify_ = true;
  double last_motion_ = 0;        // bound on the sensor points' move in the last step [m]
  double sens_rho_max_ = 0;       // largest valid sensor range of this match [m]
  // Certificates are tried only after a step that moved no sensor point more than this [m]:
  // their radius is half the gap between the nearest and the next reference point (mm at
  // 0.25–1° beams), so after a larger step nearly all fail, and both their test and keeping the
  // anchors cost more than the searches they save (1081 beams: 1e9 (always) slower than the
  // plain search; 3 mm and 3 cm ≈ equal, faster; docs/algorithms/scan2d.md "Speed", round 7).
  static constexpr double kCertMotionGate = 3e-3;
  SearchStats search_stats_;
  std::vector<Eigen::Vector2d> pw_;
  std::vector<Corr> corr_;
  std::vector<Window> window_;
  std::vector<double> sort_buf_, select_buf_, weights_, best_per_ref_;
  std::vector<std::uint8_t> select_cls_;  // select_two_: each value's class
  double hint_lo_ = 0, hint_hi_ = 0;  // last trimming quantiles (select_two_)
  bool have_quantile_hint_ = false;
  std::vector<Eigen::Vector3d> cov_cols_;
  std::vector<Eigen::Vector2d> cov_unit_;  // covariance_: per reference bin, q/|q| (this match)
  std::vector<std::uint32_t> cov_unit_stamp_, cov_col_stamp_;  // == cov_stamp_: set in this match
  std::uint32_t cov_stamp_ = 0;
  std::vector<LineFit> fits_;  // normal_points > 2: per reference bin
  std::uint32_t fit_stamp_ = 0;
  // fit_bins_ → line_fit_: the fit's points, fit_x_/fit_y_[kFitMid + i] the i-th valid bin above
  // (i > 0) or below (i < 0) j1; fit_first_ = the lowest filled slot.
  static constexpr int kFitMid = 15;  // (normal_points ≤ 31: at most 15 points on each side)
  double fit_x_[2 * kFitMid + 1] = {}, fit_y_[2 * kFitMid + 1] = {};
  int fit_first_ = kFitMid;
  std::vector<std::uint64_t> hashes_;
  detail::ConstrainedSolver4 solver_;
  double total_error_ = 0, mean_error_ = 0;
};

}  // namespace lidarloc
