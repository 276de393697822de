#include <cmath>

#include <catch2/catch.hpp>

#include "lidarloc/reloc/imu_preintegration.hpp"

using namespace lidarloc;

TEMPLATE_TEST_CASE("Pre-integration of a constant yaw rate is exact in rotation", "[reloc][imu]", float, double) {
  using V = Eigen::Matrix<TestType, 3, 1>;
  const TestType bias = TestType(0.01);
  ImuPreintegrator<TestType> pre(ImuNoiseParams{}, V(0, 0, bias), V::Zero());
  const TestType w = TestType(0.5), dt = TestType(0.005);
  for (int k = 0; k < 400; ++k) pre.integrate(V(0, 0, w + bias), V(0, 0, TestType(9.81)), dt);
  CHECK(pre.delta_t() == Approx(2.0).epsilon(1e-5));
  CHECK(pre.delta_yaw() == Approx(1.0).epsilon(1e-4));  // ω·T with the bias removed
  const Eigen::Matrix<TestType, 3, 3> Rz = Eigen::AngleAxis<TestType>(TestType(1.0), V::UnitZ()).toRotationMatrix();
  CHECK((pre.delta_R() - Rz).norm() < 1e-4);
  CHECK(imu_yaw_prior(TestType(3.0), pre) == Approx(wrap_angle(TestType(4.0))).margin(1e-4));
}

TEST_CASE("Pre-integration of constant acceleration: dv = aT, dp = aT^2/2 (exact)", "[reloc][imu]") {
  ImuPreintegrator<double> pre(ImuNoiseParams{}, Eigen::Vector3d::Zero(), Eigen::Vector3d(0.1, 0, 0));
  for (int k = 0; k < 1000; ++k) pre.integrate(Eigen::Vector3d::Zero(), Eigen::Vector3d(1.1, -0.5, 9.81), 0.002);
  const double T = 2.0;
  CHECK(pre.delta_v().x() == Approx(1.0 * T).epsilon(1e-9));
  CHECK(pre.delta_v().y() == Approx(-0.5 * T).epsilon(1e-9));
  CHECK(pre.delta_p().x() == Approx(0.5 * T * T).epsilon(1e-9));
  CHECK(pre.delta_p().z() == Approx(0.5 * 9.81 * T * T).epsilon(1e-9));
  // With gravity (0, 0, −9.81) the predicted state has no vertical motion.
  Eigen::Matrix3d R;
  Eigen::Vector3d v, p;
  pre.predict(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
              Eigen::Vector3d(0, 0, -9.81), R, v, p);
  CHECK(std::abs(v.z()) < 1e-9);
  CHECK(std::abs(p.z()) < 1e-9);
}

TEST_CASE("Pre-integration of a turn with constant body acceleration matches the closed form", "[reloc][imu]") {
  // ω about z, body acceleration a along x: Δv = (a/ω)(sin ωT, 1 − cos ωT),
  // Δp = (a/ω)((1 − cos ωT)/ω, T − sin(ωT)/ω).
  const double w = 0.8, a = 0.6, T = 3.0;
  const int N = 30000;
  ImuPreintegrator<double> pre;
  for (int k = 0; k < N; ++k) pre.integrate(Eigen::Vector3d(0, 0, w), Eigen::Vector3d(a, 0, 0), T / N);
  const double s = std::sin(w * T), c = std::cos(w * T);
  CHECK(pre.delta_v().x() == Approx(a / w * s).margin(1e-4));
  CHECK(pre.delta_v().y() == Approx(a / w * (1 - c)).margin(1e-4));
  CHECK(pre.delta_p().x() == Approx(a / w * (1 - c) / w).margin(1e-4));
  CHECK(pre.delta_p().y() == Approx(a / w * (T - s / w)).margin(1e-4));
}

TEST_CASE("Bias Jacobians predict re-integration; noise gives sigma_g^2 T on yaw", "[reloc][imu]") {
  ImuNoiseParams noise;
  noise.gyro_noise_density = 0.01;
  auto run = [&](const Eigen::Vector3d& bg, const Eigen::Vector3d& ba) {
    ImuPreintegrator<double> pre(noise, bg, ba);
    for (int k = 0; k < 500; ++k) {
      const double t = k * 0.004;
      pre.integrate(Eigen::Vector3d(0.1 * std::sin(t), 0.05, 0.4 + 0.2 * t), Eigen::Vector3d(0.3, 0.1 * t, 9.8), 0.004);
    }
    return pre;
  };
  const ImuPreintegrator<double> base = run(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  const Eigen::Vector3d dbg(1e-3, -2e-3, 1.5e-3), dba(2e-3, 1e-3, -1e-3);
  // First order: the residual after correction is second order, so halving the bias change
  // divides it by about 4, and it is far below the uncorrected change.
  auto errors = [&](double s) {
    const ImuPreintegrator<double> moved = run(s * dbg, s * dba);
    return Eigen::Vector4d((base.corrected_delta_R(s * dbg) - moved.delta_R()).norm(),
                           (base.corrected_delta_v(s * dbg, s * dba) - moved.delta_v()).norm(),
                           (base.corrected_delta_p(s * dbg, s * dba) - moved.delta_p()).norm(),
                           (base.delta_v() - moved.delta_v()).norm());
  };
  const Eigen::Vector4d e1 = errors(1.0), e2 = errors(0.5);
  for (int i = 0; i < 3; ++i) {
    CHECK(e1(i) < 0.02 * e1(3));
    CHECK(e2(i) / e1(i) == Approx(0.25).margin(0.05));
  }
  // Still, pure gyro noise: yaw variance grows as σ_g² T.
  ImuPreintegrator<double> still(noise);
  for (int k = 0; k < 100; ++k) still.integrate(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81), 0.01);
  CHECK(still.delta_yaw_sigma() == Approx(0.01 * std::sqrt(1.0)).epsilon(1e-6));
  CHECK(still.covariance()(5, 5) == Approx(noise.accel_noise_density * noise.accel_noise_density * 1.0).epsilon(1e-6));
}

TEST_CASE("Sample integration holds each sample and clips to the interval", "[reloc][imu]") {
  std::vector<ImuSample<double>> s(5);
  for (int k = 0; k < 5; ++k) {
    s[std::size_t(k)].t = k * 0.1;
    s[std::size_t(k)].gyro = Eigen::Vector3d(0, 0, 1.0 + k);
  }
  ImuPreintegrator<double> pre;
  const ImuIntegrationResult r = pre.integrate(s, 0.05, 0.35);
  CHECK(r.ok());
  CHECK(r.steps == 4);
  // 0.05–0.1 at 1, 0.1–0.2 at 2, 0.2–0.3 at 3, 0.3–0.35 at 4.
  CHECK(pre.delta_t() == Approx(0.3));
  CHECK(pre.delta_yaw() == Approx(0.05 * 1 + 0.1 * 2 + 0.1 * 3 + 0.05 * 4));
  ImuPreintegrator<double> none;
  CHECK(none.integrate({}, 0.0, 1.0).status == ImuIntegrationStatus::empty_input);
  CHECK(none.integrate(s, 1.0, 0.5).steps == 0);
  CHECK(none.integrate(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.0).status == ImuIntegrationStatus::invalid_input);
  CHECK(none.integrate(Eigen::Vector3d(std::nan(""), 0, 0), Eigen::Vector3d::Zero(), 0.1).status ==
        ImuIntegrationStatus::invalid_input);
  CHECK(none.delta_yaw() == 0.0);
  // Invalid parameters: every call answers invalid_params with the field, nothing is integrated.
  ImuNoiseParams bad;
  bad.gyro_noise_density = -1;
  ImuPreintegrator<double> broken(bad);
  const ImuIntegrationResult b = broken.integrate(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d::Zero(), 0.1);
  CHECK(b.status == ImuIntegrationStatus::invalid_params);
  CHECK(std::string(b.reason) == "ImuNoiseParams.gyro_noise_density must be >= 0");
  CHECK(broken.delta_t() == 0.0);
}
