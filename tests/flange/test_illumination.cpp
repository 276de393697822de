// Illumination assessment (paper 003 §3.3.2, eq. (18)): mean grey level against closed forms,
// row stride, the low/normal/high thresholds and overridable sets, empty input.
#include <cstdint>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/flange/illumination.hpp"

using namespace lidarloc;

TEST_CASE("mean grey level of 8-bit images", "[flange][illumination]") {
  std::vector<std::uint8_t> img(64 * 48, 255);
  CHECK(mean_gray_level(img.data(), 64, 48) == Approx(1.0));
  std::fill(img.begin(), img.end(), std::uint8_t(0));
  CHECK(mean_gray_level(img.data(), 64, 48) == 0.0);
  // Half 0, half 255 → 0.5; a ramp 0..255 per row → 0.5 as well.
  for (std::size_t i = 0; i < img.size() / 2; ++i) img[i] = 255;
  CHECK(mean_gray_level(img.data(), 64, 48) == Approx(0.5));
  std::vector<std::uint8_t> ramp(256 * 4);
  for (std::size_t i = 0; i < ramp.size(); ++i) ramp[i] = std::uint8_t(i % 256);
  CHECK(mean_gray_level(ramp.data(), 256, 4) == Approx(0.5));
  // Stride: padding bytes (255) after each 10-pixel row of zeros are ignored.
  std::vector<std::uint8_t> padded(16 * 5, 255);
  for (std::size_t y = 0; y < 5; ++y)
    for (std::size_t x = 0; x < 10; ++x) padded[y * 16 + x] = 51;  // 51/255 = 0.2
  CHECK(mean_gray_level(padded.data(), 10, 5, 16) == Approx(0.2));
  CHECK(mean_gray_level(nullptr, 10, 5) == 0.0);
  CHECK(mean_gray_level(padded.data(), 0, 5) == 0.0);
}

TEST_CASE("illumination levels and parameter sets", "[flange][illumination]") {
  const IlluminationParams p;
  REQUIRE(validate(p).ok());
  CHECK(p.classify(0.1) == IlluminationLevel::low);
  CHECK(p.classify(0.3) == IlluminationLevel::normal);
  CHECK(p.classify(0.5) == IlluminationLevel::normal);
  CHECK(p.classify(0.7) == IlluminationLevel::normal);
  CHECK(p.classify(0.71) == IlluminationLevel::high);
  CHECK(p.set_for(IlluminationLevel::low).median_kernel_px == 2);  // paper: 2×2 in low light
  CHECK(p.set_for(IlluminationLevel::high).median_kernel_px == 5);

  std::vector<std::uint8_t> dark(100, 20), bright(100, 240);
  const IlluminationAssessment a = assess_illumination(dark.data(), 10, 10);
  CHECK(a.level == IlluminationLevel::low);
  CHECK(a.set.circle_sensitivity == p.low.circle_sensitivity);
  CHECK(assess_illumination(bright.data(), 10, 10).level == IlluminationLevel::high);

  IlluminationParams custom;
  custom.low_below = 0.05;
  custom.normal.median_kernel_px = 7;
  const IlluminationAssessment b = assess_illumination(dark.data(), 10, 10, 0, custom);
  CHECK(b.level == IlluminationLevel::normal);
  CHECK(b.set.median_kernel_px == 7);

  IlluminationParams bad;
  bad.low_below = 0.8;
  CHECK_FALSE(validate(bad).ok());
  bad = IlluminationParams{};
  bad.high.canny_low = 0.5;  // above canny_high
  CHECK_FALSE(validate(bad).ok());
  bad = IlluminationParams{};
  bad.normal.circle_sensitivity = 1.0;
  CHECK_FALSE(validate(bad).ok());
}
