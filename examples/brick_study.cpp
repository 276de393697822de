// brick_study — precision and recall of the brick pipeline on simulated arena runs (issue 7's
// proof; the thesis's Tables 4.2–4.4). Runs simulate_arena's scenes in memory, so the truth is the
// simulator's per-point labels.
//
//   brick_study [--seeds N] [--first-seed S] [--frames K] [--slope-deg D] [--pile-gap G] [--pile-history N] [--fixed-z]
//               [--thesis-lines] [--no-pattern-gate] [--pattern-gate M] [--no-footprint] [--no-extent-check] [--no-overlap-check]
//               [--colour [--camera-yaw-deg D] [--no-partial] [--partial-colours RGBO] [--no-reject-mismatch]
//                [--reject-not-paint]] [--dump FILE] [--misses RGBO]
//
// --dump FILE: every frame's results (segments, piles, pattern and wall estimates) printed with
// %.17g, one line each, to compare two builds bit for bit.
// --misses RGBO: for the missed detectable frames of these colours (e.g. 1000: red), one line
// each on stderr: why the pipeline reported no true pile, this frame's segments of the colour
// near the pile and elsewhere, and the other colours' segments near it.
//
// --colour: the colour path (bricks/colour_segments.hpp): every frame also gets the arena camera's
// image (sim/arena_camera.hpp, rendered in memory as simulate_arena --images does, same seeds).
//
// Definitions (per frame, all frames of all seeds):
//  - line segmentation, class c: a classified segment is true when the majority of its points hit
//    an object of class c. Recall: true segments / line segments (classified or not) whose points
//    are ≥ 80 % on class c with ≥ 4 points, within 10 m (bricks; the pipeline's range gate).
//  - piles: a detected pile is true within 0.5 m of its colour's true centre. Three recalls, each
//    "frames with a true pile of colour c reported / frames where pile c counts as in view":
//     * strict (the first definition): ≥ 2 line segments (any size) on the pile's bricks, in two
//       layers, within 8 m of the sensor — a ring grazing a brick's corner counts;
//     * detectable (the documented one, the engineer's): the pile's centre within 8 m and ≥ 2
//       *whole faces* of its bricks in view, in two layers — a face is whole when a line segment
//       with ≥ 4 points, ≥ 80 % of them on one brick of the pile, is at least the brick's length
//       − 0.1 m long (not cut by occlusion or the field of view). Fewer than that cannot be
//       told from clutter by a length classifier with a 0.04 m tolerance, whatever the detector;
//     * of the detector itself (lenient): over frames with two correctly *classified* segments of
//       the pile in two layers within 8 m, a pile within 1 m nearer to its own centre than any other.
//    A "miss" breakdown of the detectable frames says where the rest were lost.
//  - RANSAC: a fit is true within 0.1 m and 2° of the true pattern pose.
//  - EM pattern fit: pose error after each frame once it has an estimate; how often the φ + π
//    restart and the population won.
//  - UAV wall pattern: pose error against the simulator's wall pose after each frame once the
//    pipeline reports one; how often it is turned by π (the wrong side).
// Prints a Markdown report (tables) to stdout.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "lidarloc/bricks/pipeline.hpp"
#include "lidarloc/sim/arena.hpp"
#include "lidarloc/sim/arena_camera.hpp"
#include "lidarloc/sim/camera_renderer.hpp"
#include "lidarloc/sim/lidar_simulator.hpp"

using namespace lidarloc;

namespace {
struct Counts {
  std::array<std::size_t, kBrickClassCount> seg_true{}, seg_false{}, seg_truth{}, seg_found{};
  std::array<std::size_t, kBrickColourCount> pile_true{}, pile_false{}, pile_detectable{}, pile_found{};
  std::array<std::size_t, kBrickColourCount> pile_true1{}, pile_false1{}, pile_detectable_cls{}, pile_found_cls{};
  std::array<std::size_t, kBrickColourCount> pile_visible{}, pile_found_visible{}, miss_unclassified{}, miss_rejected{}, miss_off{};
  std::vector<double> off_dist;
  /// Wrong piles (found-but-wrong): > 0.5 m from its colour's true centre; of those, between two
  /// piles (within 1.5 m of another pile's centre too); and piles whose members in this frame
  /// come from two piles (the majority truth of each member segment).
  std::array<std::size_t, kBrickColourCount> pile_wrong{}, pile_between{}, pile_combined{}, pile_combined_wrong{};
  std::vector<double> wrong_dist;
  std::size_t ransac_true[2] = {0, 0}, ransac_false[2] = {0, 0}, frames = 0, frames_near = 0;
  std::size_t em_frames = 0, em_good = 0, em_flip = 0, em_pop = 0, em_runs = 0;
  std::size_t wall_frames = 0, wall_good = 0, wall_flipped = 0, wall_seen_frames = 0;
  std::vector<double> wall_final_pos, wall_final_deg;
  std::vector<double> final_pos, final_deg, em_final_pos, em_final_deg, ransac_pos, ransac_deg;
  std::size_t colour_frames = 0, colour_confirmed = 0, colour_mismatch = 0, colour_not_paint = 0, colour_partial = 0,
              colour_uncoloured = 0, colour_splits = 0;
};

double pct(std::size_t a, std::size_t b) { return b ? 100.0 * double(a) / double(b) : 0.0; }
double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
/// One frame's results, %.17g (see --dump).
void dump_frame(std::FILE* out, long long seed, std::size_t k, const BrickFrameResult& r, const BrickPipeline<float>& pipe) {
  std::fprintf(out, "seed %lld frame %zu status %s lines %zu coloured %zu split %zu\n", seed, k, to_string(r.status), r.line_segments,
               r.coloured_points, r.colour_split_segments);
  for (const BrickSegment& b : pipe.segments())
    std::fprintf(out, " seg %s %d %u %d a %.17g %.17g %.17g b %.17g %.17g %.17g len %.17g h %.17g\n", to_string(b.cls), b.layer,
                 b.segment, int(b.partial), b.a.x(), b.a.y(), b.a.z(), b.b.x(), b.b.y(), b.b.z(), b.length_m, b.height_m);
  for (const BrickPile& p : pipe.piles())
    std::fprintf(out, " pile %s %.17g %.17g %u\n", to_string(p.colour), p.center.x(), p.center.y(), p.members);
  const auto est = [&](const char* name, const BrickPatternEstimate& e) {
    std::fprintf(out, " %s %s %.17g %.17g %.17g %.17g %u\n", name, to_string(e.source), e.T_map_pattern.x, e.T_map_pattern.y,
                 e.T_map_pattern.yaw, e.confidence, e.frame);
  };
  est("pattern", r.pattern);
  est("em", r.pattern_em);
  est("ransac", r.pattern_ransac);
  est("wall", r.wall);
}
double maxv(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, x);
  return m;
}
}  // namespace

int main(int argc, char** argv) {
  cli::Args args(argc, argv, "brick_study [options]",
                 {{"--seeds", "N", "arena runs (default 10)"},
                  {"--first-seed", "S", "seed of the first run (default 1)"},
                  {"--frames", "K", "frames per run (default 200)"},
                  {"--slope-deg", "D", "ridge ramp slope (deg, default 8)"},
                  {"--pile-gap", "G", "gap between neighbouring piles' ends, arena and pattern model (m, default 0.5; 0.1-0.6: adjacent piles 1.5-2 m apart)"},
                  {"--no-pattern-gate", "", "piles not gated by the pattern estimate"},
                  {"--pattern-gate", "M", "gate distance to the predicted pile centre (m, default 0.5)"},
                  {"--no-footprint", "", "pile centres as the detector's (no footprint_center)"},
                  {"--no-extent-check", "", "piles not cut to one pile's length (no pile_extent_check)"},
                  {"--no-overlap-check", "", "overlapping piles of a frame both kept (no pile_overlap_check)"},
                  {"--pile-history", "N", "pile detector on the segments of the last N frames (default 3; 1: this frame only)"},
                  {"--fixed-z", "", "the thesis's ground filter (z < -0.4 m in the sensor frame)"},
                  {"--thesis-lines", "", "Table 4.1 split-and-merge (C = 0.07, IEPF chord) and no extra segment tests"},
                  {"--colour", "", "the colour path: a camera image per frame (sim/arena_camera.hpp)"},
                  {"--camera-yaw-deg", "D", "camera azimuth on the robot (deg, default 90: looking left)"},
                  {"--no-partial", "", "colour path: no partial faces assigned by colour"},
                  {"--partial-colours", "RGBO", "colour path: partial faces of these paints, e.g. 0111 (default 0111)"},
                  {"--no-reject-mismatch", "", "colour path: keep pieces whose length class disagrees with their paint"},
                  {"--reject-not-paint", "", "colour path: reject brick-length pieces of no paint colour (default: kept)"},
                  {"--dump", "FILE", "every frame's results with %.17g into FILE (bit-for-bit comparisons)"},
                  {"--misses", "RGBO", "explain the missed detectable frames of these colours on stderr, e.g. 1000"}});
  if (!args.ok()) return args.fail();
  const long long seeds = args.get_int("--seeds", 10), first = args.get_int("--first-seed", 1);
  const long long frames = args.get_int("--frames", 200);
  if (seeds < 1 || seeds > 1000 || frames < 10 || frames > 10000) args.set_error("--seeds in [1, 1000], --frames in [10, 10000]");
  if (!args.ok()) return args.fail();
  std::FILE* dump = nullptr;
  if (args.has("--dump")) {
    dump = std::fopen(args.get_string("--dump").c_str(), "w");
    if (!dump) {
      std::fprintf(stderr, "brick_study: %s: cannot open for writing\n", args.get_string("--dump").c_str());
      return 1;
    }
  }
  const std::string misses = args.get_string("--misses", "");
  Counts n;
  for (long long s = 0; s < seeds; ++s) {
    sim::ArenaParams ap;
    ap.seed = std::uint64_t(first + s);
    ap.frames = std::uint32_t(frames);
    ap.slope_rad = deg_to_rad(args.get_double("--slope-deg", 8.0));
    ap.pile_gap_m = args.get_double("--pile-gap", ap.pile_gap_m);
    sim::MbzircArena arena(ap);
    if (Status st = ap.validate(); !st.ok()) {
      std::fprintf(stderr, "brick_study: %s\n", st.message().c_str());
      return 2;
    }
    sim::LidarSimulator lidar(sim::LidarModel::vlp16());
    Rng rng(ap.seed ^ 0x6c69646172ULL);
    BrickPipelineParams pp = BrickPipelineParams::with_arena(-ap.half_length_x_m, ap.half_length_x_m, -ap.half_width_y_m,
                                                             ap.half_width_y_m);
    pp.pile_gap_m = ap.pile_gap_m;
    if (args.has("--pattern-gate")) pp.pattern_gate_m = std::max(0.0, args.get_double("--pattern-gate", 0.5));
    if (args.has("--no-pattern-gate")) pp.pattern_gate_m = 0.0;
    if (args.has("--no-footprint")) pp.footprint_center = false;
    if (args.has("--no-extent-check")) pp.pile_extent_check = false;
    if (args.has("--no-overlap-check")) pp.pile_overlap_check = false;
    if (args.has("--pile-history")) pp.pile_history_frames = std::uint32_t(std::max(1LL, std::min(1000LL, args.get_int("--pile-history", 3))));
    if (args.has("--fixed-z")) pp.ground.method = GroundMethod::fixed_z;
    if (args.has("--thesis-lines")) {
      pp.split = SplitMergeParams{};
      pp.clear_cell_m = 0.0;
      pp.max_bulge_m = 0.0;
      pp.occlusion_margin_m = 0.0;
      pp.max_brick_range_m = 1e9;
      pp.require_dominant_colour = false;
      pp.pattern_gate_m = 0.0;
    }
    const bool colour = args.has("--colour");
    pp.colour.assign_partial = !args.has("--no-partial");
    if (args.has("--partial-colours")) {
      const std::string m = args.get_string("--partial-colours");
      for (std::size_t c = 0; c < kBrickColourCount; ++c) pp.colour.partial_colours[c] = c < m.size() && m[c] == '1';
    }
    pp.colour.reject_mismatch = !args.has("--no-reject-mismatch");
    if (args.has("--reject-not-paint")) pp.colour.reject_not_paint = true;
    BrickPipeline<float> pipe(pp);
    const PinholeCamera<double> camera = sim::arena_camera();
    const Rigid3d T_cam_lidar = sim::arena_T_cam_lidar(deg_to_rad(args.get_double("--camera-yaw-deg", 90.0)));
    const Rigid3d T_lidar_cam = T_cam_lidar.inverse();
    if (colour) pipe.set_camera(camera, T_cam_lidar);
    const std::vector<Rgb8> albedo = colour ? sim::arena_albedo(arena) : std::vector<Rgb8>{};
    sim::CameraRenderer renderer;
    Rng image_rng(ap.seed ^ 0x63616d657261ULL);  // simulate_arena's camera stream
    Image image;
    sim::LidarFrame<float> f;
    const Pose2d G = arena.T_map_pattern();
    BrickFrameResult r;
    for (std::size_t k = 0; k < arena.frame_count(); ++k) {
      arena.set_frame(k);
      const Rigid3d& T = arena.sensor_pose(k);
      lidar.simulate(arena.scene(), T, rng, f);
      if (colour) {
        renderer.render(arena.scene(), Span<const Rgb8>(albedo.data(), albedo.size()), camera, T * T_lidar_cam, {}, image_rng, image);
        r = pipe.process(f.cloud.view(), T, &image);
        n.colour_frames += r.colour_used;
        n.colour_confirmed += r.colour_confirmed;
        n.colour_mismatch += r.colour_rejected_mismatch;
        n.colour_not_paint += r.colour_rejected_not_paint;
        n.colour_partial += r.colour_partial;
        n.colour_uncoloured += r.colour_uncoloured;
        n.colour_splits += r.colour_split_segments;
      } else {
        r = pipe.process(f.cloud.view(), T);
      }
      ++n.frames;
      if (dump) dump_frame(dump, first + s, k, r, pipe);
      const Eigen::Vector2d sxy = T.translation().head<2>();
      // Line segments: truth of every segment.
      std::vector<int> seg_cls(pipe.line_segments().size(), -1), seg_pile(pipe.line_segments().size(), -1);
      std::array<std::array<bool, 2>, kBrickColourCount> layer_seen{};
      std::array<int, kBrickColourCount> pile_segs{};
      std::array<std::array<bool, 2>, kBrickColourCount> face_layer{};
      std::array<int, kBrickColourCount> face_segs{};
      for (std::size_t q = 0; q < pipe.line_segments().size(); ++q) {
        const auto& ls = pipe.line_segments()[q];
        std::map<sim::PrimitiveId, int> cnt;
        for (const std::uint32_t i : pipe.line_points(ls)) ++cnt[f.label[i]];
        sim::PrimitiveId best = sim::kNoHit;
        int bc = -1;
        for (const auto& kv : cnt)
          if (kv.second > bc) {
            bc = kv.second;
            best = kv.first;
          }
        const sim::ArenaPrimitiveTruth t = arena.truth(best);
        if (t.cls == BrickClass::none) continue;
        seg_cls[q] = int(index_of(t.cls));
        seg_pile[q] = t.pile;
        const Eigen::Vector3d mid = T * ls.midpoint().cast<double>();
        const double range = (mid.head<2>() - sxy).norm();
        if (ls.count >= 4 && double(bc) >= 0.8 * double(ls.count) && (t.cls == BrickClass::wall || range <= 10.0))
          ++n.seg_truth[index_of(t.cls)];
        if (is_brick_colour(t.cls) && range <= 8.0 && t.layer >= 0) {
          layer_seen[index_of(t.cls)][std::size_t(t.layer)] = true;
          ++pile_segs[index_of(t.cls)];
        }
        const std::size_t tc = index_of(t.cls);
        if (is_brick_colour(t.cls) && t.layer >= 0 && ls.count >= 4 && double(bc) >= 0.8 * double(ls.count) &&
            double(ls.length_m) >= kBrickLengthsM[tc] - 0.1 && (arena.pile_center(t.cls) - sxy).norm() <= 8.0) {
          face_layer[tc][std::size_t(t.layer)] = true;
          ++face_segs[tc];
        }
      }
      std::array<std::array<bool, 2>, kBrickColourCount> cls_layer{};
      std::array<int, kBrickColourCount> cls_segs{};
      for (const BrickSegment& b : pipe.segments()) {
        const bool ok = seg_cls[b.segment] == int(index_of(b.cls));
        (ok ? n.seg_true : n.seg_false)[index_of(b.cls)] += 1;
        if (ok && is_brick_colour(b.cls) && (b.mid - sxy).norm() <= 8.0) {
          cls_layer[index_of(b.cls)][b.layer > 0 ? 1 : 0] = true;
          ++cls_segs[index_of(b.cls)];
        }
      }
      for (std::size_t c = 0; c < kBrickColourCount; ++c)
        if (cls_segs[c] >= 2 && cls_layer[c][0] && cls_layer[c][1]) ++n.pile_detectable_cls[c];
      for (std::size_t c = 0; c < kBrickColourCount; ++c)
        if (pile_segs[c] >= 2 && layer_seen[c][0] && layer_seen[c][1]) ++n.pile_detectable[c];
      std::array<bool, kBrickColourCount> found{}, cls_found{};
      for (std::size_t pi = 0; pi < pipe.piles().size(); ++pi) {
        const BrickPile& p = pipe.piles()[pi];
        const bool ok = (p.center - arena.pile_center(p.colour)).norm() < 0.5;
        {
          std::array<int, kBrickColourCount> from{};
          for (const std::uint32_t m : pipe.pile_members(pi)) {
            const int tp = seg_pile[pipe.segments()[m].segment];
            if (tp >= 0) ++from[std::size_t(tp)];
          }
          int piles_hit = 0;
          for (const int v : from) piles_hit += v > 0;
          const std::size_t pc = index_of(p.colour);
          if (piles_hit >= 2) {
            ++n.pile_combined[pc];
            n.pile_combined_wrong[pc] += !ok;
          }
          if (!ok) {
            ++n.pile_wrong[pc];
            double other = 1e9;
            for (std::size_t o = 0; o < kBrickColourCount; ++o)
              if (o != pc) other = std::min(other, (p.center - arena.pile_center(BrickClass(o))).norm());
            n.pile_between[pc] += (p.center - arena.pile_center(p.colour)).norm() < 1.5 && other < 1.5;
            n.wrong_dist.push_back((p.center - arena.pile_center(p.colour)).norm());
          }
        }
        (ok ? n.pile_true : n.pile_false)[index_of(p.colour)] += 1;
        if (!ok && index_of(p.colour) < misses.size() && misses[index_of(p.colour)] == '1')
          std::fprintf(stderr, "false %s seed %lld frame %zu at %.2f %.2f: %.2f m from its true centre, %u members, range %.2f\n",
                       to_string(p.colour), first + s, k, p.center.x(), p.center.y(), (p.center - arena.pile_center(p.colour)).norm(),
                       p.members, (p.center - sxy).norm());
        const std::size_t c = index_of(p.colour);
        if (ok && pile_segs[c] >= 2 && layer_seen[c][0] && layer_seen[c][1]) found[c] = true;
        // Lenient: within the pile radius (1 m) of its own pile and nearer to it than to any other.
        double own = (p.center - arena.pile_center(p.colour)).norm(), other = 1e9;
        for (std::size_t o = 0; o < kBrickColourCount; ++o)
          if (o != c) other = std::min(other, (p.center - arena.pile_center(BrickClass(o))).norm());
        const bool ok1 = own < 1.0 && own < other;
        (ok1 ? n.pile_true1 : n.pile_false1)[c] += 1;
        if (ok1 && cls_segs[c] >= 2 && cls_layer[c][0] && cls_layer[c][1]) cls_found[c] = true;
      }
      for (std::size_t c = 0; c < kBrickColourCount; ++c) {
        n.pile_found[c] += found[c];
        n.pile_found_cls[c] += cls_found[c];
        if (face_segs[c] >= 2 && face_layer[c][0] && face_layer[c][1]) {
          ++n.pile_visible[c];
          bool hit = false, off = false;
          double off_d = 1e9;
          for (const BrickPile& p : pipe.piles()) {
            if (p.colour != BrickClass(c)) continue;
            const double d = (p.center - arena.pile_center(p.colour)).norm();
            hit = hit || d < 0.5;
            off = off || d < 1.0;
            off_d = std::min(off_d, d);
          }
          if (!hit && c < misses.size() && misses[c] == '1') {
            const Eigen::Vector2d pc = arena.pile_center(BrickClass(c));
            int near_own = 0, near_other = 0, far_own = 0, near_true = 0;
            double far_nearest = 1e9;
            for (const BrickSegment& b : pipe.segments()) {
              if (!is_brick_colour(b.cls)) continue;
              const double d = (b.mid - pc).norm();
              if (index_of(b.cls) == c) {
                if (d <= 1.0) {
                  ++near_own;
                  near_true += seg_cls[b.segment] == int(c);
                } else {
                  ++far_own;
                  far_nearest = std::min(far_nearest, d);
                }
              } else if (d <= 1.0) {
                ++near_other;
              }
            }
            std::fprintf(stderr, "miss %s seed %lld frame %zu range %.2f reason \"%s\" rules %u%u%u%u own_near %d (true %d, layers %d%d) other_near %d own_far %d (nearest %.2f m) faces %d\n",
                         to_string(BrickClass(c)), first + s, k, (pc - sxy).norm(), r.pile_reason[c], r.pile_rejected_by[c][0], r.pile_rejected_by[c][1], r.pile_rejected_by[c][2], r.pile_rejected_by[c][3], near_own, near_true,
                         int(cls_layer[c][0]), int(cls_layer[c][1]), near_other, far_own, far_nearest, face_segs[c]);
          }
          if (hit) {
            ++n.pile_found_visible[c];
          } else if (off) {
            ++n.miss_off[c];  // reported, 0.5–1 m from the true centre
            n.off_dist.push_back(off_d);
          } else if (cls_segs[c] >= 2 && cls_layer[c][0] && cls_layer[c][1]) {
            ++n.miss_rejected[c];  // classified, but no (true) pile from the detector
          } else {
            ++n.miss_unclassified[c];  // the faces were not classified as this colour in two layers
          }
        }
      }
      double nearest = 1e9;
      for (std::size_t c = 0; c < kBrickColourCount; ++c)
        nearest = std::min(nearest, (arena.pile_center(BrickClass(c)) - sxy).norm());
      n.frames_near += nearest < 6.0;
      if (r.ransac == PatternRansacStatus::found) {
        const Pose2d P = r.pattern_ransac.T_map_pattern;
        const double e = std::hypot(P.x - G.x, P.y - G.y), d = std::abs(rad_to_deg(wrap_angle(P.yaw - G.yaw)));
        const int side = pipe.pattern().source == PatternSource::ransac ? 0 : 0;
        (void)side;
        const bool ok = e < 0.1 && d < 2.0;
        (ok ? n.ransac_true : n.ransac_false)[0] += 1;
        n.ransac_pos.push_back(e);
        n.ransac_deg.push_back(d);
      }
      if (r.em_ran && r.em == EmStatus::ok) {
        ++n.em_runs;
        n.em_flip += r.em_start == PatternStart::flip;
        n.em_pop += r.em_start == PatternStart::population;
      }
      if (r.wall.valid()) {
        const Pose2d P = r.wall.T_map_pattern, W = arena.T_map_wall();
        ++n.wall_frames;
        const double dyaw = std::abs(wrap_angle(P.yaw - W.yaw));
        n.wall_good += std::hypot(P.x - W.x, P.y - W.y) < 0.1 && dyaw < deg_to_rad(2.0);
        n.wall_flipped += dyaw > pi_v<double> / 2;
      }
      n.wall_seen_frames += r.per_class[index_of(BrickClass::wall)] > 0;
      if (r.pattern_em.valid() && r.pattern_em.confidence >= pp.min_em_confidence) {
        const Pose2d P = r.pattern_em.T_map_pattern;
        ++n.em_frames;
        n.em_good += std::hypot(P.x - G.x, P.y - G.y) < 0.1 && std::abs(wrap_angle(P.yaw - G.yaw)) < deg_to_rad(2.0);
      }
    }
    if (r.pattern.valid()) {
      const Pose2d P = r.pattern.T_map_pattern;
      n.final_pos.push_back(std::hypot(P.x - G.x, P.y - G.y));
      n.final_deg.push_back(std::abs(rad_to_deg(wrap_angle(P.yaw - G.yaw))));
    }
    if (r.wall.valid()) {
      const Pose2d P = r.wall.T_map_pattern, W = arena.T_map_wall();
      n.wall_final_pos.push_back(std::hypot(P.x - W.x, P.y - W.y));
      n.wall_final_deg.push_back(std::abs(rad_to_deg(wrap_angle(P.yaw - W.yaw))));
    }
    if (r.pattern_em.valid()) {
      const Pose2d P = r.pattern_em.T_map_pattern;
      n.em_final_pos.push_back(std::hypot(P.x - G.x, P.y - G.y));
      n.em_final_deg.push_back(std::abs(rad_to_deg(wrap_angle(P.yaw - G.yaw))));
    }
  }
  if (dump) std::fclose(dump);
  std::printf("brick_study: %lld runs x %lld frames (seeds %lld..%lld)%s%s\n\n", seeds, frames, first, first + seeds - 1,
              args.has("--fixed-z") ? ", fixed-z ground" : "", args.has("--thesis-lines") ? ", thesis line segmentation" : "");
  if (args.has("--colour"))
    std::printf("Colour path in %zu of %zu frames: brick-length pieces confirmed %zu, rejected (other paint) %zu, rejected (no paint) "
                "%zu, without colour %zu; partial faces assigned %zu; segments split by colour %zu.\n\n",
                n.colour_frames, n.frames, n.colour_confirmed, n.colour_mismatch, n.colour_not_paint, n.colour_uncoloured,
                n.colour_partial, n.colour_splits);
  std::printf("| line segments | true | false | precision | recall | thesis precision (Table 4.2) |\n|---|---|---|---|---|---|\n");
  const char* thesis_seg[] = {"71.3 %", "75.0 %", "27.5 %", "61.5 %", "96.2 %"};
  for (std::size_t c = 0; c < kBrickClassCount; ++c)
    std::printf("| %s | %zu | %zu | %.1f %% | %.1f %% | %s |\n", to_string(BrickClass(c)), n.seg_true[c], n.seg_false[c],
                pct(n.seg_true[c], n.seg_true[c] + n.seg_false[c]), pct(n.seg_true[c], n.seg_truth[c]), thesis_seg[c]);
  std::printf("\n| piles | true | false | precision | recall | thesis precision (Table 4.3) |\n|---|---|---|---|---|---|\n");
  const char* thesis_pile[] = {"97.5 %", "100 %", "93.3 %", "100 %"};
  for (std::size_t c = 0; c < kBrickColourCount; ++c)
    std::printf("| %s | %zu | %zu | %.1f %% | %.1f %% (%zu / %zu) | %s |\n", to_string(BrickClass(c)), n.pile_true[c],
                n.pile_false[c], pct(n.pile_true[c], n.pile_true[c] + n.pile_false[c]), pct(n.pile_found[c], n.pile_detectable[c]),
                n.pile_found[c], n.pile_detectable[c], thesis_pile[c]);
  std::printf("\nWrong piles (found-but-wrong): a reported pile more than 0.5 m from its colour's true centre; between two "
              "piles: within 1.5 m of its own and of another pile's centre; combining: its members in this frame are segments of "
              "two or more piles (by the majority label of each).\n\n");
  std::printf("| piles | reported | wrong (> 0.5 m) | of which between two piles | combining two piles (of which wrong) |\n|---|---|---|---|---|\n");
  for (std::size_t c = 0; c < kBrickColourCount; ++c)
    std::printf("| %s | %zu | %zu | %zu | %zu (%zu) |\n", to_string(BrickClass(c)), n.pile_true[c] + n.pile_false[c], n.pile_wrong[c],
                n.pile_between[c], n.pile_combined[c], n.pile_combined_wrong[c]);
  std::printf("\nWrong piles' distance from their true centre: median %.2f m, max %.2f m.\n", median(n.wrong_dist), maxv(n.wrong_dist));
  std::printf("\nDetectable (the documented recall): the pile within 8 m with >= 2 whole faces of its bricks in "
              "two layers in view (see the file comment); misses split by cause.\n\n");
  std::printf("| piles (detectable) | recall | missed: faces not classified in two layers | missed: classified, no pile | "
              "missed: reported 0.5-1 m off |\n|---|---|---|---|---|\n");
  for (std::size_t c = 0; c < kBrickColourCount; ++c)
    std::printf("| %s | %.1f %% (%zu / %zu) | %zu | %zu | %zu |\n", to_string(BrickClass(c)), pct(n.pile_found_visible[c], n.pile_visible[c]),
                n.pile_found_visible[c], n.pile_visible[c], n.miss_unclassified[c], n.miss_rejected[c], n.miss_off[c]);
  std::printf("\nOff-centre reports among the misses: median %.2f m, max %.2f m.\n", median(n.off_dist), maxv(n.off_dist));
  std::printf("\nLenient: a pile is true within 1 m (the pile radius) of its own centre and nearer to it than to any "
              "other pile; recall over the frames with two correctly classified segments of the pile in two layers within 8 m.\n\n");
  std::printf("| piles (lenient) | true | false | precision | recall |\n|---|---|---|---|---|\n");
  for (std::size_t c = 0; c < kBrickColourCount; ++c)
    std::printf("| %s | %zu | %zu | %.1f %% | %.1f %% (%zu / %zu) |\n", to_string(BrickClass(c)), n.pile_true1[c], n.pile_false1[c],
                pct(n.pile_true1[c], n.pile_true1[c] + n.pile_false1[c]), pct(n.pile_found_cls[c], n.pile_detectable_cls[c]),
                n.pile_found_cls[c], n.pile_detectable_cls[c]);
  std::printf("\n| RANSAC brick fit | true | false | precision | frames with a fit / frames < 6 m from a pile | "
              "median error | max error | thesis (Table 4.4) |\n|---|---|---|---|---|---|---|---|\n");
  std::printf("| front + rear | %zu | %zu | %.1f %% | %zu / %zu | %.3f m, %.2f° | %.3f m, %.2f° | 10 / 0, 100 %% |\n",
              n.ransac_true[0], n.ransac_false[0], pct(n.ransac_true[0], n.ransac_true[0] + n.ransac_false[0]),
              n.ransac_true[0] + n.ransac_false[0], n.frames_near, median(n.ransac_pos), median(n.ransac_deg),
              maxv(n.ransac_pos), maxv(n.ransac_deg));
  std::printf("\n| EM pattern fit | value |\n|---|---|\n");
  std::printf("| frames with an EM estimate (confidence ≥ 0.5) | %zu of %zu |\n", n.em_frames, n.frames);
  std::printf("| of which within 0.1 m and 2° | %.1f %% |\n", pct(n.em_good, n.em_frames));
  std::printf("| final EM error, median / max over runs | %.3f / %.3f m, %.2f / %.2f° |\n", median(n.em_final_pos),
              maxv(n.em_final_pos), median(n.em_final_deg), maxv(n.em_final_deg));
  std::printf("| EM fits won by the φ + π restart / by the population | %zu / %zu of %zu |\n", n.em_flip, n.em_pop, n.em_runs);
  std::printf("| final pattern estimate (RANSAC when found), median / max | %.3f / %.3f m, %.2f / %.2f° (%zu of %lld runs) |\n",
              median(n.final_pos), maxv(n.final_pos), median(n.final_deg), maxv(n.final_deg), n.final_pos.size(), seeds);
  std::printf("\n| UAV wall pattern (EM on the map's wall clusters, side from the segment directions) | value |\n|---|---|\n");
  std::printf("| frames with a wall estimate / frames with a wall segment | %zu / %zu |\n", n.wall_frames, n.wall_seen_frames);
  std::printf("| of which within 0.1 m and 2° / turned by π | %.1f %% / %zu |\n", pct(n.wall_good, n.wall_frames), n.wall_flipped);
  std::printf("| final wall error, median / max | %.3f / %.3f m, %.2f / %.2f° (%zu of %lld runs) |\n", median(n.wall_final_pos),
              maxv(n.wall_final_pos), median(n.wall_final_deg), maxv(n.wall_final_deg), n.wall_final_pos.size(), seeds);
  return 0;
}
