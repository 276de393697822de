// Geometry building blocks: 3×3 symmetric eigen solvers (ours vs Eigen's), PCA on 50 / 500 /
// 5000 points, RANSAC plane on a 200-point beacon-stripe patch with 10 % outliers and on 2000
// points, circle fits and K-means at flange-locator sizes.
#include <cstdint>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <benchmark/benchmark.h>

#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/estimation/kmeans.hpp"
#include "lidarloc/geometry/circle.hpp"
#include "lidarloc/geometry/circle_ransac.hpp"
#include "lidarloc/geometry/pca.hpp"
#include "lidarloc/geometry/plane_ransac.hpp"
#include "lidarloc/geometry/symmetric_eigen.hpp"

using namespace lidarloc;

namespace {

/// Covariances of random planar-ish clusters: the matrices the beacon detector decomposes.
template <typename Scalar>
const std::vector<Eigen::Matrix<Scalar, 3, 3>>& covariance_pool() {
  static const std::vector<Eigen::Matrix<Scalar, 3, 3>> pool = [] {
    std::vector<Eigen::Matrix<Scalar, 3, 3>> v;
    Rng rng(1);
    for (int i = 0; i < 1024; ++i) {
      Eigen::Matrix3d g;
      for (int k = 0; k < 9; ++k) g(k / 3, k % 3) = rng.normal();
      const Eigen::Matrix3d q = Eigen::HouseholderQR<Eigen::Matrix3d>(g).householderQ();
      // Named draws in a fixed order (argument order is unspecified; this is g++'s).
      const double l3 = rng.uniform(1e-6, 1e-5), l2 = rng.uniform(0.001, 0.004), l1 = rng.uniform(0.01, 0.04);
      const Eigen::Vector3d l(l1, l2, l3);
      const Eigen::Matrix3d a = q * l.asDiagonal() * q.transpose();
      v.push_back((0.5 * (a + a.transpose())).cast<Scalar>());
    }
    return v;
  }();
  return pool;
}

template <typename Scalar>
void BM_Eigen3_Jacobi(benchmark::State& state) {
  const auto& pool = covariance_pool<Scalar>();
  std::size_t i = 0;
  for (auto _ : state) {
    auto e = symmetric_eigen3(pool[i++ & 1023u], Eigen3Method::jacobi);
    benchmark::DoNotOptimize(e);
  }
}
template <typename Scalar>
void BM_Eigen3_ClosedForm(benchmark::State& state) {
  const auto& pool = covariance_pool<Scalar>();
  std::size_t i = 0;
  for (auto _ : state) {
    auto e = symmetric_eigen3(pool[i++ & 1023u], Eigen3Method::closed_form);
    benchmark::DoNotOptimize(e);
  }
}
template <typename Scalar>
void BM_Eigen_SelfAdjointEigenSolver(benchmark::State& state) {
  const auto& pool = covariance_pool<Scalar>();
  std::size_t i = 0;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<Scalar, 3, 3>> es;
  for (auto _ : state) {
    es.compute(pool[i++ & 1023u]);
    benchmark::DoNotOptimize(es.eigenvectors());
  }
}
template <typename Scalar>
void BM_Eigen_ComputeDirect(benchmark::State& state) {
  const auto& pool = covariance_pool<Scalar>();
  std::size_t i = 0;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<Scalar, 3, 3>> es;
  for (auto _ : state) {
    es.computeDirect(pool[i++ & 1023u]);
    benchmark::DoNotOptimize(es.eigenvectors());
  }
}
BENCHMARK_TEMPLATE(BM_Eigen3_Jacobi, float);
BENCHMARK_TEMPLATE(BM_Eigen3_ClosedForm, float);
BENCHMARK_TEMPLATE(BM_Eigen_SelfAdjointEigenSolver, float);
BENCHMARK_TEMPLATE(BM_Eigen_ComputeDirect, float);
BENCHMARK_TEMPLATE(BM_Eigen3_Jacobi, double);
BENCHMARK_TEMPLATE(BM_Eigen3_ClosedForm, double);
BENCHMARK_TEMPLATE(BM_Eigen_SelfAdjointEigenSolver, double);
BENCHMARK_TEMPLATE(BM_Eigen_ComputeDirect, double);

/// A beacon stripe (0.17 m × 0.42 m, 3 mm noise) 6 m ahead, with a fraction of outliers.
PointCloudf stripe(std::size_t n, double outliers, std::uint64_t seed) {
  Rng rng(seed);
  PointCloudf c;
  for (std::size_t i = 0; i < n; ++i) {
    double x = 6.0 + rng.normal(0, 0.003), y = rng.uniform(-0.085, 0.085), z = rng.uniform(-0.21, 0.21);
    if (rng.uniform01() < outliers) x += rng.uniform(0.1, 0.5);
    c.push_back(float(x), float(y), float(z));
  }
  return c;
}

template <typename Scalar>
void BM_Pca(benchmark::State& state) {
  const PointCloudf c = stripe(std::size_t(state.range(0)), 0.0, 2);
  const PointView v = c.view();
  for (auto _ : state) {
    auto r = compute_pca<Scalar>(v);
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK_TEMPLATE(BM_Pca, float)->Arg(50)->Arg(500)->Arg(5000);
BENCHMARK_TEMPLATE(BM_Pca, double)->Arg(50)->Arg(500)->Arg(5000);

void BM_PcaSubset(benchmark::State& state) {
  const PointCloudf c = stripe(20000, 0.0, 3);
  std::vector<std::uint32_t> idx;
  for (std::uint32_t i = 0; i < 20000; i += 20000 / std::uint32_t(state.range(0))) idx.push_back(i);
  for (auto _ : state) {
    auto r = compute_pca<float>(c.view(), IndexSpan(idx));
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_PcaSubset)->Arg(50)->Arg(500);

void BM_PlaneRansac(benchmark::State& state) {
  const PointCloudf c = stripe(std::size_t(state.range(0)), 0.10, 4);
  PlaneRansacParams params;
  params.ransac.threshold = 0.03;  // 3× the VLP-16's ±3 cm... the beacon-detector setting
  PlaneRansac<float> fitter(params);
  std::uint64_t iters = 0;
  for (auto _ : state) {
    auto r = fitter.fit(c.view());
    iters += r.iterations;
    benchmark::DoNotOptimize(r);
  }
  state.counters["ransac_iters"] = double(iters) / double(state.iterations());
  state.counters["inliers"] = double(fitter.inliers().size());
}
BENCHMARK(BM_PlaneRansac)->Arg(200)->Arg(2000);

std::vector<Eigen::Vector2f> flange_rim(std::size_t n, std::size_t outliers) {
  Rng rng(5);
  std::vector<Eigen::Vector2f> pts;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = rng.uniform(0, 2 * 3.141592653589793);
    pts.emplace_back(float(0.07 * std::cos(a) + rng.normal(0, 0.002)), float(0.07 * std::sin(a) + rng.normal(0, 0.002)));
  }
  for (std::size_t i = 0; i < outliers; ++i) {
    const double y = rng.uniform(-0.2, 0.2), x = rng.uniform(-0.2, 0.2);  // fixed order (g++'s)
    pts.emplace_back(float(x), float(y));
  }
  return pts;
}

void BM_CircleFixedRadius20(benchmark::State& state) {
  const auto pts = flange_rim(20, 0);
  for (auto _ : state) {
    auto r = fit_circle_fixed_radius<float>(pts, 0.07f);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_CircleFixedRadius20);

void BM_CircleGeometric20(benchmark::State& state) {
  const auto pts = flange_rim(20, 0);
  for (auto _ : state) {
    auto r = fit_circle_geometric<float>(pts);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_CircleGeometric20);

void BM_CircleRansacKnownRadius(benchmark::State& state) {
  const auto pts = flange_rim(20, 5);
  CircleRansacParams params;
  params.ransac.threshold = 0.005;
  params.known_radius = 0.07;
  CircleRansac<float> fitter(params);
  for (auto _ : state) {
    auto r = fitter.fit(pts);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_CircleRansacKnownRadius);

void BM_KMeans2_Flange(benchmark::State& state) {
  Rng rng(6);
  std::vector<Eigen::Vector2f> pts;
  for (int i = 0; i < 6; ++i) {
    for (const Eigen::Vector2d& centre : {Eigen::Vector2d(420, 300), Eigen::Vector2d(880, 310)}) {
      const double ny = rng.normal(0, 4), nx = rng.normal(0, 4);  // named draws in a fixed order (g++'s)
      pts.emplace_back(float(centre.x() + nx), float(centre.y() + ny));
    }
  }
  KMeans2<float> km;  // k = 2, 10 restarts, 200 iterations (paper 003)
  for (auto _ : state) {
    const auto r = km.fit(pts);
    benchmark::DoNotOptimize(r.inertia);
  }
}
BENCHMARK(BM_KMeans2_Flange);

}  // namespace

BENCHMARK_MAIN();
