// The detector on the VLP-16's native layout (Vlp16Frame: the reflectivity as one byte) gives
// exactly the detection of the float cloud it was converted from — every field of the result,
// every cluster, the kept indices (compared as %.17g text) — on simulated scenes with
// distractors, occlusion, no beacon, close range, thresholds that are not integers or out of
// range, the real indoor PCD frame, and rotations assembled from the real packets.
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "beacon_detection_dump.hpp"
#include "beacon_test_support.hpp"
#include "lidarloc/io/pcd.hpp"
#include "lidarloc/io/vlp16_scan_assembler.hpp"
#include "lidarloc/io/vlp16_frame.hpp"
#include "support/test_data.hpp"

namespace {

/// Detects `cloud` as float and as its Vlp16Frame conversion with two detectors of the same
/// parameters; returns whether the float detection found the beacon.
bool beacon_u8_same_detection(const lidarloc::PointView& cloud, lidarloc::BeaconDetector& det_f,
                              lidarloc::BeaconDetector& det_u8, lidarloc::Vlp16Frame& frame) {
  using namespace lidarloc;
  REQUIRE(frame.assign(cloud).ok());
  const BeaconDetection df = det_f.detect(cloud);
  const BeaconDetection du = det_u8.detect(frame.view());
  const std::string a = test::dump_beacon_detection(det_f, df), b = test::dump_beacon_detection(det_u8, du);
  INFO(a);
  CHECK(a == b);
  return df.ok();
}

}  // namespace

TEST_CASE("uint8 frames give the float frames' detections, field for field", "[beacon][detector][u8]") {
  using namespace lidarloc;
  Vlp16Frame frame;
  for (const float min_intensity : {101.f, 100.5f, 100.f, 150.f}) {
    INFO("min_intensity " << min_intensity);
    BeaconDetectorParams p;
    p.min_intensity = min_intensity;
    BeaconDetector det_f(p), det_u8(p);
    sim::BeaconSceneParams sp;
    sp.max_range_m = 8.0;
    sp.distractor_probability = 0.6;
    sp.occlusion_probability = 0.3;
    Rng rng(700 + std::uint64_t(min_intensity * 2));
    int found = 0;
    for (int k = 0; k < 10; ++k) {
      const test::BeaconFrame f = test::simulate_beacon_frame(sp, rng);
      found += beacon_u8_same_detection(f.frame.cloud.view(), det_f, det_u8, frame) ? 1 : 0;
    }
    if (min_intensity >= 100.5f) CHECK(found >= 4);
  }
  // Close range (thousands of stripe points) and the bare beacon.
  BeaconDetector det_f, det_u8;
  Rng rng(55);
  int found = 0;
  for (const double r : {0.9, 1.3, 3.0, 5.5}) {
    const test::BeaconFrame f = test::bare_beacon_frame(Pose2d(r, 0.1 * r, 0.3), rng);
    found += beacon_u8_same_detection(f.frame.cloud.view(), det_f, det_u8, frame) ? 1 : 0;
  }
  CHECK(found == 4);
}

TEST_CASE("uint8 frames: thresholds out of the byte range, empty and all-NaN frames", "[beacon][detector][u8]") {
  using namespace lidarloc;
  Rng rng(9);
  const test::BeaconFrame f = test::bare_beacon_frame(Pose2d(2.0, -0.3, 0.2), rng);
  Vlp16Frame frame;
  for (const float min_intensity : {300.f, 255.5f, 0.f, -3.f}) {
    BeaconDetectorParams p;
    p.min_intensity = min_intensity;
    if (p.invalid_reason() != nullptr) continue;
    BeaconDetector det_f(p), det_u8(p);
    (void)beacon_u8_same_detection(f.frame.cloud.view(), det_f, det_u8, frame);
  }
  BeaconDetector det;
  Vlp16Frame empty;
  CHECK(det.detect(empty.view()).status == BeaconStatus::empty_input);
  REQUIRE(frame.assign(f.frame.cloud.view()).ok());
  for (auto& v : frame.x) v = std::numeric_limits<float>::quiet_NaN();
  CHECK(det.detect(frame.view()).status == BeaconStatus::no_reflective_points);
}

TEST_CASE("uint8 layout on real data: the nebula PCD and rotations assembled from the packets",
          "[beacon][detector][u8][real]") {
  using namespace lidarloc;
  {
    LIDARLOC_REQUIRE_DATA(path, "nebula-vlp16/1673400472138016708.pcd");
    auto cloud = read_pcd(path);
    REQUIRE(cloud.ok());
    Vlp16Frame frame;
    for (const float min_intensity : {101.f, 100.f}) {
      BeaconDetectorParams p;
      p.min_intensity = min_intensity;
      BeaconDetector det_f(p), det_u8(p);
      CHECK_FALSE(beacon_u8_same_detection(cloud->view(), det_f, det_u8, frame));
      CHECK(!det_u8.reflective_indices().empty());  // 9 at >= 101, ~2,200 at >= 100
    }
  }
  LIDARLOC_REQUIRE_DATA(packets, "nebula-vlp16/vlp16_packets.bin");
  std::ifstream in(packets, std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  REQUIRE(bytes.size() % vlp16_packet_size == 0);
  Vlp16ScanAssembler ac;
  Vlp16FrameAssembler af;
  PointCloudf scan;
  Vlp16Frame frame;
  BeaconDetector det_f, det_u8;
  int rotations = 0;
  for (std::size_t off = 0; off + vlp16_packet_size <= bytes.size(); off += vlp16_packet_size) {
    const bool cf = ac.add_packet(bytes.data() + off, vlp16_packet_size, scan).scan_completed;
    const bool cu = af.add_packet(bytes.data() + off, vlp16_packet_size, frame).scan_completed;
    REQUIRE(cf == cu);
    if (!cf) continue;
    ++rotations;
    const BeaconDetection df = det_f.detect(scan.view());
    const BeaconDetection du = det_u8.detect(frame.view());
    CHECK(test::dump_beacon_detection(det_f, df) == test::dump_beacon_detection(det_u8, du));
    CHECK(du.reflective_points > 0);
    CHECK_FALSE(du.ok());
  }
  CHECK(rotations >= 2);
}
