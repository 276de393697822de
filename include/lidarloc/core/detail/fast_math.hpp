#pragma once
/// @file
/// Fast approximations for binning and search starts, where an exact angle is not needed
/// (internal: the ground segmenter's azimuth cells, PLICP's correspondence search start).

#include <cmath>

#include "lidarloc/core/angles.hpp"

namespace lidarloc::detail {

/// atan2(y, x) in (−π, π] with |error| < 1e-5 rad (a minimax polynomial for atan on [0, 1],
/// reflected into the octants). Cheaper than std::atan2 and accurate enough to bin azimuths.
/// atan2(0, 0) = 0.
template <typename Scalar>
inline Scalar fast_atan2(Scalar y, Scalar x) {
  const Scalar ax = std::abs(x), ay = std::abs(y);
  const Scalar mx = ax > ay ? ax : ay, mn = ax > ay ? ay : ax;
  if (!(mx > Scalar(0))) return Scalar(0);
  const Scalar a = mn / mx, s = a * a;
  // atan(a) ≈ a·(c1 + s·(c3 + s·(c5 + s·(c7 + s·c9)))) on [0, 1].
  Scalar r = a * (Scalar(0.99997726) +
                  s * (Scalar(-0.33262347) + s * (Scalar(0.19354346) + s * (Scalar(-0.11643287) +
                                                                            s * (Scalar(0.05265332) + s * Scalar(-0.01172120))))));
  if (ay > ax) r = pi_v<Scalar> / 2 - r;
  if (x < Scalar(0)) r = pi_v<Scalar> - r;
  return y < Scalar(0) ? -r : r;
}

}  // namespace lidarloc::detail
