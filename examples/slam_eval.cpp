// slam_eval — the relation-based error of Kümmerle et al. 2009 for a trajectory.
//
//   slam_eval --relations FILE --trajectory FILE [--time-tolerance S] [--max-dt S]
//
// Relations: `t1 t2 x y z roll pitch yaw` (Freiburg SLAM-evaluation files). Trajectory: `t x y yaw`
// (the scan_match output). Prints one JSON object: mean ± std of the translational (m) and
// rotational (deg) errors, the squared variants and the number of relations matched.
#include <cstdio>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "common/json_writer.hpp"
#include "lidarloc/eval/relation_error.hpp"

using namespace lidarloc;

int main(int argc, char** argv) {
  cli::Args args(argc, argv, "slam_eval --relations FILE --trajectory FILE [options]",
                 {{"--relations", "FILE", "ground-truth relations (t1 t2 x y z roll pitch yaw)"},
                  {"--trajectory", "FILE", "estimated poses (t x y yaw), e.g. scan_match output"},
                  {"--time-tolerance", "S", "max |t_relation - t_pose| to match (default 0.001 s)"},
                  {"--max-dt", "S", "score only relations with |t2 - t1| <= S (default: all)"},
                  {"--min-dt", "S", "score only relations with |t2 - t1| > S (default: all)"}});
  if (!args.ok()) return args.fail();
  const std::string rel_path = args.get_string("--relations"), traj_path = args.get_string("--trajectory");
  if (rel_path.empty() || traj_path.empty()) {
    args.set_error("--relations and --trajectory are required");
    return args.fail();
  }
  RelationErrorParams params;
  params.time_tolerance_s = args.get_double("--time-tolerance", params.time_tolerance_s);
  const double max_dt = args.get_double("--max-dt", -1.0);
  const double min_dt = args.get_double("--min-dt", -1.0);
  if (!args.ok()) return args.fail();
  if (const char* why = params.invalid_reason()) {
    args.set_error(why);
    return args.fail();
  }
  auto rel = read_relations(rel_path);
  if (!rel.ok()) {
    std::fprintf(stderr, "slam_eval: %s\n", rel.error_message().c_str());
    return 1;
  }
  auto traj = read_pose_file(traj_path, trajectory_file_rules());
  if (!traj.ok()) {
    std::fprintf(stderr, "slam_eval: %s\n", traj.error_message().c_str());
    return 1;
  }
  std::vector<Relation2> selected;
  for (const Relation2& r : rel.value()) {
    const double dt = std::abs(r.t2 - r.t1);
    if (max_dt >= 0 && dt > max_dt) continue;
    if (min_dt >= 0 && dt <= min_dt) continue;
    selected.push_back(r);
  }
  RelationErrorEvaluator evaluator(params);
  const RelationErrorResult e = evaluator.evaluate(traj.value(), selected);
  cli::JsonLine j;
  j.add("relations", e.relations)
      .add("matched", e.matched)
      .add("unmatched", e.unmatched)
      .add("trans_mean_m", e.trans_mean_m)
      .add("trans_std_m", e.trans_std_m)
      .add("trans_max_m", e.trans_max_m)
      .add("rot_mean_deg", e.rot_mean_deg)
      .add("rot_std_deg", e.rot_std_deg)
      .add("rot_max_deg", e.rot_max_deg)
      .add("trans2_mean_m2", e.trans2_mean_m2)
      .add("trans2_std_m2", e.trans2_std_m2)
      .add("rot2_mean_deg2", e.rot2_mean_deg2)
      .add("rot2_std_deg2", e.rot2_std_deg2);
  std::puts(j.str().c_str());
  return e.ok() ? 0 : 1;
}
