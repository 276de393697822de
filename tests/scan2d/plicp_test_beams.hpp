#pragma once
// The simulated beam layouts the PLICP tests share: 1081 beams over 270° (a UTM-30LX-like
// scanner), any other count over 180°, optional Gaussian range noise. Test-only code.

#include "lidarloc/core/angles.hpp"
#include "lidarloc/sim/scan_simulator_2d.hpp"

namespace lidarloc::test {

inline ScanSimulator2DParams plicp_test_beams(int n, double sigma_m = 0.0) {
  ScanSimulator2DParams p;
  p.beam_count = n;
  const double fov = n == 1081 ? deg_to_rad(270.0) : pi_v<double>;
  p.angle_min_rad = -fov / 2;
  p.angle_increment_rad = fov / (n - 1);
  p.range_noise_sigma_m = sigma_m;
  return p;
}

}  // namespace lidarloc::test
