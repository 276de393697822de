// The colour path of the brick pipeline (bricks/colour_segments.hpp, pipeline.hpp): points
// coloured through camera/, Algorithm 6 pieces of a segment, the LiDAR-only path unchanged when
// no (usable) image is given, the colour rules at work on the arena, no allocation after warm-up.
#include "support/allocation_counter.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/bricks/pipeline.hpp"
#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/sim/arena.hpp"
#include "lidarloc/sim/arena_camera.hpp"
#include "lidarloc/sim/camera_renderer.hpp"
#include "lidarloc/sim/lidar_simulator.hpp"

using namespace lidarloc;

namespace {

Image colour_test_flat_image(std::uint32_t w, std::uint32_t h, Rgb8 c) {
  Image img;
  img.resize(w, h, 3);
  for (std::size_t i = 0; i < img.samples.size(); i += 3) {
    img.samples[i] = c.r;
    img.samples[i + 1] = c.g;
    img.samples[i + 2] = c.b;
  }
  return img;
}

}  // namespace

TEMPLATE_TEST_CASE("colour stage: points coloured through the camera, Algorithm 6 pieces", "[bricks][colour]", float, double) {
  // 40 points on a line 4 m ahead (LiDAR frame), a forward camera.
  PointCloud<TestType> cloud;
  for (int i = 0; i < 40; ++i) cloud.push_back(TestType(4.0), TestType(0.6 - 0.03 * i), TestType(-0.1));
  BrickColourStage<TestType> stage;
  BrickColourParams params;
  const PinholeCamera<double> cam = sim::arena_camera(160, 120);
  std::vector<std::uint32_t> all(cloud.size());
  for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
  const IndexSpan span(all.data(), all.size());
  const Image green = colour_test_flat_image(160, 120, {40, 150, 60});

  // No camera yet: no colour, said so.
  CHECK(stage.colour_points(cloud.view(), span, green, params) != nullptr);
  REQUIRE(stage.set_camera(cam, sim::arena_T_cam_lidar(0.0)).ok());
  CHECK(std::string(stage.colour_points(cloud.view(), span, colour_test_flat_image(100, 80, {0, 0, 0}), params)) ==
        "the image size differs from the camera's");
  REQUIRE(stage.colour_points(cloud.view(), span, green, params) == nullptr);
  CHECK(stage.coloured_points() == 40);
  const Lab ref = rgb_to_lab({40, 150, 60});
  for (const Lab& l : stage.lab()) CHECK(delta_e76(l, ref) < 1e-3f);
  auto pieces = stage.pieces(cloud.view(), span, params);
  REQUIRE(pieces.size() == 1);
  CHECK(pieces[0].has_colour);
  CHECK(pieces[0].colour == BrickClass::green);
  CHECK(pieces[0].length_m == Approx(1.17).margin(1e-4));

  // Left half red, right half green (image columns): two pieces of more than min_size points.
  Image two = green;
  for (std::uint32_t v = 0; v < two.height; ++v)
    for (std::uint32_t u = 0; u < 80; ++u) {
      two.samples[two.index(u, v)] = 200;
      two.samples[two.index(u, v) + 1] = 30;
      two.samples[two.index(u, v) + 2] = 35;
    }
  REQUIRE(stage.colour_points(cloud.view(), span, two, params) == nullptr);
  pieces = stage.pieces(cloud.view(), span, params);
  REQUIRE(pieces.size() == 2);
  CHECK(pieces[0].colour == BrickClass::red);  // scan order: y decreasing = from the image's left
  CHECK(pieces[1].colour == BrickClass::green);
  CHECK(pieces[0].count + pieces[1].count == 40);

  // Sand is no paint; points outside the image have no colour.
  REQUIRE(stage.colour_points(cloud.view(), span, colour_test_flat_image(160, 120, {190, 170, 130}), params) == nullptr);
  pieces = stage.pieces(cloud.view(), span, params);
  REQUIRE(pieces.size() == 1);
  CHECK(pieces[0].has_colour);
  CHECK(pieces[0].colour == BrickClass::none);
  REQUIRE(stage.set_camera(cam, sim::arena_T_cam_lidar(3.14159265358979)).ok());  // looking backwards
  REQUIRE(stage.colour_points(cloud.view(), span, green, params) == nullptr);
  CHECK(stage.coloured_points() == 0);
  pieces = stage.pieces(cloud.view(), span, params);
  REQUIRE(pieces.size() == 1);
  CHECK_FALSE(pieces[0].has_colour);
  // Empty input.
  CHECK(stage.pieces(cloud.view(), IndexSpan(), params).empty());
}

TEST_CASE("brick pipeline colour path: LiDAR-only unchanged without an image, rules on the arena, no allocation",
          "[bricks][pipeline][colour]") {
  sim::ArenaParams ap;
  ap.seed = 1;
  ap.frames = 200;
  sim::MbzircArena arena(ap);
  sim::LidarSimulator lidar(sim::LidarModel::vlp16());
  Rng rng(11), image_rng(12);
  const BrickPipelineParams pp = BrickPipelineParams::with_arena(-30, 30, -20, 20);
  BrickPipeline<float> plain(pp), no_image(pp), wrong_size(pp), coloured(pp);
  const PinholeCamera<double> cam = sim::arena_camera(160, 120);
  const Rigid3d T_cam_lidar = sim::arena_T_cam_lidar();
  REQUIRE(wrong_size.set_camera(cam, T_cam_lidar).ok());
  REQUIRE(coloured.set_camera(cam, T_cam_lidar).ok());
  PinholeCamera<double> bad = cam;
  bad.fx = -1;
  BrickPipeline<float> bad_camera(pp);
  CHECK_FALSE(bad_camera.set_camera(bad, T_cam_lidar).ok());
  const std::vector<Rgb8> albedo = sim::arena_albedo(arena);
  sim::CameraRenderer renderer;
  Image image;
  const Image small = colour_test_flat_image(32, 24, {40, 150, 60});
  sim::LidarFrame<float> f;
  std::size_t confirmed = 0, rejected = 0, coloured_points = 0;
  for (std::size_t k = 36; k < 48; ++k) {  // the robot passes the piles (on its left)
    arena.set_frame(k);
    const Rigid3d& T = arena.sensor_pose(k);
    lidar.simulate(arena.scene(), T, rng, f);
    REQUIRE(renderer.render(arena.scene(), Span<const Rgb8>(albedo.data(), albedo.size()), cam, T * T_cam_lidar.inverse(), {},
                            image_rng, image)
                .ok());
    const BrickFrameResult a = plain.process(f.cloud.view(), T);
    const BrickFrameResult b = no_image.process(f.cloud.view(), T, nullptr);
    const BrickFrameResult c = wrong_size.process(f.cloud.view(), T, &small);
    const BrickFrameResult d = coloured.process(f.cloud.view(), T, &image);
    REQUIRE(d.ok());
    CHECK_FALSE(b.colour_used);
    CHECK_FALSE(c.colour_used);
    CHECK(std::string(c.colour_reason) == "the image size differs from the camera's");
    CHECK(d.colour_used);
    for (const BrickFrameResult* x : {&b, &c}) {
      CHECK(x->per_class == a.per_class);
      CHECK(x->piles == a.piles);
      CHECK(x->pattern.T_map_pattern.x == a.pattern.T_map_pattern.x);
    }
    REQUIRE(plain.segments().size() == wrong_size.segments().size());
    for (std::size_t i = 0; i < plain.segments().size(); ++i) CHECK(plain.segments()[i].a == wrong_size.segments()[i].a);
    confirmed += d.colour_confirmed;
    rejected += d.colour_rejected_mismatch + d.colour_rejected_not_paint;
    coloured_points += d.coloured_points;
  }
  CHECK(coloured_points > 1000);
  CHECK(confirmed > 20);
  CHECK(rejected > 0);
  // Same frame again, twice: after warm-up the colour path allocates nothing.
  const Rigid3d& T = arena.sensor_pose(47);
  coloured.process(f.cloud.view(), T, &image);
  BrickFrameResult r;
  const std::size_t n = test::count_allocations([&] { r = coloured.process(f.cloud.view(), T, &image); });
  CHECK(r.colour_used);
  CHECK(n == 0);
  // The counter is live (defined in allocation_counter_definition.cpp): a fresh colour stage's
  // first frame allocates its buffers.
  BrickColourStage<float> fresh;
  REQUIRE(fresh.set_camera(sim::arena_camera(), sim::arena_T_cam_lidar()).ok());
  std::vector<std::uint32_t> all_points(f.cloud.size());
  for (std::uint32_t i = 0; i < all_points.size(); ++i) all_points[i] = i;
  const std::size_t first = test::count_allocations(
      [&] { (void)fresh.colour_points(f.cloud.view(), IndexSpan(all_points.data(), all_points.size()), image, BrickColourParams{}); });
  CHECK(first > 0);
}
