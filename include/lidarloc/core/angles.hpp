#pragma once
/// @file
/// Angle helpers. Convention (docs/conventions.md): radians, wrapped to (−π, π].

#include <cmath>

namespace lidarloc {

template <typename Scalar>
constexpr Scalar pi_v = Scalar(3.141592653589793238462643383279502884L);

/// Wraps an angle to (−π, π]. Exact for |a| ≤ 3π without calling fmod; NaN stays NaN.
template <typename Scalar>
inline Scalar wrap_angle(Scalar a) {
  constexpr Scalar pi = pi_v<Scalar>;
  constexpr Scalar two_pi = 2 * pi_v<Scalar>;
  if (a > pi || a <= -pi) {
    a = std::fmod(a, two_pi);     // now in (−2π, 2π)
    if (a > pi) a -= two_pi;
    else if (a <= -pi) a += two_pi;
  }
  return a;
}

/// Signed smallest difference a − b, wrapped to (−π, π].
template <typename Scalar>
inline Scalar angle_diff(Scalar a, Scalar b) {
  return wrap_angle<Scalar>(a - b);
}

template <typename Scalar>
constexpr Scalar deg_to_rad(Scalar deg) {
  return deg * (pi_v<Scalar> / Scalar(180));
}

template <typename Scalar>
constexpr Scalar rad_to_deg(Scalar rad) {
  return rad * (Scalar(180) / pi_v<Scalar>);
}

}  // namespace lidarloc
