// Module checks appended by each module as it lands (runs inside main() of no_exceptions_main.cpp,
// with `check(bool, const char*)` and `using namespace lidarloc` in scope).
{  // io/velodyne + diagnostics/lidar_check: a synthetic VLP-16 packet, as firmware decodes it
  static std::uint8_t pkt[vlp16_packet_size] = {};
  for (int b = 0; b < 12; ++b) {
    pkt[100 * b] = 0xFF, pkt[100 * b + 1] = 0xEE;
    pkt[100 * b + 2] = std::uint8_t((100 + 40 * b) & 0xFF), pkt[100 * b + 3] = std::uint8_t((100 + 40 * b) >> 8);
    pkt[100 * b + 4] = 0xE8, pkt[100 * b + 5] = 0x03, pkt[100 * b + 6] = 50;  // laser 0: 1000 × 2 mm
  }
  pkt[1204] = 0x37, pkt[1205] = 0x22;
  static Vlp16PacketPoints vlp_pts;
  const Vlp16Decoder vlp_dec;
  check(vlp_dec.decode(pkt, sizeof pkt, vlp_pts).ok() && vlp_pts.count == 12, "velodyne: decode a packet");
  check(!vlp_dec.decode(pkt, 100, vlp_pts).ok() && vlp_pts.count == 0, "velodyne: a short packet is a status");
  LidarCheck lidar_check;
  lidar_check.add_packet(pkt, sizeof pkt);
  check(lidar_check.evaluate().status == LidarCheckStatus::insufficient_data, "lidar_check: one packet");
}
{  // geometry + estimation: PCA, RANSAC plane, known-radius circle, K-means without exceptions
  float px[6] = {0, 1, 0, 1, 0.5f, 0.2f}, py[6] = {0, 0, 1, 1, 0.5f, 0.7f}, pz[6] = {2, 2, 2, 2, 2, 2.5f};
  const PointView gv = view_of_arrays<float>(6, px, py, pz);
  check(compute_pca<float>(gv).ok(), "geometry: pca");
  PlaneRansacParams prp;
  prp.ransac.threshold = 0.01;
  static PlaneRansac<float> plane_ransac;
  plane_ransac.set_params(prp);
  const auto pr = plane_ransac.fit(gv);
  check(pr.ok() && pr.inlier_count == 5 && std::abs(std::abs(pr.plane.normal.z()) - 1.f) < 1e-5f, "geometry: ransac plane");
  const Eigen::Vector2f rim[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  const auto cf = fit_circle_fixed_radius<float>(Span<const Eigen::Vector2f>(rim, 4), 1.f);
  check(cf.ok() && cf.circle.center.norm() < 1e-5f, "geometry: known-radius circle");
  const Eigen::Vector2f km_pts[4] = {{0, 0}, {0, 1}, {10, 0}, {10, 1}};
  static KMeans2<float> kmeans;
  const auto km = kmeans.fit(Span<const Eigen::Vector2f>(km_pts, 4));
  check(km.ok() && kmeans.centers().size() == 2 && std::abs(kmeans.centers()[1].x() - 10.f) < 1e-5f, "estimation: kmeans");
}
{  // sim: a small synthetic LiDAR frame (ground plane, 4 beams x 90 columns) without exceptions
  sim::Scene sim_scene;
  sim::add_ground(sim_scene, 0.0);
  sim::LidarSimulator lidar_sim(sim::LidarModel::uniform(4, -0.3, -0.1, 90));
  sim::LidarFrame<float> sim_frame;
  Rng sim_rng(3);
  const auto sim_res = lidar_sim.simulate(sim_scene, rigid_from_xyz_rpy<double>(0, 0, 1, 0, 0, 0), sim_rng, sim_frame);
  check(sim_res.ok() && sim_frame.size() == 360, "sim: ground frame");
}
{  // odometry: exact-arc dead reckoning, gyro fusion, straight-push calibration, tick-log parsing
  DiffDriveOdometry<float> odo(DiffDriveParams<float>::symmetric(8192.f, 0.1524f, 0.5f), 16);
  odo.update_counts(65000, 100);
  odo.update_counts(65000 + 1000, 100 + 1000);
  check(odo.pose().x > 0.05f && std::abs(odo.pose().yaw) < 1e-6f, "odometry: straight across a 16-bit wrap");
  GyroOdometry<float> gyro_odo(DiffDriveParams<float>::symmetric(8192.f, 0.1524f, 0.5f));
  for (int k = 0; k < 20; ++k) gyro_odo.update(0, 0, 0.01f, 0.05f);
  check(std::abs(gyro_odo.bias_rad_s() - 0.01f) < 1e-3f, "odometry: gyro bias learnt at rest");
  check(calibrate_straight_push(83630, 85889, 5.0, 8192).ok(), "odometry: straight push");
  check(parse_tick_log("0 0 0\n0.05 10 12\n").ok() && !parse_tick_log("0 0 x\n0.05 1 2\n").ok(), "odometry: tick log");
}
{  // filters + search + segmentation: the beacon pipeline's first stages without exceptions (the
   // nanoflann backend is left out of search.hpp here, so the uniform grid serves)
  static_assert(!LIDARLOC_HAS_KDTREE_SEARCH, "search.hpp must leave nanoflann out without exceptions");
  static float sx[64], sy[64], sz[64], si[64];
  for (int k = 0; k < 64; ++k) {
    sx[k] = 3.f + 0.01f * float(k % 8) + (k < 32 ? 0.f : 0.7f);  // two patches 0.7 m apart
    sy[k] = 0.01f * float(k / 8);
    sz[k] = 0.f;
    si[k] = k % 4 == 0 ? 50.f : 200.f;
  }
  const PointView fv = view_of_arrays<float>(64, sx, sy, sz, si);
  static IntensityFilter reflective;
  check(reflective.apply(fv).ok() && reflective.indices().size() == 48, "filters: intensity");
  const std::vector<std::uint32_t>& kept = reflective.indices();
  static VoxelGrid vox(VoxelGridParams{0.015, 1, false});
  check(vox.apply(fv, kept).ok() && vox.size() > 0 && vox.size() < 48, "filters: voxel grid");
  static UniformGridSearch<float> grid;
  static std::vector<std::uint32_t> nb;
  check(grid.build(vox.cloud().view()).ok() && grid.radius_search(vox.cloud().point(0), 0.1f, nb) > 0, "search: grid");
  EuclideanClusterParams ecp;
  ecp.cluster_tolerance_m = 0.3;
  ecp.max_intensity_diff = 30.f;
  static EuclideanCluster<float> ec(ecp);
  check(ec.extract(vox.cloud().view()).ok() && ec.clusters().size() == 2, "segmentation: euclidean clusters");
}
