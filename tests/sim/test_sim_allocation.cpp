// After warm-up, simulating a frame of the same scene allocates nothing (docs/conventions.md). This TU
// defines test_sim's allocation counter (tests/support/allocation_counter.hpp).

#include <catch2/catch.hpp>

#include "lidarloc/sim.hpp"
#include "sim_test_support.hpp"
#define LIDARLOC_DEFINE_ALLOCATION_COUNTER
#include "support/allocation_counter.hpp"


using namespace lidarloc;
using namespace lidarloc::sim;
using namespace lidarloc::sim::test;

TEST_CASE("A warmed-up simulator and frame allocate nothing per frame", "[sim][allocation]") {
  Scene scene;
  add_room(scene, RoomSpec{});
  add_beacon(scene, sim::BeaconGeometry{}, Pose2d(4.5, 0.0, pi_v<double>), 0.6);
  Rng layout(3);
  ClutterSpec clutter;
  clutter.keep_out.push_back(Eigen::Vector3d(0, 0, 1));
  add_clutter(scene, clutter, layout);
  LidarModel model = LidarModel::vlp16();
  model.dropout_probability = 0.01;
  LidarSimulator sim(model);
  LidarFrame<float> flat, organised;
  Rng rng(9);
  const Rigid3d poses[] = {pose(0, 0, 0.6), pose(0.3, -0.4, 0.7, 0.05, -0.02, 1.0), pose(-1.0, 1.0, 0.5, 0, 0, -2.0)};
  for (const Rigid3d& T : poses) {  // warm-up
    REQUIRE(sim.simulate(scene, T, rng, flat).ok());
    REQUIRE(sim.simulate_organized(scene, T, rng, organised).ok());
  }
  bool all_ok = true;  // assertions stay out of the counted region
  const std::size_t allocations = lidarloc::test::count_allocations([&] {
    for (int round = 0; round < 2; ++round)
      for (const Rigid3d& T : poses) {
        all_ok = all_ok && sim.simulate(scene, T, rng, flat).ok();
        all_ok = all_ok && sim.simulate_organized(scene, T, rng, organised).ok();
      }
  });
  REQUIRE(all_ok);
  CHECK(allocations == 0);
  CHECK(flat.size() > 20000);
}
