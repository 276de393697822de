#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/estimation/kmeans.hpp"

using namespace lidarloc;

namespace {
template <typename Scalar>
std::vector<Eigen::Matrix<Scalar, 2, 1>> blobs(Rng& rng, const std::vector<Eigen::Vector2d>& centres, int per,
                                               double sigma) {
  std::vector<Eigen::Matrix<Scalar, 2, 1>> pts;
  for (int i = 0; i < per; ++i)
    for (const auto& c : centres) {
      // (named draws: a call's argument order is unspecified; this is the order g++ used)
      const double ny = rng.normal(), nx = rng.normal();
      pts.push_back((c + sigma * Eigen::Vector2d(nx, ny)).cast<Scalar>());
    }
  return pts;
}

/// Exhaustive optimum of 2-means over every split of a small set (the oracle).
double best_two_means(const std::vector<Eigen::Vector2d>& p) {
  const std::size_t n = p.size();
  double best = std::numeric_limits<double>::infinity();
  for (std::uint32_t mask = 1; mask + 1 < (1u << n); ++mask) {
    Eigen::Vector2d m[2] = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
    int cnt[2] = {0, 0};
    for (std::size_t i = 0; i < n; ++i) {
      const int l = (mask >> i) & 1u;
      m[l] += p[i];
      ++cnt[l];
    }
    m[0] /= cnt[0];
    m[1] /= cnt[1];
    double j = 0;
    for (std::size_t i = 0; i < n; ++i) j += (p[i] - m[(mask >> i) & 1u]).squaredNorm();
    best = std::min(best, j);
  }
  return best;
}
/// One fit with a fresh KMeans2: the result and a copy of its accessors.
template <typename Scalar>
struct KMeansFit : KMeansResult<Scalar> {
  std::vector<Eigen::Matrix<Scalar, 2, 1>> centers;
  std::vector<std::uint32_t> labels;
  std::vector<std::size_t> sizes;
};
template <typename Scalar>
KMeansFit<Scalar> kmeans_2d(const std::vector<Eigen::Matrix<Scalar, 2, 1>>& points, const KMeansParams& params = {}) {
  KMeans2<Scalar> km(params);
  KMeansFit<Scalar> f;
  static_cast<KMeansResult<Scalar>&>(f) = km.fit(points);
  f.centers = km.centers();
  f.labels = km.labels();
  f.sizes = km.sizes();
  return f;
}
}  // namespace

TEMPLATE_TEST_CASE("kmeans_2d separates the left and right flange circles", "[estimation][kmeans]", float, double) {
  using Scalar = TestType;
  Rng rng(71);
  // Candidate circle centres (pixels) of two flanges, as in paper 003 §3.3.3.
  const auto pts = blobs<Scalar>(rng, {{420, 300}, {880, 310}}, 6, 4.0);
  const auto r = kmeans_2d<Scalar>(pts);  // k = 2, 10 restarts, 200 iterations
  REQUIRE(r.ok());
  REQUIRE(r.centers.size() == 2);
  CHECK(r.centers[0].x() < r.centers[1].x());  // canonical: left first
  CHECK((r.centers[0].template cast<double>() - Eigen::Vector2d(420, 300)).norm() < 5);
  CHECK((r.centers[1].template cast<double>() - Eigen::Vector2d(880, 310)).norm() < 5);
  for (std::size_t i = 0; i < pts.size(); ++i) CHECK(r.labels[i] == (i % 2));
  CHECK(r.sizes[0] == 6);
  CHECK(r.sizes[1] == 6);
  // Inertia is J of eq. (19) for the returned labels.
  double j = 0;
  for (std::size_t i = 0; i < pts.size(); ++i)
    j += (pts[i].template cast<double>() - r.centers[r.labels[i]].template cast<double>()).squaredNorm();
  CHECK(double(r.inertia) == Approx(j).epsilon(1e-4));
}

TEST_CASE("kmeans_2d reaches the exhaustive 2-means optimum on small sets", "[estimation][kmeans]") {
  Rng rng(72);
  for (int trial = 0; trial < 20; ++trial) {
    // Two groups of random sizes and spreads, 4–8 units apart: the optimum is unique.
    std::vector<Eigen::Vector2d> pts;
    const int na = 2 + int(rng.uniform_index(8)), nb = 11 - na;
    const double ca_y = rng.uniform(0, 10), ca_x = rng.uniform(0, 10);
    const Eigen::Vector2d ca(ca_x, ca_y);
    const double ang = rng.uniform(-M_PI, M_PI), sep = rng.uniform(4, 8);
    const Eigen::Vector2d cb = ca + sep * Eigen::Vector2d(std::cos(ang), std::sin(ang));
    auto near = [&](const Eigen::Vector2d& c) {
      const double ny = rng.normal(), nx = rng.normal();
      return Eigen::Vector2d(c.x() + nx, c.y() + ny);
    };
    for (int i = 0; i < na; ++i) pts.push_back(near(ca));
    for (int i = 0; i < nb; ++i) pts.push_back(near(cb));
    KMeansParams p;
    p.seed = std::uint64_t(trial);
    const auto r = kmeans_2d<double>(pts, p);
    REQUIRE(r.ok());
    CHECK(r.inertia == Approx(best_two_means(pts)).epsilon(1e-9));
  }
  // On structureless data: never below the optimum, and a Lloyd fixed point (every point at its
  // nearest centre, every centre the mean of its points).
  for (int trial = 0; trial < 10; ++trial) {
    std::vector<Eigen::Vector2d> pts;
    for (int i = 0; i < 11; ++i) {
      const double y = rng.uniform(0, 10), x = rng.uniform(0, 10);
      pts.emplace_back(x, y);
    }
    const auto r = kmeans_2d<double>(pts);
    REQUIRE(r.ok());
    CHECK(r.inertia >= best_two_means(pts) * (1 - 1e-12));
    Eigen::Vector2d sum[2] = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const std::uint32_t l = r.labels[i];
      CHECK((pts[i] - r.centers[l]).squaredNorm() <= (pts[i] - r.centers[1 - l]).squaredNorm());
      sum[l] += pts[i];
    }
    for (int c = 0; c < 2; ++c) CHECK((sum[c] / double(r.sizes[c]) - r.centers[c]).norm() < 1e-12);
  }
}

TEST_CASE("kmeans_2d is deterministic and KMeans2 reuses its buffers", "[estimation][kmeans]") {
  Rng rng(73);
  const auto pts = blobs<float>(rng, {{0, 0}, {5, 5}, {10, 0}}, 30, 1.0);
  KMeansParams p;
  p.k = 3;
  KMeans2<float> km(p);
  const auto first = km.fit(pts);
  const std::vector<std::uint32_t> first_labels = km.labels();
  const auto* labels_data = km.labels().data();
  const auto again = km.fit(pts);
  CHECK(km.labels() == first_labels);
  CHECK(again.inertia == first.inertia);
  CHECK(km.labels().data() == labels_data);
  p.seed = 99;
  const auto other = kmeans_2d<float>(pts, p);
  CHECK(other.inertia == Approx(first.inertia).epsilon(1e-5));  // same optimum from another seed
  p.k = 1;
  const auto one = kmeans_2d<float>(pts, p);
  REQUIRE(one.ok());
  Eigen::Vector2f mean = Eigen::Vector2f::Zero();
  for (const auto& q : pts) mean += q;
  mean /= float(pts.size());
  CHECK(one.centers[0].isApprox(mean, 1e-5f));
}

TEMPLATE_TEST_CASE("kmeans_2d degenerate input", "[estimation][kmeans]", float, double) {
  using Scalar = TestType;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  CHECK(kmeans_2d<Scalar>(std::vector<Vec2>{}).status == KMeansStatus::empty_input);
  CHECK(kmeans_2d<Scalar>(std::vector<Vec2>{Vec2(nan, 1)}).status == KMeansStatus::empty_input);
  CHECK(kmeans_2d<Scalar>(std::vector<Vec2>{Vec2(1, 1)}).status == KMeansStatus::too_few_points);
  const auto same = kmeans_2d<Scalar>(std::vector<Vec2>{Vec2(1, 2), Vec2(1, 2), Vec2(1, 2)});
  CHECK(same.status == KMeansStatus::too_few_distinct_points);
  REQUIRE(same.centers.size() == 1);
  CHECK(same.centers[0] == Vec2(1, 2));
  CHECK(same.inertia == 0);
  CHECK(std::string(to_string(same.status)) == "too_few_distinct_points");
  // NaN points are skipped and unlabelled.
  const std::vector<Vec2> with_nan = {Vec2(0, 0), Vec2(nan, 0), Vec2(0, 1), Vec2(10, 0), Vec2(10, 1)};
  const auto r = kmeans_2d<Scalar>(with_nan);
  REQUIRE(r.ok());
  CHECK(r.n_skipped == 1);
  CHECK(r.labels[1] == KMeansResult<Scalar>::no_label);
  CHECK(r.labels[0] == 0);
  CHECK(r.labels[3] == 1);
  KMeansParams bad;
  bad.k = 0;
  CHECK(kmeans_2d<Scalar>(with_nan, bad).status == KMeansStatus::invalid_params);
  CHECK(bad.invalid_reason() != nullptr);
  CHECK_FALSE(validate(bad).ok());
  // One Lloyd iteration cannot converge on a hard case: reported, result still filled.
  Rng rng(74);
  std::vector<Vec2> pts;
  for (int i = 0; i < 200; ++i) {
    const double y = rng.uniform(0, 1), x = rng.uniform(0, 1);
    pts.push_back(Vec2(Scalar(x), Scalar(y)));
  }
  KMeansParams one_it;
  one_it.k = 8;
  one_it.max_iterations = 1;
  one_it.restarts = 1;
  const auto nc = kmeans_2d<Scalar>(pts, one_it);
  CHECK(nc.status == KMeansStatus::not_converged);
  CHECK(nc.centers.size() == 8);
}

TEST_CASE("KMeans2 reuse keeps non-finite points unlabelled", "[estimation][kmeans]") {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  KMeans2<float> km;
  std::vector<Eigen::Vector2f> pts = {{0, 0}, {0, 1}, {10, 0}, {10, 1}, {5, 5}};
  REQUIRE(km.fit(pts).ok());
  pts[4] = Eigen::Vector2f(nan, nan);  // same size, a point becomes invalid
  const auto r = km.fit(pts);
  REQUIRE(r.ok());
  CHECK(km.labels()[4] == KMeansResult<float>::no_label);
  CHECK(r.n_skipped == 1);
}
