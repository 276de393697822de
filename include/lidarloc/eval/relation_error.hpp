#pragma once
/// @file
/// The relation-based SLAM error metric of R. Kümmerle, B. Steder, C. Dornhege, M. Ruhnke,
/// G. Grisetti, C. Stachniss, A. Kleiner, "On measuring the accuracy of SLAM algorithms",
/// Autonomous Robots 27:397–407, 2009.
///
/// A relation δ*_ij is the ground-truth pose of the robot at time t_j expressed in the robot's frame
/// at t_i. For an estimated trajectory x, δ_ij = x_i⁻¹ ⊕ x_j and the error is ε_ij = δ*_ij⁻¹ ⊕ δ_ij;
/// the metric reports mean ± standard deviation of the translational |trans(ε)| (m) and rotational
/// |rot(ε)| (deg) parts — the "absolute" figures of the paper's tables — plus the squared variants
/// (eq. 2 of the paper splits ε into trans² + rot²).
///
/// Relations are matched to trajectory poses by timestamp: the nearest trajectory stamp within
/// `time_tolerance_s`; a relation whose either end has no pose within the tolerance is unmatched
/// (counted, not scored).
///
/// Also: the reader of the relation files of the Freiburg SLAM-evaluation page
/// (`t1 t2 x y z roll pitch yaw`); trajectories (`t x y yaw`, the scan_match output) are pose files
/// (core/stamped_pose.hpp) read with trajectory_file_rules().
///
/// Heap: the evaluator's per-relation error vectors (grow to the largest call, then reused), the
/// parsed relations. Thread safety: one evaluator per thread; the readers are reentrant.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/detail/text_lines.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/core/stamped_pose.hpp"

namespace lidarloc {

struct Relation2 {
  double t1 = 0, t2 = 0;  ///< s
  Pose2d delta;           ///< ground truth T_{x(t1)}_{x(t2)}
};

struct RelationErrorParams {
  double time_tolerance_s = 1e-3;  ///< s, max |t_relation − t_pose| for a match, ≥ 0
  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    if (!(time_tolerance_s >= 0) || !std::isfinite(time_tolerance_s))
      return "RelationErrorParams.time_tolerance_s must be finite and >= 0";
    return nullptr;
  }
};

#define LIDARLOC_RELATION_ERROR_STATUS(X)                                                     \
  X(ok)                                                                                       \
  X(invalid_params) /* the RelationErrorParams are invalid (the reason names the field) */   \
  X(no_match)       /* no relation has a trajectory pose within the tolerance at both ends */
LIDARLOC_ENUM(RelationErrorStatus, std::uint8_t, LIDARLOC_RELATION_ERROR_STATUS)

struct RelationErrorResult {
  RelationErrorStatus status = RelationErrorStatus::no_match;
  const char* reason = "no relation matched";  ///< static text; "" when ok
  std::size_t relations = 0;   ///< given
  std::size_t matched = 0;     ///< scored
  std::size_t unmatched = 0;   ///< an end had no pose within the tolerance
  double trans_mean_m = 0, trans_std_m = 0, trans_max_m = 0;
  double rot_mean_deg = 0, rot_std_deg = 0, rot_max_deg = 0;
  double trans2_mean_m2 = 0, trans2_std_m2 = 0;      ///< squared translational error
  double rot2_mean_deg2 = 0, rot2_std_deg2 = 0;      ///< squared rotational error

  bool ok() const { return status == RelationErrorStatus::ok; }
};

namespace detail {
// Index of the pose nearest in time to t in a trajectory sorted by time, or −1 beyond tolerance.
inline long nearest_pose(Span<const StampedPose2> traj, double t, double tol) {
  const auto it = std::lower_bound(traj.begin(), traj.end(), t,
                                   [](const StampedPose2& p, double v) { return p.t_s < v; });
  long best = -1;
  double best_dt = tol;
  for (const StampedPose2* c : {it, it == traj.begin() ? traj.end() : it - 1}) {
    if (c == traj.end()) continue;
    const double dt = std::abs(c->t_s - t);
    if (dt <= best_dt) {
      best_dt = dt;
      best = long(c - traj.begin());
    }
  }
  return best;
}

inline void mean_std(const std::vector<double>& v, double& mean, double& sd) {
  mean = sd = 0;
  if (v.empty()) return;
  for (double x : v) mean += x;
  mean /= double(v.size());
  for (double x : v) sd += (x - mean) * (x - mean);
  sd = v.size() > 1 ? std::sqrt(sd / double(v.size() - 1)) : 0.0;
}
}  // namespace detail

/// The metric: parameters at construction, `evaluate` per trajectory; the per-relation errors of
/// the last call are trans_errors_m() / rot_errors_deg() (matched relations, in input order).
class RelationErrorEvaluator {
 public:
  explicit RelationErrorEvaluator(const RelationErrorParams& params = {}) { set_params(params); }
  /// Replaces and re-validates the parameters.
  void set_params(const RelationErrorParams& params) {
    params_ = params;
    invalid_ = params_.invalid_reason();
  }
  const RelationErrorParams& params() const { return params_; }

  /// Scores `trajectory` (sorted by time; see sort_by_time) against `relations`.
  RelationErrorResult evaluate(Span<const StampedPose2> trajectory, Span<const Relation2> relations) {
    RelationErrorResult r;
    trans_.clear();
    rot_.clear();
    r.relations = relations.size();
    if (invalid_) {
      r.status = RelationErrorStatus::invalid_params;
      r.reason = invalid_;
      return r;
    }
    for (const Relation2& rel : relations) {
      const long i = detail::nearest_pose(trajectory, rel.t1, params_.time_tolerance_s);
      const long j = detail::nearest_pose(trajectory, rel.t2, params_.time_tolerance_s);
      if (i < 0 || j < 0) {
        ++r.unmatched;
        continue;
      }
      const Pose2d est = trajectory[std::size_t(i)].pose.between(trajectory[std::size_t(j)].pose);
      const Pose2d err = rel.delta.inverse() * est;
      trans_.push_back(std::hypot(err.x, err.y));
      rot_.push_back(std::abs(rad_to_deg(err.yaw)));
    }
    r.matched = trans_.size();
    detail::mean_std(trans_, r.trans_mean_m, r.trans_std_m);
    detail::mean_std(rot_, r.rot_mean_deg, r.rot_std_deg);
    sq_.clear();
    for (double e : trans_) sq_.push_back(e * e);
    detail::mean_std(sq_, r.trans2_mean_m2, r.trans2_std_m2);
    sq_.clear();
    for (double e : rot_) sq_.push_back(e * e);
    detail::mean_std(sq_, r.rot2_mean_deg2, r.rot2_std_deg2);
    for (double e : trans_) r.trans_max_m = std::max(r.trans_max_m, e);
    for (double e : rot_) r.rot_max_deg = std::max(r.rot_max_deg, e);
    if (r.matched > 0) {
      r.status = RelationErrorStatus::ok;
      r.reason = "";
    }
    return r;
  }

  /// |trans(ε)| (m) per matched relation of the last evaluate(), in input order.
  const std::vector<double>& trans_errors_m() const { return trans_; }
  /// |rot(ε)| (deg) per matched relation of the last evaluate(), in input order.
  const std::vector<double>& rot_errors_deg() const { return rot_; }

 private:
  RelationErrorParams params_;
  const char* invalid_ = nullptr;  // params_.invalid_reason()
  std::vector<double> trans_, rot_, sq_;
};

/// Parses a Freiburg relations file held in `text`: `t1 t2 x y z roll pitch yaw` per data line (z,
/// roll, pitch ignored; further columns too), the numeric-line rules of core/detail/text_lines.hpp.
inline Result<std::vector<Relation2>> parse_relations(std::string_view text, std::string_view source = "<relations>") {
  using namespace text_detail;
  static const char* const kNames[8] = {"t1", "t2", "x", "y", "z", "roll", "pitch", "yaw"};
  std::vector<Relation2> out;
  DataLineReader lines(text, source);
  LineFields f;
  while (lines.next(f)) {
    const std::size_t n = lines.line_number();
    if (f.count < 8)
      return Status(ErrorCode::parse_error, where(source, n) +
                                                "expected at least 8 fields (t1 t2 x y z roll pitch yaw), found " +
                                                std::to_string(f.count));
    double v[8];
    for (std::size_t k = 0; k < 8; ++k)
      if (!parse_double(f.field[k], v[k]))
        return Status(ErrorCode::parse_error, where(source, n) + kNames[k] + " '" + std::string(f.field[k]) +
                                                  "' is not a finite number");
    out.push_back({v[0], v[1], Pose2d(v[2], v[3], v[7])});
  }
  if (!lines.status().ok()) return lines.status();
  return out;
}

/// Reads a Freiburg relations file (see parse_relations).
inline Result<std::vector<Relation2>> read_relations(const std::string& path) {
  Result<std::string> text = text_detail::read_text_file(path);
  if (!text.ok()) return text.status();
  return parse_relations(text.value(), path);
}

/// The rules of a trajectory to score: `t x y yaw` lines (the scan_match output), further columns
/// ignored, in any order (read_pose_file sorts them).
inline PoseFileRules trajectory_file_rules() {
  PoseFileRules r;
  r.extra_fields = true;
  r.any_order = true;
  return r;
}

}  // namespace lidarloc
