#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/estimation/ransac.hpp"

using namespace lidarloc;

namespace {

/// 2D line through two points, residual = distance: the smallest non-trivial RANSAC problem.
struct LineModel {
  double nx = 0, ny = 1, c = 0;
};
struct LineProblem {
  using Model = LineModel;
  static constexpr std::size_t sample_size = 2;
  const std::vector<Eigen::Vector2d>* pts = nullptr;
  mutable int refits = 0;

  std::size_t size() const { return pts->size(); }
  std::size_t fit_sample(const std::uint32_t* ids, Model* out) const {
    const Eigen::Vector2d a = (*pts)[ids[0]], b = (*pts)[ids[1]];
    const Eigen::Vector2d d = b - a;
    if (d.norm() == 0) return 0;
    out[0].nx = -d.y() / d.norm();
    out[0].ny = d.x() / d.norm();
    out[0].c = -(out[0].nx * a.x() + out[0].ny * a.y());
    return 1;
  }
  double residual(const Model& m, std::uint32_t i) const {
    return std::abs(m.nx * (*pts)[i].x() + m.ny * (*pts)[i].y() + m.c);
  }
  bool refit(Span<const std::uint32_t> inl, Model& m) const {
    ++refits;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (auto i : inl) mean += (*pts)[i];
    mean /= double(inl.size());
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (auto i : inl) cov += ((*pts)[i] - mean) * ((*pts)[i] - mean).transpose();
    const double theta = 0.5 * std::atan2(2 * cov(0, 1), cov(0, 0) - cov(1, 1));
    m.nx = -std::sin(theta);
    m.ny = std::cos(theta);
    m.c = -(m.nx * mean.x() + m.ny * mean.y());
    return true;
  }
};

/// The same without refit, to exercise the optional member detection.
struct LineProblemNoRefit {
  using Model = LineModel;
  static constexpr std::size_t sample_size = 2;
  LineProblem inner;
  std::size_t size() const { return inner.size(); }
  std::size_t fit_sample(const std::uint32_t* ids, Model* out) const { return inner.fit_sample(ids, out); }
  double residual(const Model& m, std::uint32_t i) const { return inner.residual(m, i); }
};

/// 1D "value" model from a single sample with two hypotheses (x and −x): multi-model samples.
struct MirrorProblem {
  using Model = double;
  static constexpr std::size_t sample_size = 1;
  static constexpr std::size_t max_models = 2;
  const std::vector<double>* v = nullptr;
  std::size_t size() const { return v->size(); }
  std::size_t fit_sample(const std::uint32_t* ids, Model* out) const {
    out[0] = std::abs((*v)[ids[0]]);
    out[1] = -std::abs((*v)[ids[0]]);
    return 2;
  }
  float residual(const Model& m, std::uint32_t i) const { return float(std::abs((*v)[i] - m)); }
};

std::vector<Eigen::Vector2d> line_with_outliers(Rng& rng, std::size_t n_in, std::size_t n_out) {
  std::vector<Eigen::Vector2d> pts;
  for (std::size_t i = 0; i < n_in; ++i) {
    const double t = rng.uniform(-5, 5);
    pts.emplace_back(t, 0.5 * t + 1 + rng.normal(0, 0.01));
  }
  for (std::size_t i = 0; i < n_out; ++i) {
    // (named draws: a call's argument order is unspecified; this is the order g++ used)
    const double y = rng.uniform(-5, 5), x = rng.uniform(-5, 5);
    pts.emplace_back(x, y);
  }
  return pts;
}

/// Brute force: the largest consensus over every pair of points.
std::size_t best_pair_consensus(const LineProblem& p, double t) {
  std::size_t best = 0;
  LineModel m;
  for (std::uint32_t a = 0; a < p.size(); ++a)
    for (std::uint32_t b = a + 1; b < p.size(); ++b) {
      const std::uint32_t ids[2] = {a, b};
      if (!p.fit_sample(ids, &m)) continue;
      std::size_t c = 0;
      for (std::uint32_t i = 0; i < p.size(); ++i) c += p.residual(m, i) <= t ? 1 : 0;
      best = std::max(best, c);
    }
  return best;
}

}  // namespace

TEST_CASE("required iterations follow log(1-p)/log(1-w^s)", "[estimation][ransac]") {
  CHECK(detail::ransac_required_iterations(0.5, 3, 0.99) == 35);  // 34.49…
  CHECK(detail::ransac_required_iterations(0.9, 3, 0.99) == 4);   // 3.50…
  CHECK(detail::ransac_required_iterations(1.0, 3, 0.99) == 1);
  CHECK(detail::ransac_required_iterations(0.0, 3, 0.99) == std::numeric_limits<std::uint32_t>::max());
  CHECK(detail::ransac_required_iterations(1e-4, 3, 0.99) == std::numeric_limits<std::uint32_t>::max());
}

TEST_CASE("run_ransac finds the brute-force best consensus", "[estimation][ransac]") {
  // The brute-force optimum over all pairs may hinge on one lucky pair (an outlier next to the
  // line); RANSAC at 99.9 % confidence must come within one point of it, and hit it mostly.
  Rng data(61);
  int exact = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const auto pts = line_with_outliers(data, 30, 30);
    LineProblem prob;
    prob.pts = &pts;
    RansacParams params;
    params.threshold = 0.05;
    params.confidence = 0.999;
    params.refit = false;
    std::vector<std::uint32_t> inliers;
    params.seed = 1000 + std::uint64_t(trial);
    const auto r = run_ransac(prob, params, inliers);
    REQUIRE(r.ok());
    const std::size_t best = best_pair_consensus(prob, 0.05);
    CHECK(r.inlier_count <= best);
    CHECK(r.inlier_count + 1 >= best);
    exact += r.inlier_count == best ? 1 : 0;
    CHECK(r.inlier_count == inliers.size());
    CHECK(r.iterations < 200);  // adaptive: w ≈ 0.5, s = 2 needs ~25 samples, not max_iterations
    CHECK_FALSE(r.refitted);
    CHECK(prob.refits == 0);
  }
  CHECK(exact >= 7);
}

TEST_CASE("run_ransac refit, recollect, determinism and scores", "[estimation][ransac]") {
  Rng data(62);
  const auto pts = line_with_outliers(data, 80, 20);
  LineProblem prob;
  prob.pts = &pts;
  RansacParams params;
  params.threshold = 0.04;
  std::vector<std::uint32_t> a, b;
  const auto r1 = run_ransac(prob, params, a);
  REQUIRE(r1.ok());
  CHECK(r1.refitted);
  CHECK(prob.refits == 1);
  // Refitted line ≈ y = 0.5x + 1.
  CHECK(std::abs(r1.model.nx / r1.model.ny + 0.5) < 0.01);
  CHECK(r1.rms < 0.02);
  // The returned inliers are exactly the points within threshold of the returned model.
  std::size_t within = 0;
  for (std::uint32_t i = 0; i < pts.size(); ++i) within += prob.residual(r1.model, i) <= 0.04 ? 1 : 0;
  CHECK(within == a.size());
  // Same seed → same result; explicit Rng advances.
  const auto r2 = run_ransac(prob, params, b);
  CHECK(a == b);
  CHECK(r2.iterations == r1.iterations);
  Rng rng(params.seed);
  const auto r3 = run_ransac(prob, params, rng, b);
  CHECK(a == b);
  CHECK(r3.iterations == r1.iterations);
  // Without recollect the inliers are those of the sampled model and the model is the refit.
  params.recollect_after_refit = false;
  const auto r4 = run_ransac(prob, params, b);
  CHECK(r4.refitted);
  // MSAC agrees on a clean problem.
  params.recollect_after_refit = true;
  params.score = RansacScore::msac;
  const auto r5 = run_ransac(prob, params, b);
  REQUIRE(r5.ok());
  CHECK(b.size() == a.size());
  // No refit member: compiles and never refits.
  LineProblemNoRefit nr;
  nr.inner.pts = &pts;
  const auto r6 = run_ransac(nr, params, b);
  REQUIRE(r6.ok());
  CHECK_FALSE(r6.refitted);
  // min_iterations is honoured.
  params.min_iterations = 300;
  params.max_iterations = 400;
  CHECK(run_ransac(prob, params, b).iterations == 300);
}

TEST_CASE("run_ransac with several hypotheses per sample and float residuals", "[estimation][ransac]") {
  // Six values near −2 and two near +2: every sample yields ±|v|, the −2 hypothesis must win.
  const std::vector<double> v = {-2.0, -2.01, -1.99, -2.0, -2.02, 2.0, 2.01, -1.98};
  MirrorProblem prob;
  prob.v = &v;
  RansacParams params;
  params.threshold = 0.05;
  std::vector<std::uint32_t> inliers;
  const auto r = run_ransac(prob, params, inliers);
  static_assert(std::is_same<decltype(r.rms), float>::value, "Scalar follows the residual type");
  REQUIRE(r.ok());
  CHECK(r.model < 0);
  CHECK(r.inlier_count == 6);
}

TEST_CASE("run_ransac degenerate input and parameters", "[estimation][ransac]") {
  RansacParams params;
  std::vector<std::uint32_t> inliers = {7, 7, 7};
  std::vector<Eigen::Vector2d> pts;
  LineProblem prob;
  prob.pts = &pts;
  CHECK(run_ransac(prob, params, inliers).status == RansacStatus::empty_input);
  CHECK(inliers.empty());
  pts = {{1, 1}};
  CHECK(run_ransac(prob, params, inliers).status == RansacStatus::too_few_points);
  pts = {{1, 1}, {1, 1}, {1, 1}};
  params.max_iterations = 50;
  const auto r = run_ransac(prob, params, inliers);
  CHECK(r.status == RansacStatus::no_valid_sample);
  CHECK(r.iterations == 50);
  CHECK(r.degenerate_samples == 50);
  CHECK(std::string(to_string(r.status)) == "no_valid_sample");
  pts = {{0, 0}, {1, 1}};  // n == sample size: one sample, drawn once
  const auto r2 = run_ransac(prob, params, inliers);
  CHECK(r2.ok());
  CHECK(r2.iterations == 1);
  CHECK(inliers.size() == 2);
  pts = {{0, 0}, {1, 1}, {5, -3}, {-4, 2}};
  params.min_inliers = 3;
  CHECK(run_ransac(prob, params, inliers).status == RansacStatus::too_few_inliers);
  params.min_inliers = 0;
  for (auto bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    params.threshold = bad;
    CHECK(run_ransac(prob, params, inliers).status == RansacStatus::invalid_params);
  }
  params.threshold = 0.1;
  params.confidence = 1.0;
  CHECK_FALSE(params.validate().ok());
  CHECK(params.validate().message().find("confidence") != std::string::npos);
  params.confidence = 0.99;
  params.max_iterations = 0;
  CHECK(run_ransac(prob, params, inliers).status == RansacStatus::invalid_params);
}
