#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/eval/relation_error.hpp"

using namespace lidarloc;

namespace {
std::vector<StampedPose2> trajectory(int n) {
  std::vector<StampedPose2> t;
  for (int k = 0; k < n; ++k) t.push_back({100.0 + 0.1 * k, Pose2d(0.1 * k, 0.02 * k * k * 0.01, 0.01 * k)});
  return t;
}
}  // namespace

TEST_CASE("Relation error is zero for the true trajectory and matches closed forms", "[eval]") {
  auto truth = trajectory(50);
  std::vector<Relation2> rel;
  for (int k = 0; k + 5 < 50; k += 3) rel.push_back({truth[k].t_s, truth[k + 5].t_s, truth[k].pose.between(truth[k + 5].pose)});
  RelationErrorEvaluator metric;
  auto r = metric.evaluate(truth, rel);
  CHECK(r.ok());
  CHECK(r.matched == rel.size());
  CHECK(metric.trans_errors_m().size() == rel.size());
  CHECK(r.unmatched == 0);
  CHECK(r.trans_mean_m == Approx(0).margin(1e-12));
  CHECK(r.rot_mean_deg == Approx(0).margin(1e-9));
  // A whole-trajectory rigid transform changes nothing (the metric is relative).
  auto moved = truth;
  const Pose2d T(5.0, -3.0, 1.0);
  for (auto& p : moved) p.pose = T * p.pose;
  r = metric.evaluate(moved, rel);
  CHECK(r.trans_mean_m == Approx(0).margin(1e-9));
  // Shift the second end of one relation by (0.3, 0.4) in its own frame and yaw by 2°: that
  // relation's error is 0.5 m and 2°, the others 0.
  std::vector<Relation2> one = {rel[0]};
  auto bent = truth;
  bent[5].pose = bent[5].pose * Pose2d(0.3, 0.4, deg_to_rad(2.0));
  r = metric.evaluate(bent, one);
  REQUIRE(r.matched == 1);
  CHECK(r.trans_mean_m == Approx(0.5));
  CHECK(r.rot_mean_deg == Approx(2.0));
  CHECK(r.trans2_mean_m2 == Approx(0.25));
  CHECK(r.trans_std_m == 0.0);
  REQUIRE(metric.trans_errors_m().size() == 1);
  CHECK(metric.trans_errors_m()[0] == Approx(0.5));
  CHECK(metric.rot_errors_deg()[0] == Approx(2.0));
}

TEST_CASE("Relation error mean and std over several relations; time tolerance", "[eval]") {
  std::vector<StampedPose2> traj = {{0.0, Pose2d()}, {1.0, Pose2d(1, 0, 0)}, {2.0, Pose2d(2, 0, 0)}};
  // Ground truth says 1.1 m and 0.8 m: errors 0.1 and 0.2.
  std::vector<Relation2> rel = {{0.0, 1.0, Pose2d(1.1, 0, 0)}, {1.0005, 2.0, Pose2d(0.8, 0, 0)}, {0.5, 2.0, Pose2d()}};
  RelationErrorEvaluator metric;
  auto r = metric.evaluate(traj, rel);
  CHECK(r.relations == 3);
  CHECK(r.matched == 2);
  CHECK(r.unmatched == 1);  // t = 0.5 has no pose within 1 ms
  CHECK(r.trans_mean_m == Approx(0.15));
  CHECK(r.trans_std_m == Approx(std::sqrt(0.005)));  // sample std of {0.1, 0.2}
  CHECK(r.trans_max_m == Approx(0.2));
  RelationErrorParams tight;
  tight.time_tolerance_s = 1e-4;
  CHECK(RelationErrorEvaluator(tight).evaluate(traj, rel).matched == 1);
  tight.time_tolerance_s = -1;
  CHECK(tight.invalid_reason() != nullptr);
  const RelationErrorResult bad = RelationErrorEvaluator(tight).evaluate(traj, rel);
  CHECK(bad.status == RelationErrorStatus::invalid_params);
  CHECK(std::string(bad.reason).find("time_tolerance_s") != std::string::npos);
  // Empty inputs: nothing matched is a status, not an error.
  const RelationErrorResult none = metric.evaluate({}, rel);
  CHECK(none.matched == 0);
  CHECK(none.status == RelationErrorStatus::no_match);
  CHECK(metric.evaluate(traj, {}).matched == 0);
}

TEST_CASE("Relation and trajectory files are read; malformed lines named", "[eval]") {
  const std::string dir = "/tmp";
  const std::string rel_path = dir + "/lidarloc_test_rel_" + std::to_string(::getpid()) + ".txt";
  const std::string traj_path = dir + "/lidarloc_test_traj_" + std::to_string(::getpid()) + ".txt";
  {
    std::ofstream f(rel_path);
    f << "# t1 t2 x y z r p y\n1.0 2.0 0.5 0.1 0 0 0 0.2\n\n2.0 3.0 0.4 0 0 0 0 -0.1\n";
  }
  {
    std::ofstream f(traj_path);
    f << "3.0 1.0 0 0\n1.0,0,0,0\n2.0 0.5 0.1 0.2\n";
  }
  auto rel = read_relations(rel_path);
  REQUIRE(rel.ok());
  REQUIRE(rel->size() == 2);
  CHECK(rel.value()[0].delta.yaw == Approx(0.2));
  auto traj = read_pose_file(traj_path, trajectory_file_rules());
  REQUIRE(traj.ok());
  REQUIRE(traj->size() == 3);
  CHECK(traj.value()[0].t_s == 1.0);  // sorted
  {
    std::ofstream f(traj_path);
    f << "1 2 3 4\n1 2 x 4\n";
  }
  traj = read_pose_file(traj_path, trajectory_file_rules());
  REQUIRE_FALSE(traj.ok());
  CHECK(traj.error_message().find(":2:") != std::string::npos);
  CHECK_FALSE(read_relations("/nonexistent/file").ok());
  std::remove(rel_path.c_str());
  std::remove(traj_path.c_str());
}
