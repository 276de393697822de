// EM for a Gaussian's mean (paper 002, Algorithm 2) and the pile detector (Algorithm 4 with the
// is_pile rules (a)–(d)): convergence to the pile through clutter from a bad start, monotone
// likelihood, a stationary point of the kernel density, and each rule's rejection.
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/estimation/em_gaussian.hpp"
#include "lidarloc/estimation/em_pile.hpp"

using namespace lidarloc;

namespace {
template <typename Scalar>
using V2 = Eigen::Matrix<Scalar, 2, 1>;

/// A red-pile-like cloud of segment midpoints round (5, 5) plus false positives below it, 1.5–4 m
/// away (thesis Fig. 3.3: "many false positives, especially at the bottom of the picture").
template <typename Scalar>
std::vector<V2<Scalar>> pile_and_clutter(std::uint64_t seed, int pile = 12, int clutter = 25) {
  Rng rng(seed);
  std::vector<V2<Scalar>> pts;
  for (int i = 0; i < pile; ++i) pts.push_back({Scalar(5 + rng.uniform(-0.75, 0.75)), Scalar(5 + rng.normal(0, 0.1))});
  for (int i = 0; i < clutter; ++i) pts.push_back({Scalar(5 + rng.uniform(-4, 4)), Scalar(5 - rng.uniform(1.5, 4))});
  return pts;
}
}  // namespace

TEMPLATE_TEST_CASE("EM climbs from the all-sample mean to the pile through clutter", "[estimation][em]", float, double) {
  const auto pts = pile_and_clutter<TestType>(7);
  EmGaussianParams p;  // σ = 1, 10 iterations: the thesis's pile detector
  const auto r = fit_gaussian_mean_em<TestType>(pts, Span<const TestType>{}, p);
  REQUIRE(r.ok());
  CHECK(r.iterations == 10);
  CHECK(!r.converged);
  // The initial mean (γ = 1/N) is metres away, yet EM ends at the pile.
  V2<TestType> mean0 = V2<TestType>::Zero();
  for (const auto& q : pts) mean0 += q;
  mean0 /= TestType(pts.size());
  CHECK((mean0 - V2<TestType>(5, 5)).norm() > TestType(1.5));
  CHECK((r.mean - V2<TestType>(5, 5)).norm() < TestType(0.35));
  // A bad informed start 2 m to the side still ends at the pile.
  const V2<TestType> bad(TestType(7.0), TestType(5.5));
  p.iterations = 40;
  const auto rb = fit_gaussian_mean_em<TestType>(pts, Span<const TestType>{}, p, &bad);
  CHECK((rb.mean - V2<TestType>(5, 5)).norm() < TestType(0.35));
  // A start far beyond the clutter (8 m) is out of the pile's reach with σ = 1 m: EM settles on
  // a clutter mode — the case Algorithm 4's delete-and-retry loop handles.
  const V2<TestType> far(TestType(5), TestType(-5));
  const auto rf = fit_gaussian_mean_em<TestType>(pts, Span<const TestType>{}, p, &far);
  CHECK((rf.mean - V2<TestType>(5, 5)).norm() > TestType(1.0));
}

TEST_CASE("EM's log-likelihood never decreases and it stops at a mode of the kernel density", "[estimation][em]") {
  const auto pts = pile_and_clutter<double>(3, 15, 40);
  double prev = -std::numeric_limits<double>::infinity();
  EmGaussianParams p;
  for (std::uint32_t it = 1; it <= 25; ++it) {
    p.iterations = it;
    const auto r = fit_gaussian_mean_em<double>(pts, Span<const double>{}, p);
    CHECK(r.log_likelihood >= prev - 1e-12);
    prev = r.log_likelihood;
  }
  p.iterations = 500;
  p.tolerance_m = 1e-10;
  const auto r = fit_gaussian_mean_em<double>(pts, Span<const double>{}, p);
  CHECK(r.converged);
  // Stationary: the gradient of Σ N(x; μ) vanishes, i.e. μ is its own weighted mean.
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  double s = 0;
  for (const auto& q : pts) {
    const double w = std::exp(-(q - r.mean).squaredNorm() / 2.0);
    g += w * (q - r.mean);
    s += w;
  }
  CHECK((g / s).norm() < 1e-8);
  // And a local maximum: a brute-force neighbourhood never beats it.
  auto kde = [&](const Eigen::Vector2d& m) {
    double v = 0;
    for (const auto& q : pts) v += std::exp(-(q - m).squaredNorm() / 2.0);
    return v;
  };
  for (int k = 0; k < 16; ++k) {
    const double a = k * 0.3927;
    CHECK(kde(r.mean + 0.05 * Eigen::Vector2d(std::cos(a), std::sin(a))) <= kde(r.mean) + 1e-12);
  }
}

TEST_CASE("EM with prior weights, and degenerate input", "[estimation][em]") {
  std::vector<Eigen::Vector2d> pts = {{0, 0}, {0.2, 0}, {10, 0}};
  std::vector<double> w = {1, 1, 50};
  const auto r = fit_gaussian_mean_em<double>(pts, w, EmGaussianParams{});
  CHECK(r.mean.x() == Approx(10.0).margin(1e-6));  // the heavy sample's mode wins
  std::vector<double> w0 = {1, 1, 0};              // zero weight: ignored
  const auto r0 = fit_gaussian_mean_em<double>(pts, w0, EmGaussianParams{});
  CHECK(r0.samples == 2);
  CHECK(r0.mean.x() == Approx(0.1).margin(1e-9));
  CHECK(fit_gaussian_mean_em<double>(Span<const Eigen::Vector2d>{}, Span<const double>{}, EmGaussianParams{}).status ==
        EmStatus::empty_input);
  std::vector<Eigen::Vector2d> nan = {{std::nan(""), 0}};
  CHECK(fit_gaussian_mean_em<double>(nan, Span<const double>{}, EmGaussianParams{}).status == EmStatus::empty_input);
  EmGaussianParams bad;
  bad.sigma_m = 0;
  const auto rb = fit_gaussian_mean_em<double>(pts, Span<const double>{}, bad);
  CHECK(rb.status == EmStatus::invalid_params);
  CHECK(std::string(rb.reason).find("sigma_m") != std::string::npos);
}

namespace {
struct Items {
  std::vector<Eigen::Vector2d> xy;
  std::vector<double> h;
  void add(double x, double y, double height) {
    xy.push_back({x, y});
    h.push_back(height);
  }
};
/// Segments of a red pile at (cx, cy): four bricks side by side, two layers, two rings each.
void add_red_pile(Items& it, double cx, double cy) {
  for (int layer = 0; layer < 2; ++layer)
    for (int b = 0; b < 4; ++b)
      for (const double dz : {0.05, 0.14}) it.add(cx - 0.6 + 0.4 * b, cy, 0.2 * layer + dz);
}
}  // namespace

TEMPLATE_TEST_CASE("EmPileDetector finds a pile and rejects people, single rings and outsiders", "[estimation][em][pile]",
                   float, double) {
  using Vec2 = V2<TestType>;
  auto run = [](const Items& it, const EmPileParams& p, EmPileDetector<TestType>& d) {
    std::vector<Vec2> xy;
    std::vector<TestType> h;
    for (std::size_t i = 0; i < it.xy.size(); ++i) {
      xy.push_back(it.xy[i].cast<TestType>());
      h.push_back(TestType(it.h[i]));
    }
    d.set_params(p);
    return d.detect(xy, h, Span<const TestType>{});
  };
  EmPileDetector<TestType> det;
  EmPileParams p;
  SECTION("a red pile with a person 1.5 m away") {
    Items it;
    add_red_pile(it, 10, 10);
    for (double z = 0.1; z < 1.7; z += 0.15) it.add(11.8, 10.6, z);  // a person: tall
    const auto r = run(it, p, det);
    REQUIRE(r.ok());
    CHECK((r.center - Vec2(10, 10)).norm() < TestType(0.35));
    CHECK(r.unique_heights >= 2);
    CHECK(r.unique_places == 4);
    CHECK(r.height_span_m < 0.4);
  }
  SECTION("a person alone fails rule (c); a single ring fails rule (a)") {
    Items person;  // arcs on both sides of the body: two places, many heights
    for (double z = 0.1; z < 1.7; z += 0.15) {
      person.add(3, 3, z);
      person.add(3.3, 3, z);
    }
    const auto rp = run(person, p, det);
    CHECK(rp.status == PileStatus::no_pile);
    CHECK(rp.rejected_by[std::size_t(PileRule::height_span)] == 1);
    Items ring;
    for (int k = 0; k < 4; ++k) ring.add(3 + 0.4 * k, 3, 0.12);
    const auto rr = run(ring, p, det);
    CHECK(rr.status == PileStatus::no_pile);
    CHECK(rr.rejected_by[std::size_t(PileRule::unique_heights)] == 1);
  }
  SECTION("rule (a) does not chain: many segments at every height of the faces are many heights") {
    // A pile seen from close by: rings cross its faces at heights 0.03, 0.05, ..., 0.39 m, each
    // < height_tolerance_m from the next (a chained count called that one height).
    Items close;
    int k = 0;
    for (double z = 0.03; z < 0.4; z += 0.02, ++k) close.add(8 + 0.3 * (k % 4), 5 + 0.1 * (k % 3), z);
    const auto r = run(close, p, det);
    REQUIRE(r.ok());
    CHECK(r.unique_heights >= 7);  // groups of 0.05 m from 0.03 to 0.39
    CHECK(r.unique_heights <= 8);
  }
  SECTION("a single stack fails rule (b) unless it is waived (blue, orange)") {
    Items stack;
    for (const double z : {0.06, 0.15, 0.26, 0.35}) stack.add(6, 2, z);
    const auto r = run(stack, p, det);
    CHECK(r.status == PileStatus::no_pile);
    CHECK(r.rejected_by[std::size_t(PileRule::unique_places)] == 1);
    EmPileParams waived = p;
    waived.min_unique_places = 1;
    const auto rw = run(stack, waived, det);
    REQUIRE(rw.ok());
    CHECK(rw.members == 4);
  }
  SECTION("a rejected hypothesis is deleted and EM runs again (Algorithm 4)") {
    Items it;
    add_red_pile(it, 20, 5);
    // A denser false pile (a person's many rings) that EM reaches first, 2.5 m away.
    for (int k = 0; k < 40; ++k) it.add(17.5, 5, 0.1 + 0.04 * k);
    const auto r = run(it, p, det);
    REQUIRE(r.ok());
    CHECK(r.rounds >= 2);
    CHECK(r.deleted >= 40);
    CHECK((r.center - Vec2(20, 5)).norm() < TestType(0.35));
    CHECK(det.members().size() == r.members);
  }
  SECTION("rule (d): the arena bounds; and degenerate input") {
    Items it;
    add_red_pile(it, 10, 10);
    EmPileParams arena = p;
    arena.max_x_m = 8;
    const auto r = run(it, arena, det);
    CHECK(r.status == PileStatus::no_pile);
    CHECK(r.rejected_by[std::size_t(PileRule::inside_arena)] == 1);
    CHECK(run(Items{}, p, det).status == PileStatus::empty_input);
    Items one;
    one.add(1, 1, 0.1);
    CHECK(run(one, p, det).status == PileStatus::no_pile);
    EmPileParams bad = p;
    bad.pile_radius_m = -1;
    CHECK(run(it, bad, det).status == PileStatus::invalid_params);
  }
}
