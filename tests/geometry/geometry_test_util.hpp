#pragma once
// Shared helpers of the geometry tests: random clouds with known structure.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/rng.hpp"

namespace lidarloc::test {

/// Points on the plane through `origin` spanned by unit u, v (extent ±half_u, ±half_v), with
/// Gaussian noise sigma along u × v.
template <typename Scalar>
PointCloud<Scalar> planar_patch(Rng& rng, std::size_t n, const Eigen::Vector3d& origin, const Eigen::Vector3d& u,
                                const Eigen::Vector3d& v, double half_u, double half_v, double sigma) {
  const Eigen::Vector3d nrm = u.cross(v).normalized();
  PointCloud<Scalar> c;
  for (std::size_t i = 0; i < n; ++i) {
    // (named draws: the operands' evaluation order is unspecified; this is the order g++ used,
    // right to left through Eigen's operator+)
    const double e = rng.normal(0.0, sigma), b = rng.uniform(-half_v, half_v), a = rng.uniform(-half_u, half_u);
    const Eigen::Vector3d p = origin + a * u + b * v + e * nrm;
    c.push_back(Scalar(p.x()), Scalar(p.y()), Scalar(p.z()));
  }
  return c;
}

/// Brute-force two-pass mean and covariance in double (the oracle).
template <typename Scalar>
void brute_moments(const PointCloud<Scalar>& c, const std::vector<std::uint32_t>* subset, Eigen::Vector3d& mean,
                   Eigen::Matrix3d& cov, bool sample = false) {
  std::vector<Eigen::Vector3d> pts;
  const std::size_t n = subset ? subset->size() : c.size();
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = subset ? (*subset)[k] : k;
    const Eigen::Vector3d p(double(c.x[i]), double(c.y[i]), double(c.z[i]));
    if (p.allFinite()) pts.push_back(p);
  }
  mean.setZero();
  for (const auto& p : pts) mean += p;
  mean /= double(pts.size());
  cov.setZero();
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  cov /= sample ? double(pts.size() - 1) : double(pts.size());
}

}  // namespace lidarloc::test
