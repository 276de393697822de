#pragma once
// The glue every model-specific RANSAC fit of lidarloc/geometry shares around run_ransac
// (estimation/ransac.hpp): gathering the finite input points relative to the first one (small
// numbers in the residual loops; the model is moved back afterwards), and turning run_ransac's
// outcome into the fit's result with the inliers as caller indices. Internal to lidarloc/geometry.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "lidarloc/core/assert.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/estimation/ransac.hpp"

namespace lidarloc::geometry_detail {

/// Appends the finite points among points[idx[k]], k < n (points[k] when idx is null), minus the
/// first of them (`reference`), to `out`, and their indices to `ids`; both are cleared first.
/// Returns the number of non-finite points skipped.
template <typename Vec>
std::size_t gather_finite_relative(Span<const Vec> points, const std::uint32_t* idx, std::size_t n, std::vector<Vec>& out,
                                   std::vector<std::uint32_t>& ids, Vec& reference) {
  out.clear();
  ids.clear();
  out.reserve(n);
  ids.reserve(n);
  std::size_t skipped = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = idx ? std::size_t(idx[k]) : k;
    LIDARLOC_ASSERT(i < points.size(), "point index out of range");
    const Vec& p = points[i];
    if (!p.allFinite()) {
      ++skipped;
      continue;
    }
    if (out.empty()) reference = p;
    out.push_back(p - reference);
    ids.push_back(std::uint32_t(i));
  }
  return skipped;
}

/// Copies run_ransac's outcome `r` into the fit result `out` (a RansacFitReport: status, reason,
/// iterations, degenerate samples, refitted, inlier count, RMS — the model is the caller's: it lives in the gathered frame) and
/// maps the `local` inliers to caller indices through `ids`. `degenerate_reason`, when given,
/// replaces the generic reason of RansacStatus::no_valid_sample with what it means for the model.
template <typename Outcome, typename Fit>
void take_ransac_outcome(const Outcome& r, const char* degenerate_reason, const std::vector<std::uint32_t>& local,
                         const std::vector<std::uint32_t>& ids, Fit& out, std::vector<std::uint32_t>& inliers) {
  out.status = r.status;
  out.reason = degenerate_reason && r.status == RansacStatus::no_valid_sample ? degenerate_reason : r.reason;
  out.iterations = r.iterations;
  out.degenerate_samples = r.degenerate_samples;
  out.refitted = r.refitted;
  out.inlier_count = r.inlier_count;
  out.rms = r.rms;
  inliers.reserve(inliers.size() + local.size());
  for (const std::uint32_t k : local) inliers.push_back(ids[k]);
}

/// What every RANSAC fitter object of lidarloc/geometry shares: its parameters, validated once;
/// the inliers of its last fit (caller indices) and the buffers a fit gathers into.
template <typename Params, typename Vec>
class RansacFitterBase {
 public:
  /// Replaces and re-validates the parameters.
  void set_params(const Params& params) {
    params_ = params;
    invalid_ = params_.invalid_reason();
  }
  const Params& params() const { return params_; }
  /// Indices of the last fit's inliers (view or point indices, in input order), valid until the
  /// next fit.
  const std::vector<std::uint32_t>& inliers() const { return inliers_; }

 protected:
  explicit RansacFitterBase(const Params& params) { set_params(params); }

  /// Starts a fit: clears the inliers; with invalid parameters fills `out` and returns true.
  template <typename Result>
  bool refuse(Result& out) {
    inliers_.clear();
    if (!invalid_) return false;
    out.status = RansacStatus::invalid_params;
    out.reason = invalid_;
    return true;
  }

  Params params_;
  const char* invalid_ = nullptr;      // params_.invalid_reason()
  std::vector<Vec> points_;             // finite points − reference
  std::vector<std::uint32_t> ids_;      // caller index of points_[k]
  std::vector<std::uint32_t> local_inliers_;
  std::vector<std::uint32_t> inliers_;
};

}  // namespace lidarloc::geometry_detail
