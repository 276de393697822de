// Every search backend against a brute-force oracle written here (fixed seeds): radius search,
// k-NN with ties, subsets, NaN points, empty clouds, degenerate and huge extents.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/search.hpp"

#if !LIDARLOC_HAS_KDTREE_SEARCH
#error "the test build has exceptions and nanoflann: search.hpp should have included the k-d tree backend"
#endif

using namespace lidarloc;

namespace {
struct P3 {
  float x, y, z;
};

/// Blobs and a uniform background, a few exact duplicates and NaN points.
std::vector<P3> test_cloud(std::size_t n, double spread, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<P3> pts;
  while (pts.size() < n) {
    if (rng.uniform01() < 0.3) {
      pts.push_back({float(rng.uniform(-spread, spread)), float(rng.uniform(-spread, spread)), float(rng.uniform(-1, 1))});
      continue;
    }
    const double cx = rng.uniform(-spread, spread), cy = rng.uniform(-spread, spread), cz = rng.uniform(-1, 1);
    const std::size_t blob = 1 + rng.uniform_index(40);
    for (std::size_t j = 0; j < blob && pts.size() < n; ++j)
      pts.push_back({float(cx + rng.normal(0, 0.1)), float(cy + rng.normal(0, 0.1)), float(cz + rng.normal(0, 0.05))});
  }
  for (std::size_t i = 10; i + 1 < pts.size(); i += 97) pts[i + 1] = pts[i];  // exact duplicates: k-NN ties
  for (std::size_t i = 5; i < pts.size(); i += 211) pts[i].y = std::numeric_limits<float>::quiet_NaN();
  return pts;
}

template <typename Scalar>
struct Oracle {
  std::vector<Eigen::Matrix<Scalar, 3, 1>> p;
  std::vector<std::uint32_t> idx;
  Oracle(const std::vector<P3>& pts, const std::vector<std::uint32_t>* subset) {
    const std::size_t n = subset ? subset->size() : pts.size();
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t i = subset ? (*subset)[k] : std::uint32_t(k);
      if (!std::isfinite(pts[i].x) || !std::isfinite(pts[i].y) || !std::isfinite(pts[i].z)) continue;
      p.emplace_back(Scalar(pts[i].x), Scalar(pts[i].y), Scalar(pts[i].z));
      idx.push_back(i);
    }
  }
  static Scalar d2(const Eigen::Matrix<Scalar, 3, 1>& a, const Eigen::Matrix<Scalar, 3, 1>& q) {
    const Scalar dx = a.x() - q.x(), dy = a.y() - q.y(), dz = a.z() - q.z();
    return dx * dx + dy * dy + dz * dz;
  }
  std::vector<std::uint32_t> radius(const Eigen::Matrix<Scalar, 3, 1>& q, Scalar r) const {
    std::vector<std::uint32_t> out;
    if (!(r >= 0)) return out;
    for (std::size_t k = 0; k < p.size(); ++k)
      if (d2(p[k], q) <= r * r) out.push_back(idx[k]);
    std::sort(out.begin(), out.end());
    return out;
  }
  std::vector<std::pair<Scalar, std::uint32_t>> knn(const Eigen::Matrix<Scalar, 3, 1>& q, std::size_t k) const {
    std::vector<std::pair<Scalar, std::uint32_t>> all;
    for (std::size_t j = 0; j < p.size(); ++j) all.emplace_back(d2(p[j], q), idx[j]);
    std::sort(all.begin(), all.end());
    all.resize(std::min(k, all.size()));
    return all;
  }
};

template <typename Backend>
void configure(Backend&, double) {}
template <typename S>
void configure(UniformGridSearch<S>& g, double factor) {
  UniformGridSearchParams p;
  p.radius_m = 0.42;
  p.cell_size_factor = factor;
  g.set_params(p);
}

template <typename Backend>
void check_backend(const std::vector<P3>& pts, const std::vector<std::uint32_t>* subset, double factor,
                   std::uint64_t seed) {
  using S = typename Backend::Scalar;
  using V = typename Backend::Vector3;
  Backend b;
  configure(b, factor);
  const PointView view = make_point_view(pts);
  const SearchBuildResult r = subset ? b.build(view, *subset) : b.build(view);
  REQUIRE(r.ok());
  const Oracle<S> o(pts, subset);
  CHECK(b.size() == o.p.size());
  CHECK(r.indexed_count == o.p.size());
  CHECK(r.non_finite_count == r.input_count - o.p.size());

  Rng rng(seed);
  std::vector<std::uint32_t> got;
  std::vector<std::uint32_t> knn_i(64);
  std::vector<S> knn_d(64);
  for (int t = 0; t < 150; ++t) {
    V q;
    if (t % 3 == 0 && !o.p.empty()) q = o.p[rng.uniform_index(std::uint32_t(o.p.size()))];  // a cloud point
    else {  // anywhere, also outside (named draws: a call's argument order is unspecified; g++'s order)
      const double z = rng.uniform(-2, 2), y = rng.uniform(-12, 12), x = rng.uniform(-12, 12);
      q = V(S(x), S(y), S(z));
    }
    for (S radius : {S(0), S(0.05), S(0.42), S(1.3), S(6)}) {
      b.radius_search(q, radius, got);
      std::sort(got.begin(), got.end());
      REQUIRE(got == o.radius(q, radius));
    }
    for (std::size_t k : {std::size_t(1), std::size_t(7), std::size_t(40)}) {
      const std::size_t n = b.knn_search(q, k, knn_i.data(), knn_d.data());
      const auto expect = o.knn(q, k);
      REQUIRE(n == expect.size());
      for (std::size_t j = 0; j < n; ++j) {
        CHECK(knn_i[j] == expect[j].second);
        // Same neighbours, but the backends may round the squared distance differently (e.g.
        // aarch64 contracts a*b + c into one FMA): equal to a few ulps, not bit for bit.
        CHECK(knn_d[j] == Approx(expect[j].first).epsilon(1e-5).margin(1e-9));
      }
    }
  }
  // for_each_in_radius reports the oracle's squared distances (to a few ulps: see above).
  if (!o.p.empty()) {
    const V q = o.p[0];
    std::size_t calls = 0;
    b.for_each_in_radius(q, S(0.5), [&](std::uint32_t i, S d2) {
      ++calls;
      const auto it = std::find(o.idx.begin(), o.idx.end(), i);
      REQUIRE(it != o.idx.end());
      CHECK(d2 == Approx(Oracle<S>::d2(o.p[std::size_t(it - o.idx.begin())], q)).epsilon(1e-5).margin(1e-9));
    });
    CHECK(calls == o.radius(q, S(0.5)).size());
  }
}
}  // namespace

TEMPLATE_TEST_CASE("search backends agree with brute force", "[search]", UniformGridSearch<float>,
                   UniformGridSearch<double>, KdTreeSearch<float>, KdTreeSearch<double>, BruteForceSearch<float>,
                   BruteForceSearch<double>) {
  static_assert(is_neighbor_search_v<TestType>, "backend must satisfy the interface");
  const auto pts = test_cloud(1500, 8.0, 42);
  SECTION("whole cloud") { check_backend<TestType>(pts, nullptr, 2.0, 1); }
  SECTION("whole cloud, grid cells of one radius") { check_backend<TestType>(pts, nullptr, 1.0, 2); }
  SECTION("whole cloud, grid cells much smaller than the radius") { check_backend<TestType>(pts, nullptr, 0.3, 3); }
  SECTION("subset: results are view indices") {
    std::vector<std::uint32_t> subset;
    for (std::int64_t i = std::int64_t(pts.size()) - 1; i >= 0; i -= 4) subset.push_back(std::uint32_t(i));
    check_backend<TestType>(pts, &subset, 2.0, 4);
  }
  SECTION("tiny clouds") {
    check_backend<TestType>(test_cloud(1, 1.0, 5), nullptr, 2.0, 5);
    check_backend<TestType>(test_cloud(17, 1.0, 6), nullptr, 2.0, 6);
  }
}

TEMPLATE_TEST_CASE("search backends on empty, all-NaN and degenerate input", "[search]", UniformGridSearch<float>,
                   KdTreeSearch<float>, BruteForceSearch<float>) {
  TestType b;
  std::vector<std::uint32_t> out = {1, 2, 3};
  std::uint32_t ki[4];
  float kd[4];
  const Eigen::Vector3f q(0, 0, 0);

  REQUIRE(b.build(PointView{}).ok());
  CHECK(b.size() == 0);
  CHECK(b.radius_search(q, 1.f, out) == 0);
  CHECK(out.empty());
  CHECK(b.knn_search(q, 4, ki, kd) == 0);

  std::vector<P3> nan(30, P3{std::nanf(""), 0, 0});
  const SearchBuildResult r = b.build(make_point_view(nan));
  REQUIRE(r.ok());
  CHECK(r.non_finite_count == 30);
  CHECK(b.size() == 0);
  CHECK(b.radius_search(q, 100.f, out) == 0);

  // All points identical: one cell, k-NN ties broken by index.
  std::vector<P3> same(50, P3{1, 2, 3});
  REQUIRE(b.build(make_point_view(same)).ok());
  CHECK(b.radius_search(Eigen::Vector3f(1, 2, 3), 0.f, out) == 50);
  REQUIRE(b.knn_search(Eigen::Vector3f(1, 2, 3), 4, ki, kd) == 4);
  CHECK(std::vector<std::uint32_t>(ki, ki + 4) == std::vector<std::uint32_t>{0, 1, 2, 3});

  // Negative / NaN radius and NaN query find nothing.
  CHECK(b.radius_search(Eigen::Vector3f(1, 2, 3), -1.f, out) == 0);
  CHECK(b.radius_search(Eigen::Vector3f(1, 2, 3), std::nanf(""), out) == 0);
  CHECK(b.radius_search(Eigen::Vector3f(std::nanf(""), 2, 3), 1.f, out) == 0);
  CHECK(b.knn_search(Eigen::Vector3f(std::nanf(""), 2, 3), 4, ki, kd) == 0);

  // A bad subset is reported, not read.
  std::vector<std::uint32_t> bad = {0, 50};
  const SearchBuildResult rb = b.build(make_point_view(same), bad);
  CHECK(rb.status == SearchStatus::index_out_of_range);
  CHECK(b.size() == 0);
  CHECK(std::string(to_string(rb.status)) == "index_out_of_range");
}

TEST_CASE("uniform grid: any extent, any radius", "[search][grid]") {
  SECTION("extent of 1e6 cells per axis is folded into fewer, larger cells") {
    std::vector<P3> pts;
    Rng rng(9);
    for (int i = 0; i < 300; ++i) pts.push_back({float(rng.uniform(-5e4, 5e4)), float(rng.uniform(-1, 1)), 0.f});
    pts.push_back({-5e4f, 0, 0});
    pts.push_back({-5e4f + 0.01f, 0, 0});
    UniformGridSearch<float> g(UniformGridSearchParams{0.01, 2.0});
    REQUIRE(g.build(make_point_view(pts)).ok());
    CHECK(g.cell_size() > 0.02);  // enlarged: 1e5 m / 0.02 m cells would exceed 2^21 per axis
    const Oracle<float> o(pts, nullptr);
    std::vector<std::uint32_t> got;
    for (std::size_t i = 0; i < pts.size(); i += 5) {
      g.radius_search(o.p[i], 0.01f, got);
      std::sort(got.begin(), got.end());
      CHECK(got == o.radius(o.p[i], 0.01f));
    }
  }
  SECTION("double coordinates whose extent overflows fall back to one cell") {
    std::vector<Eigen::Vector3d> raw = {{1e308, 0, 0}, {-1e308, 0, 0}, {1, 2, 3}, {1, 2, 3.5}};
    struct D {
      double x, y, z;
    };
    std::vector<D> pts;
    for (const auto& p : raw) pts.push_back({p.x(), p.y(), p.z()});
    UniformGridSearch<double> g;
    REQUIRE(g.build(make_point_view(pts)).ok());
    std::vector<std::uint32_t> got;
    CHECK(g.radius_search(Eigen::Vector3d(1, 2, 3), 0.6, got) == 2);
    std::uint32_t ki[2];
    double kd[2];
    REQUIRE(g.knn_search(Eigen::Vector3d(1e308, 0, 0), 2, ki, kd) == 2);
    CHECK(ki[0] == 0);
  }
  SECTION("invalid parameters are reported by name") {
    UniformGridSearchParams p;
    p.radius_m = 0;
    CHECK(validate(p).message().find("radius_m") != std::string::npos);
    UniformGridSearch<float> g(p);
    std::vector<P3> pts = {{0, 0, 0}};
    CHECK(g.build(make_point_view(pts)).status == SearchStatus::invalid_params);
    p = {};
    p.cell_size_factor = -1;
    CHECK(validate(p).message().find("cell_size_factor") != std::string::npos);
  }
}

TEST_CASE("uniform grid consuming queries remove exactly what they accept", "[search][grid]") {
  const auto pts = test_cloud(800, 3.0, 77);
  const Oracle<float> o(pts, nullptr);
  UniformGridSearch<float> g(UniformGridSearchParams{0.3, 1.0001});
  REQUIRE(g.build(make_point_view(pts)).ok());
  std::vector<bool> live(pts.size(), true);
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (!std::isfinite(pts[i].y)) live[i] = false;
  Rng rng(3);
  std::size_t removed_total = 0;
  for (int t = 0; t < 200; ++t) {
    const std::uint32_t at = o.idx[rng.uniform_index(std::uint32_t(o.idx.size()))];
    const Eigen::Vector3f q = g.point(at);
    // Accept every other candidate by index parity; the rest stay live.
    std::vector<std::uint32_t> seen;
    const auto accept = [&](std::uint32_t j, float) {
      seen.push_back(j);
      return (j + std::uint32_t(t)) % 2 == 0;
    };
    const std::size_t removed = (t % 2) ? g.consume_near(at, 0.29f, accept) : g.consume_in_radius(q, 0.29f, accept);
    std::vector<std::uint32_t> expect;
    for (std::uint32_t j : o.radius(q, 0.29f))
      if (live[j]) expect.push_back(j);
    std::sort(seen.begin(), seen.end());
    REQUIRE(seen == expect);
    std::size_t n = 0;
    for (std::uint32_t j : expect)
      if ((j + std::uint32_t(t)) % 2 == 0) live[j] = false, ++n;
    CHECK(removed == n);
    removed_total += n;
  }
  CHECK(removed_total > 100);
  // Ordinary queries still see every point; restore() makes all live again.
  std::vector<std::uint32_t> got;
  g.radius_search(o.p[0], 0.29f, got);
  std::sort(got.begin(), got.end());
  CHECK(got == o.radius(o.p[0], 0.29f));
  g.restore();
  std::size_t seen_after = 0;
  g.consume_in_radius(o.p[0], 100.f, [&](std::uint32_t, float) { return ++seen_after, true; });
  CHECK(seen_after == o.p.size());
  // consume() of a seed, then nothing is left within any radius around it except others.
  g.restore();
  g.consume(o.idx[0]);
  bool saw_seed = false;
  g.consume_in_radius(o.p[0], 0.f, [&](std::uint32_t j, float) { return saw_seed = saw_seed || j == o.idx[0], false; });
  CHECK_FALSE(saw_seed);
}

TEST_CASE("k-d tree backend follows the nanoflann 1.4 API and parameters", "[search][kdtree]") {
  const auto pts = test_cloud(500, 2.0, 8);
  KdTreeSearchParams p;
  p.leaf_max_size = 1;
  KdTreeSearch<float> a(p);
  KdTreeSearch<float> b;
  REQUIRE(a.build(make_point_view(pts)).ok());
  REQUIRE(b.build(make_point_view(pts)).ok());
  std::vector<std::uint32_t> ra, rb;
  for (std::size_t i = 0; i < pts.size(); i += 11) {
    if (!std::isfinite(pts[i].y)) continue;
    const Eigen::Vector3f q(pts[i].x, pts[i].y, pts[i].z);
    a.radius_search(q, 0.3f, ra);
    b.radius_search(q, 0.3f, rb);
    std::sort(ra.begin(), ra.end());
    std::sort(rb.begin(), rb.end());
    CHECK(ra == rb);
  }
  KdTreeSearch<float> moved(std::move(a));  // the tree lives on the heap: still valid after a move
  moved.radius_search(Eigen::Vector3f(pts[0].x, pts[0].y, pts[0].z), 0.3f, ra);
  CHECK(!ra.empty());
  p.leaf_max_size = 0;
  KdTreeSearch<float> bad(p);
  CHECK(bad.build(make_point_view(pts)).status == SearchStatus::invalid_params);
}
