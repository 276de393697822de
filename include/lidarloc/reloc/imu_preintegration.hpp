#pragma once
/// @file
/// ImuPreintegrator — on-manifold IMU pre-integration (Forster, Carlone, Dellaert & Scaramuzza,
/// "On-Manifold Preintegration for Real-Time Visual-Inertial Odometry", IEEE T-RO 33(1), 2017), as
/// paper 001 §2.1.2 uses it: between two times i and j, from gyro and accelerometer samples with
/// biases b_g, b_a,
///   ΔR_ij = Π_k Exp((ω_k − b_g)Δt)                                  (paper eq. (3))
///   Δv_ij = Σ_k ΔR_ik (a_k − b_a) Δt                                (eq. (4))
///   Δp_ij = Σ_k [Δv_ik Δt + ½ ΔR_ik (a_k − b_a) Δt²]                (eq. (5))
/// plus the 9×9 covariance of (δφ, δv, δp) from the sensor noise densities (Forster eq. (62)) and
/// the first-order bias Jacobians (Forster App. B) so a bias update needs no re-integration.
///
/// Gravity is not removed from Δv, Δp (they are pre-integrated specific force, Forster eq. (33));
/// `predict` applies gravity when chaining a state. The relocalizer uses `delta_yaw()` for the
/// yaw prior (yaw_j = yaw_i + Δyaw, searched within ±30°) and for the final consistency check.
///
/// Frames: IMU body frame for ω and a (rad/s, m/s²; a = specific force, ≈ +9.81 m/s² on z at rest);
/// ΔR rotates body-j vectors into body i. Heap: none. Thread safety: a value type.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/enum.hpp"

namespace lidarloc {

template <typename Scalar>
struct ImuSample {
  double t = 0.0;                                                           ///< s
  Eigen::Matrix<Scalar, 3, 1> gyro = Eigen::Matrix<Scalar, 3, 1>::Zero();   ///< rad/s, body frame
  Eigen::Matrix<Scalar, 3, 1> accel = Eigen::Matrix<Scalar, 3, 1>::Zero();  ///< m/s², specific force
};

/// The pre-integrator's parameters: the sensor's white-noise densities.
struct ImuNoiseParams {
  double gyro_noise_density = 1.7e-4;   ///< rad/s/√Hz, ≥ 0 (continuous white noise)
  double accel_noise_density = 2.0e-3;  ///< m/s²/√Hz, ≥ 0

  /// nullptr when every field is valid, else static text naming the first bad one.
  const char* invalid_reason() const {
    if (!(gyro_noise_density >= 0) || !std::isfinite(gyro_noise_density)) return "ImuNoiseParams.gyro_noise_density must be >= 0";
    if (!(accel_noise_density >= 0) || !std::isfinite(accel_noise_density))
      return "ImuNoiseParams.accel_noise_density must be >= 0";
    return nullptr;
  }
};

#define LIDARLOC_IMU_INTEGRATION_STATUS(X)                                                        \
  X(ok)                                                                                           \
  X(invalid_params) /* ImuNoiseParams::invalid_reason() names the field; nothing integrated */   \
  X(invalid_input)  /* dt <= 0 or not finite, or a non-finite sample: skipped */                  \
  X(empty_input)    /* no sample covers the interval (or t_j <= t_i) */
LIDARLOC_ENUM(ImuIntegrationStatus, std::uint8_t, LIDARLOC_IMU_INTEGRATION_STATUS)

/// The answer of ImuPreintegrator::integrate.
struct ImuIntegrationResult {
  ImuIntegrationStatus status = ImuIntegrationStatus::ok;
  const char* reason = "";  ///< static text; "" when ok
  std::size_t steps = 0;    ///< integration steps taken by this call
  bool ok() const { return status == ImuIntegrationStatus::ok; }
};

namespace detail {
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 3> skew(const Eigen::Matrix<Scalar, 3, 1>& v) {
  Eigen::Matrix<Scalar, 3, 3> m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

/// SO(3) exponential (Rodrigues), exact for small angles too.
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 3> so3_exp(const Eigen::Matrix<Scalar, 3, 1>& phi) {
  const Scalar theta = phi.norm();
  const Eigen::Matrix<Scalar, 3, 3> K = skew(phi);
  if (theta < Scalar(1e-6)) return Eigen::Matrix<Scalar, 3, 3>::Identity() + K + Scalar(0.5) * K * K;
  return Eigen::Matrix<Scalar, 3, 3>::Identity() + (std::sin(theta) / theta) * K +
         ((1 - std::cos(theta)) / (theta * theta)) * K * K;
}

/// Right Jacobian of SO(3) (Forster eq. (8)).
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 3> so3_right_jacobian(const Eigen::Matrix<Scalar, 3, 1>& phi) {
  const Scalar theta = phi.norm();
  const Eigen::Matrix<Scalar, 3, 3> K = skew(phi);
  if (theta < Scalar(1e-6)) return Eigen::Matrix<Scalar, 3, 3>::Identity() - Scalar(0.5) * K + K * K / Scalar(6);
  const Scalar t2 = theta * theta;
  return Eigen::Matrix<Scalar, 3, 3>::Identity() - ((1 - std::cos(theta)) / t2) * K +
         ((theta - std::sin(theta)) / (t2 * theta)) * K * K;
}
}  // namespace detail

template <typename Scalar>
class ImuPreintegrator {
 public:
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
  using Mat9 = Eigen::Matrix<Scalar, 9, 9>;

  /// Stores and validates the noise parameters; the biases are the estimator's state (set_biases).
  explicit ImuPreintegrator(const ImuNoiseParams& params = {}, const Vec3& gyro_bias = Vec3::Zero(),
                            const Vec3& accel_bias = Vec3::Zero())
      : bg_(gyro_bias), ba_(accel_bias) {
    set_params(params);
    reset();
  }
  void set_params(const ImuNoiseParams& params) {
    noise_ = params;
    invalid_ = params.invalid_reason();
  }
  const ImuNoiseParams& params() const { return noise_; }

  /// Starts a new interval (keeps the biases and noise).
  void reset() {
    dR_.setIdentity();
    dv_.setZero();
    dp_.setZero();
    dt_ = 0;
    cov_.setZero();
    dR_dbg_.setZero();
    dv_dbg_.setZero();
    dv_dba_.setZero();
    dp_dbg_.setZero();
    dp_dba_.setZero();
    steps_ = 0;
  }

  void set_biases(const Vec3& gyro_bias, const Vec3& accel_bias) {
    bg_ = gyro_bias;
    ba_ = accel_bias;
  }

  /// One step with measurements held constant over dt (s, > 0). Updates p, v, R in that order
  /// because each uses the previous ΔR_ik and Δv_ik (eqs. (3)–(5)).
  ImuIntegrationResult integrate(const Vec3& gyro, const Vec3& accel, Scalar dt) {
    ImuIntegrationResult res;
    if (invalid_ != nullptr) return fail(res, ImuIntegrationStatus::invalid_params, invalid_);
    if (!(dt > 0) || !std::isfinite(dt)) return fail(res, ImuIntegrationStatus::invalid_input, "dt must be > 0 and finite");
    if (!gyro.allFinite() || !accel.allFinite()) return fail(res, ImuIntegrationStatus::invalid_input, "a non-finite sample");
    const Vec3 w = gyro - bg_;
    const Vec3 a = accel - ba_;
    const Mat3 Ra = dR_ * detail::skew(a);
    const Vec3 phi = w * dt;
    const Mat3 dRk = detail::so3_exp(phi);  // ΔR_{k,k+1}
    const Mat3 Jr = detail::so3_right_jacobian(phi);

    // Covariance (Forster eq. (62)): η_{k+1} = A η_k + B n_g + C n_a, discrete noise σ²/Δt.
    Mat9 A = Mat9::Identity();
    A.template block<3, 3>(0, 0) = dRk.transpose();
    A.template block<3, 3>(3, 0) = -Ra * dt;
    A.template block<3, 3>(6, 0) = Scalar(-0.5) * Ra * dt * dt;
    A.template block<3, 3>(6, 3) = Mat3::Identity() * dt;
    Eigen::Matrix<Scalar, 9, 3> B = Eigen::Matrix<Scalar, 9, 3>::Zero(), C = Eigen::Matrix<Scalar, 9, 3>::Zero();
    B.template block<3, 3>(0, 0) = Jr * dt;
    C.template block<3, 3>(3, 0) = dR_ * dt;
    C.template block<3, 3>(6, 0) = Scalar(0.5) * dR_ * dt * dt;
    const Scalar sg2 = Scalar(noise_.gyro_noise_density * noise_.gyro_noise_density) / dt;
    const Scalar sa2 = Scalar(noise_.accel_noise_density * noise_.accel_noise_density) / dt;
    cov_ = A * cov_ * A.transpose() + sg2 * B * B.transpose() + sa2 * C * C.transpose();

    // Bias Jacobians (Forster App. B), old values on the right-hand side.
    dp_dba_ += dv_dba_ * dt - Scalar(0.5) * dR_ * dt * dt;
    dp_dbg_ += dv_dbg_ * dt - Scalar(0.5) * Ra * dR_dbg_ * dt * dt;
    dv_dba_ -= dR_ * dt;
    dv_dbg_ -= Ra * dR_dbg_ * dt;
    dR_dbg_ = dRk.transpose() * dR_dbg_ - Jr * dt;

    dp_ += dv_ * dt + Scalar(0.5) * dR_ * a * dt * dt;  // eq. (5)
    dv_ += dR_ * a * dt;                                // eq. (4)
    dR_ = dR_ * dRk;                                    // eq. (3)
    // Re-orthonormalise now and then so long intervals stay on SO(3).
    if (++steps_ % 64 == 0) dR_ = Eigen::Quaternion<Scalar>(dR_).normalized().toRotationMatrix();
    dt_ += dt;
    res.steps = 1;
    return res;
  }

  /// Integrates the samples (sorted by t) over [t_i, t_j], holding each sample until the next
  /// (zero-order hold); the last sample before t_i covers the start. The result counts the steps;
  /// a non-finite sample is skipped (status invalid_input, the others are still integrated).
  ImuIntegrationResult integrate(const std::vector<ImuSample<Scalar>>& samples, double t_i, double t_j) {
    ImuIntegrationResult res;
    if (invalid_ != nullptr) return fail(res, ImuIntegrationStatus::invalid_params, invalid_);
    if (samples.empty() || !(t_j > t_i)) return fail(res, ImuIntegrationStatus::empty_input, "no sample covers [t_i, t_j]");
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const double a = std::max(samples[k].t, t_i);
      const double b = k + 1 < samples.size() ? std::min(samples[k + 1].t, t_j) : t_j;
      if (k + 1 < samples.size() && samples[k + 1].t <= t_i) continue;
      if (b > a) {
        const ImuIntegrationResult step = integrate(samples[k].gyro, samples[k].accel, Scalar(b - a));
        res.steps += step.steps;
        if (!step.ok()) {
          res.status = step.status;
          res.reason = step.reason;
        }
      }
      if (b >= t_j) break;
    }
    if (res.ok() && res.steps == 0) return fail(res, ImuIntegrationStatus::empty_input, "no sample covers [t_i, t_j]");
    return res;
  }

  const Mat3& delta_R() const { return dR_; }
  const Vec3& delta_v() const { return dv_; }
  const Vec3& delta_p() const { return dp_; }
  Scalar delta_t() const { return dt_; }
  /// Covariance of (δφ, δv, δp), 9×9.
  const Mat9& covariance() const { return cov_; }
  /// Heading change about the z axis: atan2 of ΔR's first column (planar robots).
  Scalar delta_yaw() const { return std::atan2(dR_(1, 0), dR_(0, 0)); }
  /// 1σ of the heading change (rad) from the rotation block of the covariance.
  Scalar delta_yaw_sigma() const { return std::sqrt(std::max(Scalar(0), cov_(2, 2))); }

  const Mat3& dR_dbg() const { return dR_dbg_; }
  const Mat3& dv_dbg() const { return dv_dbg_; }
  const Mat3& dv_dba() const { return dv_dba_; }
  const Mat3& dp_dbg() const { return dp_dbg_; }
  const Mat3& dp_dba() const { return dp_dba_; }

  /// First-order correction for new biases (Forster eq. (44)), without re-integration.
  Mat3 corrected_delta_R(const Vec3& new_gyro_bias) const {
    return dR_ * detail::so3_exp<Scalar>(dR_dbg_ * (new_gyro_bias - bg_));
  }
  Vec3 corrected_delta_v(const Vec3& new_gyro_bias, const Vec3& new_accel_bias) const {
    return dv_ + dv_dbg_ * (new_gyro_bias - bg_) + dv_dba_ * (new_accel_bias - ba_);
  }
  Vec3 corrected_delta_p(const Vec3& new_gyro_bias, const Vec3& new_accel_bias) const {
    return dp_ + dp_dbg_ * (new_gyro_bias - bg_) + dp_dba_ * (new_accel_bias - ba_);
  }

  /// Chains a state (R_i, v_i, p_i in the world frame) to time j (Forster eq. (33)); gravity g is the
  /// world-frame gravity vector (e.g. (0, 0, −9.81)).
  void predict(const Mat3& R_i, const Vec3& v_i, const Vec3& p_i, const Vec3& g, Mat3& R_j, Vec3& v_j,
               Vec3& p_j) const {
    R_j = R_i * dR_;
    v_j = v_i + g * dt_ + R_i * dv_;
    p_j = p_i + v_i * dt_ + Scalar(0.5) * g * dt_ * dt_ + R_i * dp_;
  }

 private:
  static ImuIntegrationResult& fail(ImuIntegrationResult& r, ImuIntegrationStatus s, const char* why) {
    r.status = s;
    r.reason = why;
    return r;
  }

  Vec3 bg_, ba_;
  ImuNoiseParams noise_;
  const char* invalid_ = nullptr;  // noise_.invalid_reason()
  Mat3 dR_;
  Vec3 dv_, dp_;
  Scalar dt_ = 0;
  Mat9 cov_;
  Mat3 dR_dbg_, dv_dbg_, dv_dba_, dp_dbg_, dp_dba_;
  std::size_t steps_ = 0;
};

/// The relocalizer's IMU yaw prior: yaw of the robot now = yaw at the reference (last accepted)
/// pose + the pre-integrated heading change, wrapped.
template <typename Scalar>
Scalar imu_yaw_prior(Scalar reference_yaw, const ImuPreintegrator<Scalar>& since_reference) {
  return wrap_angle(reference_yaw + since_reference.delta_yaw());
}

}  // namespace lidarloc
