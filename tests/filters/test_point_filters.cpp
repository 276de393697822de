// Point filters (intensity, non-finite, range, box) against brute-force oracles written here.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/point_buffer.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/filters.hpp"
#include "filters/filter_test_support.hpp"
#include "support/test_data.hpp"

using namespace lidarloc;
using lidarloc_test::apply_to;

namespace {
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

struct Pt {
  float x, y, z, intensity;
  std::uint16_t ring;
};

/// Random points in a 20 m cube, intensities 0–255, a few NaN/inf coordinates and intensities.
std::vector<Pt> random_points(std::size_t n, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<Pt> pts(n);
  for (std::size_t i = 0; i < n; ++i) {
    Pt& p = pts[i];
    p.x = float(rng.uniform(-10, 10));
    p.y = float(rng.uniform(-10, 10));
    p.z = float(rng.uniform(-10, 10));
    p.intensity = float(std::floor(rng.uniform(0, 256)));
    p.ring = std::uint16_t(i % 16);
    const std::uint32_t r = rng.uniform_index(40);
    if (r == 0) p.x = kNaN;
    if (r == 1) p.z = kInf;
    if (r == 2) p.intensity = kNaN;
  }
  return pts;
}

bool finite_xyz(const Pt& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

template <typename Keep>
std::vector<std::uint32_t> oracle(const std::vector<Pt>& pts, const std::vector<std::uint32_t>* subset, Keep keep) {
  std::vector<std::uint32_t> out;
  const std::size_t n = subset ? subset->size() : pts.size();
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t i = subset ? (*subset)[k] : std::uint32_t(k);
    if (keep(pts[i])) out.push_back(i);
  }
  return out;
}
}  // namespace

TEST_CASE("intensity filter keeps exactly the points at or above the threshold", "[filters][intensity]") {
  // Sizes around the 16-point mask and 256-point block boundaries exercise every code path.
  for (std::size_t n : {0u, 1u, 15u, 16u, 17u, 255u, 256u, 257u, 1000u, 4099u}) {
    const auto pts = random_points(n, 100 + n);
    const PointView v = make_point_view(pts);
    for (float thr : {0.f, 101.f, 200.5f, 255.f, 300.f}) {
      IntensityFilterParams p;
      p.min_intensity = thr;
      p.drop_non_finite = false;
      std::vector<std::uint32_t> out;
      const FilterResult r = apply_to(IntensityFilter(p), v, out);
      REQUIRE(r.ok());
      const auto expect = oracle(pts, nullptr, [&](const Pt& q) { return q.intensity >= thr; });
      CHECK(out == expect);
      CHECK(r.kept_count == expect.size());
      CHECK(r.input_count == n);

      p.drop_non_finite = true;
      apply_to(IntensityFilter(p), v, out);
      CHECK(out == oracle(pts, nullptr, [&](const Pt& q) { return q.intensity >= thr && finite_xyz(q); }));
    }
  }
}

TEST_CASE("intensity filter reads any intensity type and any layout", "[filters][intensity]") {
  const auto pts = random_points(777, 3);
  std::vector<std::uint8_t> i8(pts.size());
  std::vector<std::uint16_t> i16(pts.size());
  std::vector<double> id(pts.size());
  std::vector<float> xs(pts.size()), ys(pts.size()), zs(pts.size()), fi(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const float v = std::isnan(pts[i].intensity) ? 0.f : pts[i].intensity;
    i8[i] = std::uint8_t(v);
    i16[i] = std::uint16_t(v * 100);
    id[i] = v;
    fi[i] = v;
    xs[i] = pts[i].x, ys[i] = pts[i].y, zs[i] = pts[i].z;
  }
  IntensityFilterParams p;
  p.min_intensity = 120;
  p.drop_non_finite = false;
  const PointView soa = view_of_arrays(pts.size(), xs.data(), ys.data(), zs.data(), fi.data());  // contiguous floats
  std::vector<std::uint32_t> a, b, c, d;
  REQUIRE(apply_to(IntensityFilter(p), soa, a).ok());
  REQUIRE(apply_to(IntensityFilter(p), soa.with_intensity(field_of_array(i8.data())), b).ok());
  REQUIRE(apply_to(IntensityFilter(p), soa.with_intensity(field_of_array(id.data())), c).ok());
  CHECK(a == b);
  CHECK(a == c);
  p.min_intensity = 12000;  // uint16 = 100 × value
  REQUIRE(apply_to(IntensityFilter(p), soa.with_intensity(field_of_array(i16.data())), d).ok());
  CHECK(a == d);
  CHECK(!a.empty());
}

TEST_CASE("intensity filter over a subset and into a cloud", "[filters][intensity]") {
  const auto pts = random_points(600, 11);
  const PointView v = make_point_view(pts);
  std::vector<std::uint32_t> subset;
  for (std::uint32_t i = 599;; i -= 3) {  // descending, so the output order must follow the subset
    subset.push_back(i);
    if (i < 3) break;
  }
  IntensityFilterParams p;
  std::vector<std::uint32_t> out;
  REQUIRE(apply_to(IntensityFilter(p), v, subset, out).ok());
  CHECK(out == oracle(pts, &subset, [&](const Pt& q) { return q.intensity >= p.min_intensity && finite_xyz(q); }));

  SECTION("an empty subset examines nothing (it is not 'all points')") {
    const FilterResult r = apply_to(IntensityFilter(p), v, IndexSpan{}, out);
    CHECK(r.ok());
    CHECK(out.empty());
    CHECK(r.input_count == 0);
  }
  SECTION("an out-of-range subset is an error, not a read past the end") {
    std::vector<std::uint32_t> bad = {0, 600};
    const FilterResult r = apply_to(IntensityFilter(p), v, bad, out);
    CHECK(r.status == FilterStatus::index_out_of_range);
    CHECK(out.empty());
    CHECK(std::string(r.reason).find("subset") != std::string::npos);
  }
  SECTION("cloud output copies the optional fields of the kept points") {
    PointCloudd cloud;
    REQUIRE(apply_to(IntensityFilter(p), v, subset, cloud).ok());
    REQUIRE(cloud.size() == out.size());
    REQUIRE(cloud.has_intensity);
    REQUIRE(cloud.has_ring);
    CHECK_FALSE(cloud.has_time);
    for (std::size_t k = 0; k < out.size(); ++k) {
      CHECK(cloud.x[k] == double(pts[out[k]].x));
      CHECK(cloud.z[k] == double(pts[out[k]].z));
      CHECK(cloud.intensity[k] == pts[out[k]].intensity);
      CHECK(cloud.ring[k] == pts[out[k]].ring);
    }
  }
}

TEST_CASE("intensity filter reports a missing intensity field and bad parameters", "[filters][intensity]") {
  std::vector<float> xs = {1, 2, 3}, ys = {0, 0, 0}, zs = {0, 0, 0};
  const PointView v = view_of_arrays(3, xs.data(), ys.data(), zs.data());
  std::vector<std::uint32_t> out = {7, 7};
  FilterResult r = apply_to(IntensityFilter(IntensityFilterParams{}), v, out);
  CHECK(r.status == FilterStatus::missing_field);
  CHECK(std::string(r.reason).find("intensity") != std::string::npos);
  CHECK(out.empty());
  PointCloudf cloud;
  CHECK(apply_to(IntensityFilter(IntensityFilterParams{}), v, cloud).status == FilterStatus::missing_field);

  IntensityFilterParams nan_thr;
  nan_thr.min_intensity = kNaN;
  CHECK(nan_thr.invalid_reason() != nullptr);
  std::vector<float> in = {1, 2, 3};
  r = apply_to(IntensityFilter(nan_thr), v.with_intensity(field_of_array(in.data())), out);
  CHECK(r.status == FilterStatus::invalid_params);
  CHECK(std::string(to_string(r.status)) == "invalid_params");

  // An empty view has no fields at all: nothing to filter, not an error.
  CHECK(apply_to(IntensityFilter(IntensityFilterParams{}), PointView{}, out).ok());
  CHECK(out.empty());
}

TEST_CASE("the output vector is reused without reallocation", "[filters][intensity]") {
  const auto pts = random_points(3000, 5);
  const PointView v = make_point_view(pts);
  std::vector<std::uint32_t> out;
  IntensityFilterParams p;
  p.min_intensity = 0;
  apply_to(IntensityFilter(p), v, out);
  const std::uint32_t* data = out.data();
  const std::size_t cap = out.capacity();
  for (float thr : {50.f, 0.f, 200.f, 10.f}) {
    p.min_intensity = thr;
    apply_to(IntensityFilter(p), v, out);
    CHECK(out.data() == data);
    CHECK(out.capacity() == cap);
  }
}

TEST_CASE("remove_non_finite drops NaN and inf coordinates only", "[filters][finite]") {
  const auto pts = random_points(1234, 8);
  const PointView v = make_point_view(pts);
  std::vector<std::uint32_t> out;
  REQUIRE(apply_to(FiniteFilter(), v, out).ok());
  CHECK(out == oracle(pts, nullptr, finite_xyz));
  CHECK(out.size() < pts.size());
  PointCloudf cloud;
  REQUIRE(apply_to(FiniteFilter(), v, cloud).ok());
  CHECK(cloud.size() == out.size());
  for (std::size_t k = 0; k < cloud.size(); ++k) CHECK(std::isfinite(cloud.x[k] + cloud.y[k] + cloud.z[k]));

  std::vector<Pt> all_nan(50, Pt{kNaN, kNaN, kNaN, 200.f, 0});
  REQUIRE(apply_to(FiniteFilter(), make_point_view(all_nan), out).ok());
  CHECK(out.empty());
}

TEST_CASE("range filter keeps the closed shell [min, max] around the centre", "[filters][range]") {
  const auto pts = random_points(2000, 21);
  const PointView v = make_point_view(pts);
  for (const Eigen::Vector3d& c : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(3, -2, 1)}) {
    for (const auto& mm : {std::pair<double, double>{0, 5}, {2, 8}, {4, std::numeric_limits<double>::infinity()}}) {
      RangeFilterParams p;
      p.min_range_m = mm.first;
      p.max_range_m = mm.second;
      p.centre_m = c;
      std::vector<std::uint32_t> out;
      REQUIRE(apply_to(RangeFilter(p), v, out).ok());
      const auto expect = oracle(pts, nullptr, [&](const Pt& q) {
        if (!finite_xyz(q)) return false;
        const double d2 = (Eigen::Vector3d(q.x, q.y, q.z) - c).squaredNorm();
        return d2 >= mm.first * mm.first && d2 <= mm.second * mm.second;
      });
      CHECK(out == expect);
      CHECK(!expect.empty());
    }
  }
  // A point exactly on the bounds is kept (inclusive).
  std::vector<Pt> edge = {{3, 4, 0, 0, 0}, {0, 0, 2, 0, 0}, {0, 0, 1.999f, 0, 0}};
  RangeFilterParams p;
  p.min_range_m = 2;
  p.max_range_m = 5;
  std::vector<std::uint32_t> out;
  apply_to(RangeFilter(p), make_point_view(edge), out);
  CHECK(out == std::vector<std::uint32_t>{0, 1});
}

TEST_CASE("range filter rejects bad parameters by name", "[filters][range]") {
  std::vector<std::uint32_t> out;
  const auto pts = random_points(10, 1);
  RangeFilterParams p;
  p.min_range_m = -1;
  CHECK(std::string(p.invalid_reason()).find("min_range_m") != std::string::npos);
  CHECK(apply_to(RangeFilter(p), make_point_view(pts), out).status == FilterStatus::invalid_params);
  p = {};
  p.min_range_m = 3;
  p.max_range_m = 2;
  CHECK(std::string(p.invalid_reason()).find("max_range_m") != std::string::npos);
  p = {};
  p.max_range_m = std::nan("");
  CHECK(p.invalid_reason() != nullptr);
  p = {};
  p.centre_m.x() = std::numeric_limits<double>::infinity();
  CHECK(std::string(p.invalid_reason()).find("centre_m") != std::string::npos);
  CHECK(RangeFilterParams{}.invalid_reason() == nullptr);
}

TEST_CASE("box filter crops inside or outside, bounds inclusive, NaN never kept", "[filters][box]") {
  const auto pts = random_points(2500, 33);
  const PointView v = make_point_view(pts);
  BoxFilterParams p;
  p.min_m = Eigen::Vector3d(-2, -5, -1);
  p.max_m = Eigen::Vector3d(4, 1, 3);
  const auto inside = [&](const Pt& q) {
    return q.x >= -2 && q.x <= 4 && q.y >= -5 && q.y <= 1 && q.z >= -1 && q.z <= 3;
  };
  std::vector<std::uint32_t> in_idx, out_idx;
  REQUIRE(apply_to(BoxFilter(p), v, in_idx).ok());
  CHECK(in_idx == oracle(pts, nullptr, [&](const Pt& q) { return finite_xyz(q) && inside(q); }));
  p.keep_inside = false;
  REQUIRE(apply_to(BoxFilter(p), v, out_idx).ok());
  CHECK(out_idx == oracle(pts, nullptr, [&](const Pt& q) { return finite_xyz(q) && !inside(q); }));
  CHECK(in_idx.size() + out_idx.size() == oracle(pts, nullptr, finite_xyz).size());

  // Unbounded axes: a default box keeps every finite point.
  std::vector<std::uint32_t> all;
  REQUIRE(apply_to(BoxFilter(BoxFilterParams{}), v, all).ok());
  CHECK(all == oracle(pts, nullptr, finite_xyz));

  BoxFilterParams bad;
  bad.min_m.y() = 0;
  bad.max_m.y() = -1;
  CHECK(std::string(bad.invalid_reason()).find("max_m") != std::string::npos);
  CHECK(apply_to(BoxFilter(bad), v, all).status == FilterStatus::invalid_params);
  bad = {};
  bad.min_m.z() = std::nan("");
  CHECK(apply_to(BoxFilter(bad), v, all).status == FilterStatus::invalid_params);
}

TEST_CASE("box filter over a double-precision view and a subset", "[filters][box]") {
  struct D {
    double x, y, z;
  };
  std::vector<D> pts;
  Rng rng(4);
  for (int i = 0; i < 300; ++i) pts.push_back({rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)});
  const PointView v = make_point_view(pts);
  std::vector<std::uint32_t> subset;
  for (std::uint32_t i = 0; i < 300; i += 2) subset.push_back(i);
  BoxFilterParams p;
  p.min_m = Eigen::Vector3d::Constant(-0.5);
  p.max_m = Eigen::Vector3d::Constant(0.5);
  std::vector<std::uint32_t> out;
  REQUIRE(apply_to(BoxFilter(p), v, subset, out).ok());
  std::vector<std::uint32_t> expect;
  for (std::uint32_t i : subset)
    if (std::abs(pts[i].x) <= 0.5 && std::abs(pts[i].y) <= 0.5 && std::abs(pts[i].z) <= 0.5) expect.push_back(i);
  CHECK(out == expect);
  PointCloudf cloud;
  REQUIRE(apply_to(BoxFilter(p), v, subset, cloud).ok());
  CHECK(cloud.size() == expect.size());
  CHECK_FALSE(cloud.has_intensity);
}

TEST_CASE("intensity filter on the real VLP-16 frame (uint8 reflectivity, 32-byte points)", "[filters][intensity][data]") {
  LIDARLOC_REQUIRE_DATA(path, "nebula-vlp16/1673400472138016708.pcd");
  // Read the PCD's binary payload in place (the format is fixed by SOURCE.md); the io module
  // owns PCD parsing, this test only needs the bytes.
  std::ifstream f(path, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::size_t data_at = text.find("DATA binary\n");
  REQUIRE(data_at != std::string::npos);
  const std::size_t off = data_at + std::strlen("DATA binary\n");
  const std::size_t n = 14831, step = 32;
  REQUIRE(text.size() >= off + n * step);
  const PointFieldDesc fields[] = {{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}, {"intensity", 12, 2, 1}};
  PointBufferLayout layout;
  layout.width = std::uint32_t(n);
  layout.point_step = std::uint32_t(step);
  layout.fields = fields;
  layout.field_count = 4;
  const Result<PointView> v = view_of_buffer(text.data() + off, n * step, layout);
  REQUIRE(v.ok());
  IntensityFilterParams p;
  p.min_intensity = 100;  // SOURCE.md: 2 210 points have intensity ≥ 100
  p.drop_non_finite = false;
  std::vector<std::uint32_t> out;
  REQUIRE(apply_to(IntensityFilter(p), *v, out).ok());
  CHECK(out.size() == 2210);
  std::size_t brute = 0;
  for (std::size_t i = 0; i < n; ++i) brute += static_cast<unsigned char>(text[off + i * step + 12]) >= 100 ? 1u : 0u;
  CHECK(out.size() == brute);
}
