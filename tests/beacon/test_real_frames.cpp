// Real VLP-16 data without a beacon (../shared/data/nebula-vlp16): the detector must not report
// one. The test says what the reflective clusters are and which test rejects each.
#include <cstdio>

#include <catch2/catch.hpp>

#include "lidarloc/beacon/detector.hpp"
#include "lidarloc/io/pcd.hpp"
#include "lidarloc/io/vlp16_scan_assembler.hpp"
#include "support/test_data.hpp"

using namespace lidarloc;

#include <fstream>
#include <iterator>
#include <vector>

TEST_CASE("the real nebula VLP-16 indoor frame has no beacon", "[beacon][real]") {
  LIDARLOC_REQUIRE_DATA(path, "nebula-vlp16/1673400472138016708.pcd");
  auto cloud = read_pcd(path);
  REQUIRE(cloud.ok());
  REQUIRE(cloud->has_intensity);
  for (const float min_intensity : {101.f, 100.f}) {
    BeaconDetectorParams p;
    p.min_intensity = min_intensity;  // 100 also admits the saturated bright diffuse returns
    BeaconDetector det(p);
    const BeaconDetection d = det.detect(cloud->view());
    std::string report = "min_intensity " + std::to_string(int(min_intensity)) + ": " +
                         std::to_string(d.reflective_points) + " reflective returns, " +
                         std::to_string(d.voxels) + " voxels, " + std::to_string(d.clusters) + " clusters (" +
                         std::to_string(d.rejected_clusters) + " rejected by size), verdict " + to_string(d.status);
    for (const BeaconCluster& c : det.clusters()) {
      char line[256];
      std::snprintf(line, sizeof line,
                    "\n  cluster of %u voxels at (%.2f, %.2f, %.2f), %.2f x %.2f m, intensity %.0f: %s",
                    c.voxel_count, c.centroid.x(), c.centroid.y(), c.centroid.z(), c.width_m, c.height_m,
                    double(c.mean_intensity), to_string(c.verdict));
      report += line;
    }
    if (d.status == BeaconStatus::pair_rejected) report += std::string("\n  best pair failed: ") + to_string(d.pair.failed_test);
    WARN(report);
    CHECK_FALSE(d.ok());
  }
}

TEST_CASE("raw VLP-16 packets feed the detector without a driver", "[beacon][real][velodyne]") {
  LIDARLOC_REQUIRE_DATA(path, "nebula-vlp16/vlp16_packets.bin");
  std::ifstream in(path, std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  REQUIRE(bytes.size() % 1206 == 0);
  Vlp16ScanAssembler assembler;
  PointCloudf scan;
  BeaconDetector det;
  int rotations = 0;
  for (std::size_t off = 0; off + 1206 <= bytes.size(); off += 1206) {
    const Vlp16AddResult r = assembler.add_packet(bytes.data() + off, 1206, scan);
    if (!r.scan_completed) continue;
    ++rotations;
    REQUIRE(scan.has_intensity);
    REQUIRE(scan.size() > 10000);
    const BeaconDetection d = det.detect(scan.view());
    CHECK(d.status != BeaconStatus::missing_intensity);
    CHECK_FALSE(d.ok());
  }
  CHECK(rotations >= 2);
}
