// GroundFilter's per-point passes: NaN points anywhere (any coordinate) change nothing for the
// finite ones — their cells, heights and ground labels — and are reported as non-finite.
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/segmentation/ground_filter.hpp"
#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/sim/arena.hpp"
#include "lidarloc/sim/lidar_simulator.hpp"

using namespace lidarloc;

TEST_CASE("GroundFilter gives the same heights with NaN points inserted anywhere", "[bricks][ground]") {
  // A simulated VLP-16 frame of the arena; then the same points with NaNs at irregular places.
  sim::ArenaParams ap;
  ap.seed = 3;
  ap.frames = 20;
  sim::MbzircArena arena(ap);
  sim::LidarSimulator lidar(sim::LidarModel::vlp16());
  Rng rng(5);
  sim::LidarFrame<float> frame;
  arena.set_frame(7);
  lidar.simulate(arena.scene(), arena.sensor_pose(7), rng, frame);
  const PointCloudf& a = frame.cloud;
  PointCloudf b;
  std::vector<std::size_t> where;  // index in b of a's point k
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::size_t finite_a = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (k % 7 == 3 || k % 13 == 0) b.push_back(nan, 1.f, 0.f);  // NaN in one coordinate only
    if (k % 29 == 5) b.push_back(0.f, nan, nan);
    where.push_back(b.size());
    b.push_back(a.x[k], a.y[k], a.z[k]);
    finite_a += std::isfinite(a.x[k]) && std::isfinite(a.y[k]) && std::isfinite(a.z[k]);
  }
  b.push_back(nan, nan, nan);  // and a ragged tail
  REQUIRE(a.size() > 1000);
  GroundFilter<float> fa, fb;
  const GroundFilterParams p;
  const auto ra = fa.apply(a.view(), p);
  const auto rb = fb.apply(b.view(), p);
  REQUIRE(ra.ok());
  REQUIRE(rb.ok());
  CHECK(rb.points == ra.points);
  CHECK(ra.points == finite_a);
  CHECK(rb.n_non_finite == ra.n_non_finite + (b.size() - a.size()));
  CHECK(rb.cells_fitted == ra.cells_fitted);
  CHECK(rb.cells_offset_only == ra.cells_offset_only);
  std::size_t mismatched = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const float ha = fa.heights()[k], hb = fb.heights()[where[k]];
    if (std::isnan(ha)) {
      CHECK(std::isnan(hb));
      continue;
    }
    mismatched += std::abs(double(ha) - double(hb)) > 1e-5 ? 1u : 0u;
    mismatched += fa.is_ground(k) != fb.is_ground(where[k]) ? 1u : 0u;
  }
  CHECK(mismatched == 0);
  for (std::size_t i = 0; i < b.size(); ++i)
    if (!std::isfinite(b.x[i]) || !std::isfinite(b.y[i]) || !std::isfinite(b.z[i])) {
      CHECK(std::isnan(fb.heights()[i]));
      CHECK_FALSE(fb.is_ground(i));
    }
}
