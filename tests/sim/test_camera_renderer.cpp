// CameraRenderer (sim/camera_renderer.hpp) and the arena camera (sim/arena_camera.hpp): colours
// of known surfaces, the tile culling against a brute-force Scene::cast_ray per pixel, the mount.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/sim/arena_camera.hpp"
#include "lidarloc/sim/camera_renderer.hpp"
#include "lidarloc/sim/scene_builders.hpp"

using namespace lidarloc;

TEST_CASE("camera renderer: colours, sky, and culling equal to brute force", "[sim][camera]") {
  sim::Scene scene;
  sim::add_ground(scene, 0.0);
  sim::add_box(scene, Eigen::Vector3d(5, 0, 0.5), Eigen::Vector3d(0.4, 2.0, 1.0), 0.0);
  sim::add_box(scene, Eigen::Vector3d(8, 2, 0.5), Eigen::Vector3d(0.4, 1.0, 1.0), 0.3);
  scene.add(sim::Cylinder::vertical(6, -2, 0, 0.3, 1.8));
  const std::vector<Rgb8> albedo = {{190, 170, 130}, {200, 30, 35}, {40, 150, 60}, {30, 70, 180}};
  // A forward camera 0.5 m above the ground: T_map_cam from the arena mount at yaw 0.
  const Rigid3d T_map_lidar = Rigid3d(Eigen::Translation3d(0, 0, 0.58));
  const Rigid3d T_map_cam = T_map_lidar * sim::arena_T_cam_lidar(0.0).inverse();
  const PinholeCamera<double> cam = sim::arena_camera(160, 120);
  sim::CameraRenderParams p;
  p.noise_sigma = 0.0;
  sim::CameraRenderer r;
  Rng rng(1);
  Image img;
  sim::CameraRenderStats st;
  REQUIRE(r.render(scene, Span<const Rgb8>(albedo.data(), albedo.size()), cam, T_map_cam, p, rng, img, &st).ok());
  REQUIRE(img.width == 160);
  REQUIRE(img.channels == 3);
  CHECK(st.intersection_tests < 4 * st.pixels);  // the culling works (4 primitives)
  // Every pixel against the brute-force nearest hit.
  const Eigen::Vector3d sun = p.sun_direction.normalized();
  std::size_t mismatches = 0;
  for (std::uint32_t v = 0; v < cam.height; ++v)
    for (std::uint32_t u = 0; u < cam.width; ++u) {
      const Eigen::Vector3d d = T_map_cam.linear() * Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0).normalized();
      const sim::RayHit h = scene.cast_ray(T_map_cam.translation(), d, p.max_range_m);
      int expect[3];
      if (!h.hit()) {
        const double e = std::clamp(d.z(), 0.0, 1.0);
        expect[0] = int(p.sky_horizon.r + e * (p.sky_zenith.r - p.sky_horizon.r) + 0.5);
        expect[1] = int(p.sky_horizon.g + e * (p.sky_zenith.g - p.sky_horizon.g) + 0.5);
        expect[2] = int(p.sky_horizon.b + e * (p.sky_zenith.b - p.sky_horizon.b) + 0.5);
      } else {
        Eigen::Vector3d n = h.normal;
        if (n.dot(d) > 0) n = -n;
        const double s = p.ambient + p.diffuse * std::max(0.0, n.dot(sun));
        const Rgb8 c = albedo[h.id];
        expect[0] = int(c.r * s + 0.5);
        expect[1] = int(c.g * s + 0.5);
        expect[2] = int(c.b * s + 0.5);
      }
      for (int c = 0; c < 3; ++c) mismatches += std::abs(int(img.at(u, v, std::uint32_t(c))) - expect[c]) > 1;
    }
  // Equal but for pixels whose ray grazes an edge (FMA contraction on aarch64 may round the two
  // ray computations differently there).
  CHECK(mismatches <= std::size_t(cam.width) * cam.height / 200);
  // The red box straight ahead fills the image centre; the top row is sky.
  std::uint8_t rgb[3];
  img.rgb8(80, 62, rgb);
  CHECK(int(rgb[0]) > 100);
  CHECK(int(rgb[1]) < 30);
  img.rgb8(80, 0, rgb);
  CHECK(int(rgb[2]) > int(rgb[0]));
  // Noise: deterministic in the seed.
  p.noise_sigma = 3.0;
  Image a, b;
  Rng r1(7), r2(7);
  REQUIRE(r.render(scene, Span<const Rgb8>(albedo.data(), albedo.size()), cam, T_map_cam, p, r1, a).ok());
  REQUIRE(r.render(scene, Span<const Rgb8>(albedo.data(), albedo.size()), cam, T_map_cam, p, r2, b).ok());
  CHECK(a.samples == b.samples);
  CHECK(a.samples != img.samples);
  // Bad input.
  PinholeCamera<double> bad = cam;
  bad.distortion.k1 = 0.1;
  CHECK_FALSE(r.render(scene, Span<const Rgb8>(albedo.data(), albedo.size()), bad, T_map_cam, p, r1, a).ok());
  p.noise_sigma = -1;
  CHECK_FALSE(r.render(scene, Span<const Rgb8>(albedo.data(), albedo.size()), cam, T_map_cam, p, r1, a).ok());
}

TEST_CASE("arena camera: the mount looks left by default", "[sim][camera]") {
  const Rigid3d T = sim::arena_T_cam_lidar();
  const Eigen::Vector3d p = T * Eigen::Vector3d(0, 5, -0.08);  // 5 m to the left, camera height
  CHECK(p.x() == Approx(0.0).margin(1e-12));
  CHECK(p.y() == Approx(0.0).margin(1e-12));
  CHECK(p.z() == Approx(4.95));
  const Eigen::Vector3d q = sim::arena_T_cam_lidar(0.0) * Eigen::Vector3d(5, 1, 0);  // ahead, to the left
  CHECK(q.z() == Approx(4.95));
  CHECK(q.x() < 0.0);  // left of the optical axis = image left (camera x right)
  CHECK(validate_extrinsics(T).ok());
}
