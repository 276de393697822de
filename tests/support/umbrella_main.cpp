// The umbrella header alone reaches every system: this translation unit includes nothing of
// lidarloc but <lidarloc/lidarloc.hpp> and uses the beacon, the sensor coverage and the building
// blocks below them. It links lidarloc::lidarloc only, never lidarloc::sim (the umbrella must not
// pull the simulator in; check_umbrella.cmake checks the include closure). The compile cost of
// the umbrella itself (a TU with only the include) is in docs/benchmarks.md, "build and CI".
// Returns non-zero (failing the ctest) when a check fails.
#include <lidarloc/lidarloc.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "plain_check.hpp"

using lidarloc_test::check;
using Pt = lidarloc_test::PointXYZI;

int main() {
  using namespace lidarloc;
  // The headline system: a detector with default parameters answers an empty frame with a status.
  BeaconDetector detector;
  const std::vector<Pt> none;
  const BeaconDetection d = detector.detect(make_point_view(none));
  check(!d.ok() && d.status == BeaconStatus::empty_input, "beacon: empty frame is empty_input");
  check(std::string(to_string(d.status)) == "empty_input", "beacon: status text from LIDARLOC_ENUM");
  // Invalid parameters: every call answers invalid_params naming the field.
  BeaconDetectorParams bad;
  bad.min_intensity = std::nanf("");
  BeaconDetector invalid(bad);
  const std::vector<Pt> one = {{1.0f, 0.0f, 0.0f, 200.0f}};
  const BeaconDetection di = invalid.detect(make_point_view(one));
  check(di.status == BeaconStatus::invalid_params && std::string(di.reason).find("min_intensity") != std::string::npos,
        "beacon: invalid parameters name the field");
  // The design equations and the sensor coverage they are built on.
  const BeaconGeometry g = default_beacon_geometry();
  check(g.stripe_width_m > 0.0 && g.stripe_height_m > 0.0, "beacon design: positive stripe size");
  check(rays_on_target(1.0, 5.0, 0.01).guaranteed > 0, "sensor coverage: rays on a target");
  // A building block below them.
  VoxelGridParams vp;
  vp.leaf_size_m = 0.5;
  VoxelGrid grid(vp);
  check(grid.apply(make_point_view(one)).ok() && grid.size() == 1, "voxel grid: one point, one voxel");
  return lidarloc_test::plain_check_exit("umbrella");
}
