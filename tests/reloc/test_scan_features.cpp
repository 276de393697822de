#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/reloc/scan_features.hpp"

using namespace lidarloc;

TEMPLATE_TEST_CASE("Arcs (eq. 9, geometry's circle fit) recover centre and radius from a noisy arc", "[reloc][features]",
                   float, double) {
  using V = Eigen::Matrix<TestType, 2, 1>;
  Rng rng(11);
  std::vector<V> pts;
  for (int i = 0; i < 40; ++i) {
    const double a = -0.8 + 1.6 * i / 39.0;
    const double r = 0.35 + rng.normal(0, 0.002);
    pts.emplace_back(TestType(2.0 + r * std::cos(a)), TestType(-1.0 + r * std::sin(a)));
  }
  ScanFeatureExtractor<TestType> ex;
  REQUIRE(ex.apply(pts, {}).ok());
  REQUIRE(ex.arcs().size() == 1);
  const ScanArc<TestType>& arc = ex.arcs()[0];
  CHECK(arc.begin == 0);
  CHECK(arc.end == pts.size());
  CHECK(arc.circle.center.x() == Approx(2.0).margin(5e-3));
  CHECK(arc.circle.center.y() == Approx(-1.0).margin(5e-3));
  CHECK(arc.circle.radius == Approx(0.35).margin(5e-3));
  CHECK(arc.rms < 0.004);
  // A straight run is no arc.
  std::vector<V> line;
  for (int i = 0; i < 20; ++i) line.emplace_back(TestType(1.0 + 0.05 * i), TestType(0.5));
  REQUIRE(ex.apply(line, {}).ok());
  CHECK(ex.arcs().empty());
}

TEST_CASE("Curvature (eq. 8) is ~0 on a line and large at a corner", "[reloc][features]") {
  // An L-shaped wall: points along x = 2 (y from −2 to 0), then along y = 0 back towards the origin.
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i <= 20; ++i) pts.emplace_back(2.0, -2.0 + 0.1 * i);
  for (int i = 1; i <= 20; ++i) pts.emplace_back(2.0 - 0.1 * i, 0.0);
  ScanFeatureExtractor<double> ex;
  const ScanFeaturesResult f = ex.apply(pts, {});
  REQUIRE(f.ok());
  CHECK(ex.curvature()[5] == Approx(0.0).margin(1e-9));
  CHECK(ex.curvature()[20] > 0.1);  // the corner
  REQUIRE(ex.segments().size() == 1);
  // Both walls are long lines: decimated, the corner kept.
  CHECK(f.long_line_points > 30);
  CHECK(f.reduction_ratio > 0.4);
  CHECK(f.kept_count == ex.kept().size());
  bool corner_kept = false;
  for (std::size_t k = 0; k < ex.kept().size(); ++k)
    if (ex.kept()[k] == 20) corner_kept = ex.kinds()[k] == FeatureKind::corner;
  CHECK(corner_kept);
  for (std::size_t k = 0; k < ex.kept().size(); ++k)
    if (ex.kinds()[k] == FeatureKind::line) CHECK(ex.weights()[k] == Approx(0.5));
}

TEST_CASE("Jump segmentation and arcs are kept whole", "[reloc][features]") {
  std::vector<Eigen::Vector2d> pts;
  std::vector<int> beams;
  // A pillar (radius 0.2 m at 3 m) in front of a far wall: two jumps.
  for (int i = 0; i < 10; ++i) {
    pts.emplace_back(6.0, -1.5 + 0.1 * i);
    beams.push_back(i);
  }
  for (int i = 0; i < 12; ++i) {
    const double a = M_PI - 1.0 + 2.0 * i / 11.0;
    pts.emplace_back(3.0 + 0.2 * std::cos(a), 0.0 + 0.2 * std::sin(a));
    beams.push_back(10 + i);
  }
  for (int i = 0; i < 10; ++i) {
    pts.emplace_back(6.0, 0.6 + 0.1 * i);
    beams.push_back(30 + i);  // a beam gap too
  }
  ScanFeatureExtractor<double> ex;
  REQUIRE(ex.apply(pts, beams).ok());
  CHECK(ex.segments().size() == 3);
  REQUIRE(ex.arcs().size() == 1);
  CHECK(ex.arcs()[0].circle.radius == Approx(0.2).margin(1e-3));
  std::size_t arc_points = 0;
  for (FeatureKind k : ex.kinds()) arc_points += k == FeatureKind::arc ? 1u : 0u;
  CHECK(arc_points == 12);
}

TEST_CASE("Scan features: empty input, a beam index of the wrong size and invalid parameters", "[reloc][features]") {
  ScanFeatureExtractor<float> ex;
  ScanFeaturesResult f = ex.apply({}, {});
  CHECK(f.status == ScanFeaturesStatus::empty_input);
  CHECK(ex.kept().empty());
  CHECK(f.reduction_ratio == 0.0);
  std::vector<Eigen::Vector2f> pts(5, Eigen::Vector2f(1, 1));
  f = ex.apply(pts, std::vector<int>{0, 1});
  CHECK(f.status == ScanFeaturesStatus::invalid_request);
  CHECK(ex.kept().empty());
  ScanFeatureParams bad;
  bad.line_stride = 0;
  ScanFeatureExtractor<float> ex2(bad);
  f = ex2.apply(pts, {});
  CHECK(f.status == ScanFeaturesStatus::invalid_params);
  CHECK(std::string(f.reason) == "ScanFeatureParams.line_stride must be >= 1");
  CHECK(ex2.kept().empty());
  CHECK(f.reduction_ratio == 0.0);
  ScanFeatureParams good;
  ex2.set_params(good);
  CHECK(ex2.apply(pts, {}).ok());
  CHECK(std::string(to_string(FeatureKind::isolated)) == "isolated");
}
