#pragma once
/// @file
/// Colour: an 8-bit sRGB pixel, CIE L*a*b* and the CIE76 colour difference — the data type the
/// camera, the simulators and the brick colour path share.
///
/// rgb_to_lab: sRGB (D65, 8 bit) → linear RGB → CIE XYZ → L*a*b* (D65 white), the standard
/// formulas (IEC 61966-2-1; CIE 15). Heap: none. Thread safety: pure functions.

#include <cmath>
#include <cstdint>

#include <Eigen/Core>

namespace lidarloc {

/// An 8-bit sRGB colour.
struct Rgb8 {
  std::uint8_t r = 0, g = 0, b = 0;
};

/// CIE L*a*b* (D65): L in [0, 100], a and b roughly in [−128, 127].
using Lab = Eigen::Vector3f;

namespace detail {
inline double srgb_to_linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }
inline double lab_f(double t) {
  constexpr double d = 6.0 / 29.0;
  return t > d * d * d ? std::cbrt(t) : t / (3.0 * d * d) + 4.0 / 29.0;
}
}  // namespace detail

/// sRGB (8 bit) → CIELAB (D65).
inline Lab rgb_to_lab(const Rgb8& c) {
  const double r = detail::srgb_to_linear(c.r / 255.0), g = detail::srgb_to_linear(c.g / 255.0),
               b = detail::srgb_to_linear(c.b / 255.0);
  // IEC 61966-2-1 sRGB → XYZ (D65), normalised by the D65 white (0.95047, 1, 1.08883).
  const double x = (0.4124564 * r + 0.3575761 * g + 0.1804375 * b) / 0.95047;
  const double y = (0.2126729 * r + 0.7151522 * g + 0.0721750 * b);
  const double z = (0.0193339 * r + 0.1191920 * g + 0.9503041 * b) / 1.08883;
  const double fx = detail::lab_f(x), fy = detail::lab_f(y), fz = detail::lab_f(z);
  return Lab(float(116.0 * fy - 16.0), float(500.0 * (fx - fy)), float(200.0 * (fy - fz)));
}

/// CIE76 colour difference ΔE*ab.
inline float delta_e76(const Lab& a, const Lab& b) { return (a - b).norm(); }

}  // namespace lidarloc
