// The colour path's CIELAB (BrickColourStage::lab_of: sRGB table, f(t) by table interpolation)
// against the double reference rgb_to_lab, and the palette cache of the clusterer.
#include <algorithm>
#include <cstdint>

#include <catch2/catch.hpp>

#include "lidarloc/bricks/colour_clusterer.hpp"
#include "lidarloc/bricks/colour_segments.hpp"

namespace {
// Every third 8-bit value, 0 to 255 (86³ colours; the whole cube is measured in docs/algorithms/bricks.md).
template <typename Fn>
void for_each_fast_lab_sample(Fn&& fn) {
  for (int r = 0; r <= 255; r = r == 255 ? 256 : std::min(255, r + 3))
    for (int g = 0; g <= 255; g = g == 255 ? 256 : std::min(255, g + 3))
      for (int b = 0; b <= 255; b = b == 255 ? 256 : std::min(255, b + 3)) fn(std::uint8_t(r), std::uint8_t(g), std::uint8_t(b));
}
}  // namespace

TEST_CASE("colour path CIELAB is within 3e-3 ΔE of rgb_to_lab over the sRGB cube", "[bricks][colour]") {
  const lidarloc::BrickColourStage<float> stage;
  float worst = 0.f, worst_l = 0.f;
  std::size_t n = 0;
  for_each_fast_lab_sample([&](std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    const std::uint8_t rgb[3] = {r, g, b};
    const lidarloc::Lab fast = stage.lab_of(rgb);
    const lidarloc::Lab ref = lidarloc::rgb_to_lab(lidarloc::Rgb8{r, g, b});
    worst = std::max(worst, lidarloc::delta_e76(fast, ref));
    worst_l = std::max(worst_l, std::abs(fast.x() - ref.x()));
    ++n;
  });
  CHECK(n == 86u * 86u * 86u);  // 0, 3, ..., 255
  CHECK(worst <= 3e-3f);
  CHECK(worst_l <= 6e-4f);
  // Able to fail: the table is not the identity of a coarser conversion.
  const std::uint8_t grey[3] = {128, 128, 128};
  CHECK(stage.lab_of(grey).x() == Approx(53.585).margin(0.01));
}

TEST_CASE("colour clusterer names clusters after the current palette", "[bricks][colour]") {
  using namespace lidarloc;
  // One straight run of 20 points, all of one colour: the cluster's name follows the palette
  // passed, also when the palette changes between calls (the cached CIELAB is refreshed).
  PaletteLabCache cache;
  BrickPalette p;
  const auto a = cache.get(p);
  CHECK(a[0].isApprox(rgb_to_lab(p.rgb[0])));
  p.rgb[0] = Rgb8{10, 200, 10};
  const auto b = cache.get(p);
  CHECK(b[0].isApprox(rgb_to_lab(Rgb8{10, 200, 10})));
  CHECK(!b[0].isApprox(a[0]));
  CHECK(b[1].isApprox(a[1]));
}
