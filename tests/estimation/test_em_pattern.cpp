// The EM pattern fitter (paper 002 §3.4.2, eq. 3.1–3.11): Fig. 3.6 (convergence from μ = 0, φ = 0
// to μ = (3, 3), φ = 2), exact recovery, priors and outliers, the local optimum of Fig. 3.7 and
// its two escapes, and how often each escape is needed on random sparse maps.
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/estimation/em_pattern.hpp"

using namespace lidarloc;

namespace {
const std::vector<PatternComponent> kPiles = {{0, -2.9}, {1, -1.0}, {2, 0.75}, {3, 2.75}};

struct Samples {
  std::vector<Eigen::Vector2d> xy;
  std::vector<std::uint32_t> type;
  std::vector<double> w;
  void add(const Eigen::Vector2d& p, std::uint32_t t, double weight = 1.0) {
    xy.push_back(p);
    type.push_back(t);
    w.push_back(weight);
  }
};

Eigen::Vector2d centre(const Eigen::Vector2d& mu, double phi, double k) {
  return mu + k * Eigen::Vector2d(std::cos(phi), std::sin(phi));
}

bool close_to(const EmPatternResult<double>& r, const Eigen::Vector2d& mu, double phi, double tol_m, double tol_rad) {
  return (r.mu - mu).norm() < tol_m && std::abs(angle_diff(r.phi, phi)) < tol_rad;
}
}  // namespace

TEST_CASE("EM pattern fit converges from mu = 0, phi = 0 to the sampled pattern (thesis Fig. 3.6)", "[estimation][em][pattern]") {
  const Eigen::Vector2d mu(3, 3);
  const double phi = 2.0;
  Rng rng(36);
  Samples s;
  for (const PatternComponent& c : kPiles)
    for (int n = 0; n < 25; ++n) {
      // (named draws: a call's argument order is unspecified; this is the order g++ used)
      const double ny = rng.normal(0, 0.3), nx = rng.normal(0, 0.3);
      s.add(centre(mu, phi, c.offset_m) + Eigen::Vector2d(nx, ny), c.type);
    }
  const Eigen::Vector2d mu0(0, 0);
  const double phi0 = 0.0;
  for (const PatternMStep m : {PatternMStep::thesis, PatternMStep::conditional, PatternMStep::joint}) {
    EmPatternParams p;
    p.m_step = m;
    p.flip_restart = false;
    p.population = 1;
    p.max_iterations = 200;
    EmPatternFitter<double> fit;
    fit.set_params(p);
    const auto r = fit.fit(s.xy, s.type, s.w, kPiles, &mu0, &phi0);
    INFO("M-step " << to_string(m) << ": mu " << r.mu.transpose() << " phi " << r.phi << " after " << r.iterations);
    REQUIRE(r.ok());
    CHECK(r.start == PatternStart::initial);
    CHECK(close_to(r, mu, phi, 0.1, deg_to_rad(2.0)));
    CHECK(r.confidence == Approx(1.0));
    CHECK(r.active_components == 4);
  }
}

TEMPLATE_TEST_CASE("EM pattern fit recovers exact data, float and double", "[estimation][em][pattern]", float, double) {
  using Vec2 = Eigen::Matrix<TestType, 2, 1>;
  const Eigen::Vector2d mu(-7.5, 12.25);
  const double phi = -2.6;
  std::vector<Vec2> xy;
  std::vector<std::uint32_t> type;
  for (const PatternComponent& c : kPiles) {
    xy.push_back(centre(mu, phi, c.offset_m).cast<TestType>());
    type.push_back(c.type);
  }
  EmPatternFitter<TestType> fit;
  fit.set_params(EmPatternParams{});
  const auto r = fit.fit(xy, type, Span<const TestType>{}, kPiles);
  REQUIRE(r.ok());
  const double tol = std::is_same<TestType, float>::value ? 1e-4 : 1e-9;
  CHECK((r.mu.template cast<double>() - mu).norm() < tol);
  CHECK(std::abs(angle_diff(double(r.phi), phi)) < tol);
  CHECK(r.converged);
}

TEST_CASE("EM pattern fit: confidences as priors, outlier weight, missing colours, bad input", "[estimation][em][pattern]") {
  const Eigen::Vector2d mu(10, 5);
  const double phi = 0.7;
  Samples s;
  for (const PatternComponent& c : kPiles) s.add(centre(mu, phi, c.offset_m), c.type, 1.0);
  // Four false red detections 0.5 m from the red pile, of low confidence: with priors they barely
  // pull; without, the red component straddles both.
  for (int k = 0; k < 4; ++k) s.add(centre(mu, phi, -2.9) + Eigen::Vector2d(0.3, -0.4), 0, 0.05);
  EmPatternFitter<double> fit;
  EmPatternParams p;
  fit.set_params(p);
  auto r = fit.fit(s.xy, s.type, s.w, kPiles);
  REQUIRE(r.ok());
  CHECK(close_to(r, mu, phi, 0.02, deg_to_rad(0.5)));
  p.use_priors = false;
  fit.set_params(p);
  r = fit.fit(s.xy, s.type, s.w, kPiles);
  CHECK(!close_to(r, mu, phi, 0.02, deg_to_rad(0.5)));
  // Only the red and orange piles seen: still a fit; confidence counts the missing piles.
  Samples two;
  two.add(centre(mu, phi, -2.9), 0);
  two.add(centre(mu, phi, 2.75), 3);
  fit.set_params(EmPatternParams{});
  r = fit.fit(two.xy, two.type, two.w, kPiles);
  REQUIRE(r.ok());
  CHECK(r.active_components == 2);
  CHECK(close_to(r, mu, phi, 1e-6, 1e-6));
  CHECK(r.confidence == Approx(0.5));
  // One colour only: the rotation is unobservable.
  Samples one;
  one.add(mu, 1);
  one.add(mu + Eigen::Vector2d(1, 0), 1);
  fit.set_params(EmPatternParams{});
  CHECK(fit.fit(one.xy, one.type, one.w, kPiles).status == EmStatus::too_few_components);
  fit.set_params(EmPatternParams{});
  CHECK(fit.fit(Span<const Eigen::Vector2d>{}, Span<const std::uint32_t>{}, Span<const double>{}, kPiles)
            .status == EmStatus::empty_input);
  EmPatternParams bad;
  bad.sigma_m = -1;
  fit.set_params(bad);
  CHECK(fit.fit(two.xy, two.type, two.w, kPiles).status == EmStatus::invalid_params);
  const std::vector<PatternComponent> single = {{0, 1.0}};
  fit.set_params(EmPatternParams{});
  CHECK(fit.fit(two.xy, two.type, two.w, single).status == EmStatus::invalid_params);
}

TEST_CASE("the local optimum of Fig. 3.7 and its escapes", "[estimation][em][pattern]") {
  // Few samples: each pile seen once, plus a weaker decoy set at the pattern rotated by π about μ
  // (the mirror image a robot sees from the far side). The true pose is the global optimum; a
  // start near φ + π settles on the decoys.
  const Eigen::Vector2d mu(20, 15);
  const double phi = 2.0;
  Samples s;
  for (const PatternComponent& c : kPiles) {
    s.add(centre(mu, phi, c.offset_m), c.type, 1.0);
    s.add(centre(mu, phi + pi_v<double>, c.offset_m), c.type, 0.5);
  }
  const double phi0 = phi + pi_v<double> + 0.3;
  EmPatternParams p;
  p.flip_restart = false;
  p.population = 1;
  EmPatternFitter<double> fit;
  fit.set_params(p);
  const auto stuck = fit.fit(s.xy, s.type, s.w, kPiles, &mu, &phi0);
  REQUIRE(stuck.ok());
  CHECK(std::abs(angle_diff(double(stuck.phi), phi + pi_v<double>)) < deg_to_rad(1.0));  // the local optimum
  // Fig. 3.7 (right): with μ fixed, the likelihood over φ has a local maximum at φ + π below the global one.
  const double ll_true = fit.log_likelihood_at(mu, phi), ll_flip = fit.log_likelihood_at(mu, phi + pi_v<double>);
  CHECK(ll_true > ll_flip);
  CHECK(fit.log_likelihood_at(mu, phi + pi_v<double>) > fit.log_likelihood_at(mu, phi + pi_v<double> + 0.2));
  CHECK(fit.log_likelihood_at(mu, phi + pi_v<double>) > fit.log_likelihood_at(mu, phi + pi_v<double> - 0.2));
  // Escape 1: the φ + π restart.
  p.flip_restart = true;
  fit.set_params(p);
  const auto flipped = fit.fit(s.xy, s.type, s.w, kPiles, &mu, &phi0);
  CHECK(flipped.flip_improved);
  CHECK(flipped.start == PatternStart::flip);
  CHECK(close_to(flipped, mu, phi, 1e-6, 1e-6));
  CHECK(flipped.log_likelihood > flipped.ll_initial);
  // Escape 2: a population of starts (no flip).
  p.flip_restart = false;
  p.population = 8;
  fit.set_params(p);
  const auto pop = fit.fit(s.xy, s.type, s.w, kPiles, &mu, &phi0);
  CHECK(pop.population_improved);
  CHECK(pop.start == PatternStart::population);
  CHECK(close_to(pop, mu, phi, 1e-6, 1e-6));
}

TEST_CASE("how often the escapes are needed on sparse noisy maps", "[estimation][em][pattern]") {
  // Random patterns, each pile seen 1–3 times with 0.15 m noise (some piles missing), plus
  // clutter of every colour; start: the centroid with φ₀ = 0. A run succeeds when it reaches the
  // global optimum, found by brute force (EM from 72 starting directions); with the thesis's
  // E-step (ε = 0) and with the default outlier weight ε = 0.01.
  const double eps = GENERATE(0.0, 0.01);
  Rng rng(2020);
  int plain = 0, with_flip = 0, with_pop = 0, both = 0, near_truth = 0;
  const int trials = 200;
  auto same = [](const EmPatternResult<double>& a, const EmPatternResult<double>& b) {
    return (a.mu - b.mu).norm() < 0.01 && std::abs(angle_diff(a.phi, b.phi)) < deg_to_rad(0.2);
  };
  for (int t = 0; t < trials; ++t) {
    const double mu_y = rng.uniform(5, 25), mu_x = rng.uniform(5, 35);
    const Eigen::Vector2d mu(mu_x, mu_y);
    const double phi = rng.uniform(-3.14, 3.14);
    Samples s;
    int colours = 0;
    for (const PatternComponent& c : kPiles) {
      if (rng.uniform01() < 0.2 && colours >= 2) continue;
      ++colours;
      const int n = 1 + int(rng.uniform_index(3));
      for (int k = 0; k < n; ++k) {
        const double conf = rng.uniform(0.5, 1.5), ny = rng.normal(0, 0.15), nx = rng.normal(0, 0.15);
        s.add(centre(mu, phi, c.offset_m) + Eigen::Vector2d(nx, ny), c.type, conf);
      }
    }
    // Low-confidence false clusters (single-segment detections) of every colour.
    for (int k = 0; k < 6; ++k) {
      const double conf = rng.uniform(0.05, 0.3);
      const auto type = std::uint32_t(rng.uniform_index(4));
      const double oy = rng.uniform(-6, 6), ox = rng.uniform(-6, 6);
      s.add(mu + Eigen::Vector2d(ox, oy), type, conf);
    }
    EmPatternFitter<double> fit;
    EmPatternParams p;
    p.outlier_weight = eps;
    p.flip_restart = false;
    p.population = 72;
    fit.set_params(p);
    const auto oracle = fit.fit(s.xy, s.type, s.w, kPiles);
    near_truth += close_to(oracle, mu, phi, 0.5, deg_to_rad(15.0));  // the right basin (noise-limited)
    p.population = 1;
    fit.set_params(p);
    const auto r0 = fit.fit(s.xy, s.type, s.w, kPiles);
    p.flip_restart = true;
    fit.set_params(p);
    const auto r1 = fit.fit(s.xy, s.type, s.w, kPiles);
    p.flip_restart = false;
    p.population = 8;
    fit.set_params(p);
    const auto r2 = fit.fit(s.xy, s.type, s.w, kPiles);
    p.flip_restart = true;
    fit.set_params(p);
    const auto r3 = fit.fit(s.xy, s.type, s.w, kPiles);
    plain += same(r0, oracle);
    with_flip += same(r1, oracle);
    with_pop += same(r2, oracle);
    both += same(r3, oracle);
  }
  INFO("outlier weight " << eps << ": global optimum reached: plain " << plain << ", flip " << with_flip << ", population " << with_pop
                                        << ", both " << both << " of " << trials << "; optimum near the truth: " << near_truth);
  CHECK(plain < trials);           // the plain run does get stuck
  CHECK(with_flip > plain);        // each escape helps
  CHECK(with_pop > plain);
  CHECK(both >= with_flip);
  CHECK(both >= trials * 95 / 100);
  // The thesis's E-step (ε = 0) gives every colour its full weight even when all its samples are
  // clutter (a pile not yet seen): the optimum itself is then off. ε > 0 lets such a colour fall
  // silent.
  if (eps > 0) CHECK(near_truth >= trials * 95 / 100);
  else CHECK(near_truth < trials * 85 / 100);
}
