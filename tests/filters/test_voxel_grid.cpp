// VoxelGrid against a std::map oracle (floor(p / leaf) per axis, in long double), for float and
// double input views, ordinary and pathological extents.
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <tuple>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/filters/voxel_grid.hpp"

using namespace lidarloc;

namespace {
template <typename T>
struct P4 {
  T x, y, z;
  float intensity;
};

struct OracleVoxel {
  long double sx = 0, sy = 0, sz = 0, si = 0;
  std::uint32_t n = 0;
  std::size_t first = 0;  // input position of the first point
  std::vector<std::uint32_t> members;
};

/// Voxels keyed by floor(p · (1/leaf)) (the library's definition), in input-order of first point.
template <typename T>
std::vector<OracleVoxel> oracle(const std::vector<P4<T>>& pts, double leaf, const std::vector<std::uint32_t>* subset = nullptr) {
  std::map<std::tuple<double, double, double>, OracleVoxel> m;
  const double inv = 1.0 / leaf;
  const std::size_t n = subset ? subset->size() : pts.size();
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t i = subset ? (*subset)[k] : std::uint32_t(k);
    const P4<T>& p = pts[i];
    if (!std::isfinite(double(p.x)) || !std::isfinite(double(p.y)) || !std::isfinite(double(p.z))) continue;
    const auto key = std::make_tuple(std::floor(double(p.x) * inv) + 0.0, std::floor(double(p.y) * inv) + 0.0,
                                     std::floor(double(p.z) * inv) + 0.0);
    auto it = m.find(key);
    if (it == m.end()) {
      it = m.emplace(key, OracleVoxel{}).first;
      it->second.first = k;
    }
    OracleVoxel& v = it->second;
    v.sx += p.x, v.sy += p.y, v.sz += p.z, v.si += p.intensity;
    ++v.n;
    v.members.push_back(i);
  }
  std::vector<OracleVoxel> out;
  for (auto& kv : m) out.push_back(kv.second);
  std::sort(out.begin(), out.end(), [](const OracleVoxel& a, const OracleVoxel& b) { return a.first < b.first; });
  return out;
}

template <typename T>
void check_against_oracle(const VoxelGrid& vg, const std::vector<OracleVoxel>& expect, const std::vector<P4<T>>&,
                          double tol) {
  REQUIRE(vg.size() == expect.size());
  const PointCloudf& c = vg.cloud();
  for (std::size_t v = 0; v < expect.size(); ++v) {
    const OracleVoxel& e = expect[v];
    CHECK(vg.counts()[v] == e.n);
    // The centroids are stored as float: allow the float rounding of the value on top of `tol`.
    const auto near = [&](float got, long double sum) {
      const double want = double(sum / e.n);
      return Approx(want).epsilon(0).margin(tol + std::abs(want) * double(std::numeric_limits<float>::epsilon()))
             == double(got);
    };
    CHECK(near(c.x[v], e.sx));
    CHECK(near(c.y[v], e.sy));
    CHECK(near(c.z[v], e.sz));
    if (c.has_intensity) CHECK(double(c.intensity[v]) == Approx(double(e.si / e.n)).margin(1e-3));
  }
}

template <typename T>
std::vector<P4<T>> clustered_points(std::size_t n, double spread, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<P4<T>> pts;
  while (pts.size() < n) {
    const double cx = rng.uniform(-spread, spread), cy = rng.uniform(-spread, spread), cz = rng.uniform(-1, 1);
    const std::size_t blob = 1 + rng.uniform_index(30);
    for (std::size_t j = 0; j < blob && pts.size() < n; ++j)
      pts.push_back({T(cx + rng.normal(0, 0.02)), T(cy + rng.normal(0, 0.02)), T(cz + rng.normal(0, 0.02)),
                     float(std::floor(rng.uniform(0, 256)))});
  }
  return pts;
}
}  // namespace

TEMPLATE_TEST_CASE("voxel grid centroids, counts and order match the oracle", "[filters][voxel]", float, double) {
  using S = TestType;
  for (std::size_t n : {1u, 2u, 100u, 2000u, 20000u}) {
    auto pts = clustered_points<S>(n, 15.0, 7 + n);
    if (n > 10) pts[3].y = std::numeric_limits<S>::quiet_NaN();  // skipped, counted
    VoxelGridParams p;
    p.leaf_size_m = 0.017;
    VoxelGrid vg(p);
    const VoxelGridResult r = vg.apply(make_point_view(pts));
    REQUIRE(r.ok());
    const auto expect = oracle(pts, p.leaf_size_m);
    CHECK(r.voxel_count == expect.size());
    CHECK(r.non_finite_count == (n > 10 ? 1u : 0u));
    CHECK(r.input_count == n);
    check_against_oracle(vg, expect, pts, std::is_same_v<S, float> ? 1e-5 : 1e-12);
  }
}

TEMPLATE_TEST_CASE("voxel grid keeps the source indices per voxel in input order", "[filters][voxel]", float, double) {
  auto pts = clustered_points<TestType>(3000, 3.0, 99);
  VoxelGridParams p;
  p.leaf_size_m = 0.05;
  p.keep_source_indices = true;
  VoxelGrid vg(p);
  REQUIRE(vg.apply(make_point_view(pts)).ok());
  const auto expect = oracle(pts, p.leaf_size_m);
  REQUIRE(vg.size() == expect.size());
  REQUIRE(vg.source_offsets().size() == vg.size() + 1);
  CHECK(vg.all_source_indices().size() == pts.size());
  for (std::size_t v = 0; v < vg.size(); ++v) {
    const IndexSpan s = vg.source_indices(v);
    CHECK(std::vector<std::uint32_t>(s.begin(), s.end()) == expect[v].members);
  }
}

TEST_CASE("voxel grid over a subset, with a minimum point count", "[filters][voxel]") {
  auto pts = clustered_points<float>(5000, 5.0, 5);
  std::vector<std::uint32_t> subset;
  for (std::uint32_t i = 0; i < pts.size(); i += 3) subset.push_back(i);
  VoxelGridParams p;
  p.leaf_size_m = 0.03;
  p.min_points_per_voxel = 3;
  p.keep_source_indices = true;
  VoxelGrid vg(p);
  const VoxelGridResult r = vg.apply(make_point_view(pts), subset);
  REQUIRE(r.ok());
  auto all = oracle(pts, p.leaf_size_m, &subset);
  std::vector<OracleVoxel> kept;
  std::size_t dropped = 0, dropped_pts = 0;
  for (auto& v : all) {
    if (v.n >= 3) kept.push_back(v);
    else ++dropped, dropped_pts += v.n;
  }
  CHECK(r.dropped_voxel_count == dropped);
  CHECK(r.dropped_point_count == dropped_pts);
  CHECK(dropped > 0);
  check_against_oracle(vg, kept, pts, 1e-5);
  for (std::size_t v = 0; v < vg.size(); ++v) {
    const IndexSpan s = vg.source_indices(v);
    CHECK(std::vector<std::uint32_t>(s.begin(), s.end()) == kept[v].members);
  }

  SECTION("empty subset, out-of-range subset") {
    CHECK(vg.apply(make_point_view(pts), IndexSpan{}).ok());
    CHECK(vg.size() == 0);
    std::vector<std::uint32_t> bad = {1, std::uint32_t(pts.size())};
    CHECK(vg.apply(make_point_view(pts), bad).status == VoxelGridStatus::index_out_of_range);
    CHECK(vg.size() == 0);
  }
}

TEMPLATE_TEST_CASE("voxel grid is correct for extents PCL's int32 index cannot hold", "[filters][voxel]", float, double) {
  using S = TestType;
  SECTION("tiny leaf: 1e-7 m over a 40 m cloud (4e8 voxels per axis)") {
    auto pts = clustered_points<S>(500, 20.0, 1);
    for (std::size_t i = 0; i + 1 < pts.size(); i += 2) pts[i + 1] = pts[i];  // exact duplicates share a voxel
    VoxelGridParams p;
    p.leaf_size_m = 1e-7;
    VoxelGrid vg(p);
    REQUIRE(vg.apply(make_point_view(pts)).ok());
    const auto expect = oracle(pts, p.leaf_size_m);
    CHECK(expect.size() <= 250);
    check_against_oracle(vg, expect, pts, 1e-9);
  }
  SECTION("huge extent: points at ±1e7 m (map frame far from the origin) at 1 mm") {
    std::vector<P4<S>> pts;
    Rng rng(2);
    for (int i = 0; i < 400; ++i) {
      const double cx = (i % 2 ? 1e7 : -1e7) + rng.uniform(0, 1);
      pts.push_back({S(cx), S(rng.uniform(0, 0.01)), S(0.5), 100.f});
      pts.push_back(pts.back());
    }
    VoxelGridParams p;
    p.leaf_size_m = 1e-3;
    VoxelGrid vg(p);
    REQUIRE(vg.apply(make_point_view(pts)).ok());
    const auto expect = oracle(pts, p.leaf_size_m);
    check_against_oracle(vg, expect, pts, 1e-6 * 1e7);
    for (std::size_t v = 0; v < vg.size(); ++v) CHECK(vg.counts()[v] % 2 == 0);
  }
  SECTION("extreme magnitudes: 1e30 with a 1e-3 leaf") {
    std::vector<P4<S>> pts = {{S(1e30), S(-1e30), S(0), 1.f}, {S(1e30), S(-1e30), S(0), 3.f}, {S(-1e30), S(5), S(0), 2.f}};
    VoxelGridParams p;
    p.leaf_size_m = 1e-3;
    VoxelGrid vg(p);
    REQUIRE(vg.apply(make_point_view(pts)).ok());
    REQUIRE(vg.size() == 2);
    CHECK(vg.counts()[0] == 2);
    CHECK(vg.cloud().intensity[0] == 2.f);
    CHECK(double(vg.cloud().x[0]) == Approx(double(S(1e30))));
  }
}

TEST_CASE("voxel grid refuses a quotient beyond the double range, clearly", "[filters][voxel]") {
  std::vector<P4<double>> pts = {{1e300, 0, 0, 0.f}, {1, 2, 3, 0.f}};
  VoxelGridParams p;
  p.leaf_size_m = 1e-10;  // 1e300 / 1e-10 = 1e310 > DBL_MAX
  VoxelGrid vg(p);
  const VoxelGridResult r = vg.apply(make_point_view(pts));
  CHECK(r.status == VoxelGridStatus::coordinate_overflow);
  CHECK(std::string(r.reason).find("double range") != std::string::npos);
  CHECK(vg.size() == 0);
  CHECK(std::string(to_string(r.status)) == "coordinate_overflow");

  // A finite quotient whose centroid the float output cannot hold is refused the same way.
  std::vector<P4<double>> far = {{1e300, 0, 0, 0.f}, {1e300, 0, 0, 0.f}};
  p.leaf_size_m = 1e290;
  vg.set_params(p);
  const VoxelGridResult f = vg.apply(make_point_view(far));
  CHECK(f.status == VoxelGridStatus::coordinate_overflow);
  CHECK(std::string(f.reason).find("float range") != std::string::npos);
  CHECK(vg.size() == 0);
}

TEST_CASE("voxel grid validates the leaf size and handles empty and all-NaN input", "[filters][voxel]") {
  std::vector<P4<float>> pts = {{1, 2, 3, 5.f}};
  for (double leaf : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity(), 1e-320}) {
    VoxelGridParams p;
    p.leaf_size_m = leaf;
    CHECK(p.invalid_reason() != nullptr);
    VoxelGrid vg(p);
    const VoxelGridResult r = vg.apply(make_point_view(pts));
    CHECK(r.status == VoxelGridStatus::invalid_params);
    CHECK(std::string(r.reason).find("leaf_size_m") != std::string::npos);
  }
  VoxelGridParams p;
  p.min_points_per_voxel = 0;
  CHECK(std::string(p.invalid_reason()).find("min_points_per_voxel") != std::string::npos);

  VoxelGrid vg;
  CHECK(vg.apply(PointView{}).ok());
  CHECK(vg.size() == 0);
  std::vector<P4<float>> nan(100, P4<float>{std::nanf(""), 0, 0, 1.f});
  const VoxelGridResult r = vg.apply(make_point_view(nan));
  CHECK(r.ok());
  CHECK(r.non_finite_count == 100);
  CHECK(vg.size() == 0);
}

TEST_CASE("voxel grid: negative coordinates, boundaries and reuse across frames", "[filters][voxel]") {
  // floor, not truncation: −0.5 and 0.5 land in different voxels, −0.0 and +0.0 in the same.
  std::vector<P4<float>> pts = {{-0.5f, 0, 0, 0}, {0.5f, 0, 0, 0}, {-0.0f, 0, 0, 0}, {0.0f, 0, 0, 0}, {1.0f, 0, 0, 0}};
  VoxelGridParams p;
  p.leaf_size_m = 1.0;
  VoxelGrid vg(p);
  REQUIRE(vg.apply(make_point_view(pts)).ok());
  REQUIRE(vg.size() == 3);  // {-0.5}, {0.5, -0, +0}, {1.0}
  CHECK(vg.counts()[0] == 1);
  CHECK(vg.counts()[1] == 3);
  CHECK(vg.cloud().x[1] == Approx(0.5f / 3));
  CHECK(vg.counts()[2] == 1);
  CHECK(vg.cloud().has_intensity);

  // Same input twice → identical output; a smaller frame afterwards is not polluted.
  auto big = clustered_points<float>(4000, 4.0, 3);
  VoxelGridParams pa;
  pa.leaf_size_m = 0.02;
  pa.keep_source_indices = true;
  VoxelGrid a(pa);
  a.apply(make_point_view(big));
  const PointCloudf first = a.cloud();
  a.apply(make_point_view(pts));
  CHECK(a.size() == 4);  // leaf 0.02: every point of `pts` alone, except −0 and +0
  a.apply(make_point_view(big));
  CHECK(a.cloud().x == first.x);
  CHECK(a.cloud().intensity == first.intensity);
}
