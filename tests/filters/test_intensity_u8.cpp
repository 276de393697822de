// Intensity filter over a uint8 intensity column (a VLP-16's native reflectivity byte): the byte
// fast path (16-byte compares, 64-point skip) against a brute-force oracle that converts each
// byte to float and compares with the float threshold — random bytes, thresholds that are
// non-integers, negative, zero, above 255 and infinite, NaN coordinates, subsets, lengths around
// the 16 / 64 / 256 boundaries, and a strided (array-of-structs) column that takes the masks.
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/filters/intensity_filter.hpp"
#include "filters/filter_test_support.hpp"

namespace {

struct U8FilterCloud {
  std::vector<float> x, y, z;
  std::vector<std::uint8_t> refl;
  lidarloc::PointView view() const {
    return lidarloc::view_of_arrays(x.size(), x.data(), y.data(), z.data(), refl.data());
  }
};

/// Bytes mostly 0–100 with runs of 101–255 (a reflective frame), or uniform 0–255; a few NaN
/// and inf coordinates.
U8FilterCloud u8_filter_cloud(std::size_t n, std::uint64_t seed, bool uniform) {
  lidarloc::Rng rng(seed);
  U8FilterCloud c;
  c.x.resize(n);
  c.y.resize(n);
  c.z.resize(n);
  c.refl.resize(n);
  std::size_t run = 0;
  for (std::size_t i = 0; i < n; ++i) {
    c.x[i] = float(rng.uniform(-5, 5));
    c.y[i] = float(rng.uniform(-5, 5));
    c.z[i] = float(rng.uniform(-1, 2));
    if (uniform) {
      c.refl[i] = std::uint8_t(rng.uniform_index(256));
    } else {
      if (run == 0 && rng.uniform_index(70) == 0) run = 1 + rng.uniform_index(8);
      c.refl[i] = run > 0 ? std::uint8_t(101 + rng.uniform_index(155)) : std::uint8_t(rng.uniform_index(101));
      if (run > 0) --run;
    }
    const std::uint32_t r = rng.uniform_index(200);
    if (r == 0) c.x[i] = std::numeric_limits<float>::quiet_NaN();
    if (r == 1) c.z[i] = std::numeric_limits<float>::infinity();
  }
  return c;
}

/// The float semantics: float(byte) >= threshold, non-finite x, y, z dropped when asked.
std::vector<std::uint32_t> u8_filter_oracle(const U8FilterCloud& c, const std::vector<std::uint32_t>& ids,
                                            float thr, bool finite_only) {
  std::vector<std::uint32_t> out;
  for (const std::uint32_t i : ids) {
    const bool finite = std::isfinite(c.x[i]) && std::isfinite(c.y[i]) && std::isfinite(c.z[i]);
    if (static_cast<float>(c.refl[i]) >= thr && (finite || !finite_only)) out.push_back(i);
  }
  return out;
}

std::vector<float> u8_filter_thresholds(lidarloc::Rng& rng) {
  std::vector<float> t = {101.f, 100.5f, 100.f, 0.f, -0.f, -3.f, 0.25f, 1.f, 254.5f, 255.f, 255.01f, 300.f,
                          std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                          std::nextafter(101.f, 0.f), std::nextafter(101.f, 200.f)};
  for (int k = 0; k < 4; ++k) t.push_back(float(rng.uniform(-20, 280)));
  return t;
}

}  // namespace

TEST_CASE("uint8 intensity filter matches the float-comparison oracle (all points)", "[filters][intensity][u8]") {
  using namespace lidarloc;
  using lidarloc_test::apply_to;
  Rng trng(77);
  const std::vector<float> thresholds = u8_filter_thresholds(trng);
  for (std::size_t n : {0u, 1u, 15u, 16u, 17u, 63u, 64u, 65u, 127u, 129u, 255u, 256u, 257u, 321u, 1000u, 4099u}) {
    for (const bool uniform : {false, true}) {
      const U8FilterCloud c = u8_filter_cloud(n, 900 + n + (uniform ? 1 : 0), uniform);
      std::vector<std::uint32_t> all(n);
      for (std::size_t i = 0; i < n; ++i) all[i] = std::uint32_t(i);
      for (const float thr : thresholds) {
        for (const bool finite_only : {false, true}) {
          INFO("n " << n << " uniform " << uniform << " threshold " << thr << " finite_only " << finite_only);
          IntensityFilterParams p;
          p.min_intensity = thr;
          p.drop_non_finite = finite_only;
          std::vector<std::uint32_t> kept;
          const FilterResult r = apply_to(IntensityFilter(p), c.view(), kept);
          REQUIRE(r.ok());
          CHECK(kept == u8_filter_oracle(c, all, thr, finite_only));
          CHECK(r.kept_count == kept.size());
        }
      }
    }
  }
}

TEST_CASE("uint8 intensity filter: subsets, offsets and strided columns match the oracle",
          "[filters][intensity][u8]") {
  using namespace lidarloc;
  using lidarloc_test::apply_to;
  Rng rng(4242);
  const U8FilterCloud c = u8_filter_cloud(3001, 5, false);
  for (int trial = 0; trial < 12; ++trial) {
    std::vector<std::uint32_t> subset;
    for (std::uint32_t i = 0; i < c.x.size(); ++i)
      if (rng.uniform_index(3) != 0) subset.push_back(i);
    if (trial % 3 == 0) subset.resize(subset.size() / 2 + std::size_t(trial));  // not a multiple of 64
    const float thr = trial % 2 ? float(rng.uniform(90, 200)) : 101.f;
    IntensityFilterParams p;
    p.min_intensity = thr;
    std::vector<std::uint32_t> kept;
    REQUIRE(apply_to(IntensityFilter(p), c.view(), IndexSpan(subset), kept).ok());
    CHECK(kept == u8_filter_oracle(c, subset, thr, true));
  }
  // A slice starts at any byte offset (unaligned 16-byte loads).
  for (std::size_t first : {1u, 3u, 17u, 63u}) {
    const PointView v = c.view().slice(first, 2000);
    std::vector<std::uint32_t> ids(2000);
    for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = std::uint32_t(first + i);
    std::vector<std::uint32_t> want = u8_filter_oracle(c, ids, 101.f, true);
    for (auto& i : want) i -= std::uint32_t(first);
    std::vector<std::uint32_t> kept;
    REQUIRE(apply_to(IntensityFilter(IntensityFilterParams{}), v, kept).ok());
    CHECK(kept == want);
  }
  // An array of structs: the byte column has stride 16, the masks decide point by point.
  struct Pt {
    float x, y, z;
    std::uint8_t intensity, pad[3];
  };
  std::vector<Pt> pts(c.x.size());
  std::vector<std::uint32_t> all(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    pts[i] = {c.x[i], c.y[i], c.z[i], c.refl[i], {0, 0, 0}};
    all[i] = std::uint32_t(i);
  }
  for (const float thr : {101.f, 150.5f, -1.f, 256.f}) {
    IntensityFilterParams p;
    p.min_intensity = thr;
    std::vector<std::uint32_t> kept;
    REQUIRE(apply_to(IntensityFilter(p), make_point_view(pts), kept).ok());
    CHECK(kept == u8_filter_oracle(c, all, thr, true));
  }
}

TEST_CASE("uint8 intensity filter: all-NaN, NaN threshold and cloud output", "[filters][intensity][u8]") {
  using namespace lidarloc;
  using lidarloc_test::apply_to;
  U8FilterCloud c = u8_filter_cloud(500, 8, true);
  for (auto& v : c.y) v = std::numeric_limits<float>::quiet_NaN();
  std::vector<std::uint32_t> kept{1, 2, 3};
  IntensityFilterParams p;
  p.min_intensity = 0.f;
  REQUIRE(apply_to(IntensityFilter(p), c.view(), kept).ok());
  CHECK(kept.empty());
  p.min_intensity = std::numeric_limits<float>::quiet_NaN();
  CHECK(apply_to(IntensityFilter(p), c.view(), kept).status == FilterStatus::invalid_params);
  // Cloud output: intensities arrive as float, equal to the bytes.
  const U8FilterCloud d = u8_filter_cloud(700, 9, false);
  PointCloudf out;
  REQUIRE(apply_to(IntensityFilter(IntensityFilterParams{}), d.view(), out).ok());
  std::vector<std::uint32_t> idx;
  REQUIRE(apply_to(IntensityFilter(IntensityFilterParams{}), d.view(), idx).ok());
  REQUIRE(out.size() == idx.size());
  REQUIRE(out.has_intensity);
  for (std::size_t k = 0; k < idx.size(); ++k) {
    CHECK(out.intensity[k] == Approx(float(d.refl[idx[k]])).margin(0));
    CHECK(out.x[k] == Approx(d.x[idx[k]]).margin(0));
  }
}
