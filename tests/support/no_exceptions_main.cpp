// Built with -fno-exceptions -fno-rtti: the umbrella header must compile and the core must work
// as firmware uses it. Returns non-zero (failing the ctest) when a check fails.
#include <lidarloc/lidarloc.hpp>
#include <lidarloc/sim.hpp>  // the simulator builds without exceptions too

#include <cmath>
#include <cstdio>

#include "plain_check.hpp"

#ifdef __cpp_exceptions
#error "this translation unit must be compiled with -fno-exceptions"
#endif

using lidarloc_test::check;
using MyPoint = lidarloc_test::PointXYZI;

int main() {
  using namespace lidarloc;
  MyPoint pts[3] = {{1, 2, 3, 50}, {4, 5, 6, 120}, {7, 8, 9, 200}};
  const PointView v = make_point_view(pts, 3);
  check(v.size() == 3 && v.has_intensity(), "view over structs");
  check(v.point(1).isApprox(Eigen::Vector3f(4, 5, 6)), "point access");
  const Pose2d a(1.0, 2.0, 0.5);
  const Pose2d id = a * a.inverse();
  check(std::abs(id.x) < 1e-12 && std::abs(id.yaw) < 1e-12, "pose inverse");
  Rng rng(42);
  check(rng.uniform_index(10) < 10, "rng");
  Result<int> bad(ErrorCode::invalid_argument, "no");
  check(!bad.ok(), "result without exceptions");
#include "no_exceptions_checks.inc"
  return lidarloc_test::plain_check_exit("no_exceptions");
}
