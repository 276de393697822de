// Relocalization on real laser data against maps built independently of this code:
//  - CMU Wean Hall (BeeSoft map, 10 cm; robotdata1 log): the relocalizer's own loop — the first
//    scan found globally, each later one with the last accepted poses (moved by wheel odometry)
//    as the Gaussian prior and the odometry heading as the yaw prior;
//  - socspioneer lgfloor (ROS map_server map, 5 cm; real Hokuyo scans): the same loop.
// No ground truth exists: success means the scans' end points lie on occupied cells (fraction
// within 0.1 m) and consecutive poses agree with the wheel odometry. Until the loop has a pose, each
// request also carries the last scans placed by odometry (odometry_scans). Skips when the data are
// absent.
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/io/detail/gzip.hpp"
#include "lidarloc/io/map.hpp"
#include "lidarloc/reloc/relocalizer.hpp"
#include "lidarloc/reloc/tracker.hpp"
#include "support/test_data.hpp"

using namespace lidarloc;

namespace {

struct LoggedScan {
  LaserScan scan;
  Pose2d odom;
};

// Every `every`-th L line of a Wean log (cm → m; 180 beams right to left; ≥ 80 m = no return).
std::vector<LoggedScan> read_wean_log(const std::string& path, int every, int max_scans) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  Result<std::string> text = detail::gunzip(ss.str(), path);
  REQUIRE(text.ok());
  std::istringstream in(text.value());
  std::vector<LoggedScan> out;
  std::string line;
  int k = 0;
  while (std::getline(in, line) && int(out.size()) < max_scans) {
    if (line.empty() || line[0] != 'L') continue;
    if (k++ % every) continue;
    std::istringstream ls(line.substr(1));
    double x, y, th, xl, yl, thl;
    ls >> x >> y >> th >> xl >> yl >> thl;
    LoggedScan s;
    s.odom = Pose2d(x / 100, y / 100, th);
    s.scan.angle_min = -float(M_PI / 2);
    s.scan.angle_increment = float(M_PI / 180);
    s.scan.range_min = 0.1f;
    s.scan.range_max = 80.f;
    for (int b = 0; b < 180; ++b) {
      double r;
      ls >> r;
      s.scan.ranges.push_back(float(r / 100));
    }
    out.push_back(std::move(s));
  }
  return out;
}

// Minimal reader for the known layout of scans.jsonl ("ranges": [...] with numbers or null).
std::vector<float> json_array(const std::string& line, const std::string& key) {
  std::vector<float> v;
  std::size_t p = line.find("\"" + key + "\": [");
  if (p == std::string::npos) return v;
  p = line.find('[', p) + 1;
  const std::size_t e = line.find(']', p);
  std::stringstream ss(line.substr(p, e - p));
  std::string item;
  while (std::getline(ss, item, ',')) {
    const char* c = item.c_str();
    while (*c == ' ') ++c;
    v.push_back(std::string(c).rfind("null", 0) == 0 ? std::nanf("") : float(std::strtod(c, nullptr)));
  }
  return v;
}
double json_number(const std::string& line, const std::string& key) {
  const std::size_t p = line.find("\"" + key + "\": ");
  return p == std::string::npos ? std::nan("") : std::strtod(line.c_str() + p + key.size() + 4, nullptr);
}

std::vector<LoggedScan> read_lgfloor(const std::string& scans, const std::string& odom_path, int every, int max_scans) {
  std::vector<std::pair<double, Pose2d>> odom;
  std::ifstream of(odom_path);
  std::string line;
  while (std::getline(of, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    double t, x, y, yaw;
    ls >> t >> x >> y >> yaw;
    odom.push_back({t, Pose2d(x, y, yaw)});
  }
  std::ifstream sf(scans);
  std::vector<LoggedScan> out;
  int k = 0;
  while (std::getline(sf, line) && int(out.size()) < max_scans) {
    if (k++ % every) continue;
    LoggedScan s;
    s.scan.stamp = json_number(line, "stamp");
    s.scan.angle_min = float(json_number(line, "angle_min"));
    s.scan.angle_increment = float(json_number(line, "angle_increment"));
    s.scan.range_min = float(json_number(line, "range_min"));
    s.scan.range_max = float(json_number(line, "range_max"));
    s.scan.ranges = json_array(line, "ranges");
    std::size_t best = 0;
    for (std::size_t i = 0; i < odom.size(); ++i)
      if (std::abs(odom[i].first - s.scan.stamp) < std::abs(odom[best].first - s.scan.stamp)) best = i;
    s.odom = odom[best].second;
    out.push_back(std::move(s));
  }
  return out;
}

struct TrackStats {
  int requests = 0, found = 0, consistent = 0, pairs = 0;
  int first_found = -1;           ///< request of the first answer
  bool first_used_extra = false;  ///< it carried earlier scans placed by odometry
  double mean_aligned = 0;
  // Accumulation over the found answers.
  double aligned_sum = 0;
  bool have_last = false;
  Pose2d last_pose, last_odom;

  /// A found pose with its odometry and its end points (base frame): aligned fraction, and
  /// agreement with the previous found pose moved by the odometry (< 0.5 m, < 10°).
  void add_found(const OccupancyGrid& grid, const Pose2d& T, const Pose2d& odom, std::vector<Eigen::Vector2d> ends) {
    ++found;
    for (auto& p : ends) p = T * p;
    aligned_sum += grid.fraction_near_occupied(ends, 0.1);
    if (have_last) {
      const Pose2d predicted = last_pose * last_odom.between(odom);
      ++pairs;
      consistent += (predicted.translation() - T.translation()).norm() < 0.5 &&
                            std::abs(angle_diff(predicted.yaw, T.yaw)) < deg_to_rad(10.0)
                        ? 1
                        : 0;
    }
    have_last = true;
    last_pose = T;
    last_odom = odom;
    mean_aligned = aligned_sum / found;
  }
};

// The paper's loop trusts its own history (as `relocalize --track` does): the answers of the
// history's stages are not cross-checked against the whole map, which guards a relocalization
// request against a stale history.
RelocalizerParams tracking(RelocalizerParams p) {
  p.prior_global_check = p.spiral_global_check = false;
  p.prior_trust_score = p.accept_score;
  return p;
}

constexpr std::size_t kOdometryScans = 5;

// The relocalizer's loop over a log (see the file comment).
TrackStats track(Relocalizer<double>& rel, const std::vector<LoggedScan>& log, const Pose2d& T_base_laser) {
  TrackStats st;
  std::vector<std::pair<Pose2d, Pose2d>> accepted;  // (pose, odometry then)
  PoseHistory<double> h;
  std::vector<Eigen::Vector2d> extra, origins, pts;
  for (std::size_t n = 0; n < log.size(); ++n) {
    const LoggedScan& s = log[n];
    RelocalizationRequest<double> req;
    req.scan = &s.scan;
    req.T_base_laser = T_base_laser;
    h.clear();
    const std::size_t first = accepted.size() > 10 ? accepted.size() - 10 : 0;
    for (std::size_t i = first; i < accepted.size(); ++i) h.add(accepted[i].first * accepted[i].second.between(s.odom));
    if (!h.empty()) {
      req.history = &h;
      req.has_imu_yaw = true;
      req.imu_yaw = h.latest().yaw;
    } else {
      // No track yet: the last scans placed by odometry widen the view (a single 180° scan of a
      // corridor fits many places).
      extra.clear();
      origins.clear();
      for (std::size_t k = n > kOdometryScans ? n - kOdometryScans : 0; k < n; ++k) {
        const Pose2d T_now_laser = s.odom.between(log[k].odom) * T_base_laser;
        scan_to_points(log[k].scan, T_now_laser, pts);
        extra.insert(extra.end(), pts.begin(), pts.end());
        origins.insert(origins.end(), pts.size(), T_now_laser.translation());
      }
      req.extra_points_base = Span<const Eigen::Vector2d>(extra.data(), extra.size());
      req.extra_origins_base = Span<const Eigen::Vector2d>(origins.data(), origins.size());
    }
    const auto r = rel.relocalize(req);
    ++st.requests;
    if (!r.ok()) continue;
    if (st.found == 0) {
      st.first_found = int(n);
      st.first_used_extra = r.extra_points > 0;
    }
    st.add_found(rel.grid(), r.T_map_base, s.odom, rel.static_points());
    accepted.emplace_back(r.T_map_base, s.odom);
  }
  return st;
}

// The same log through the library Tracker (odometry in every request): found answers are
// counted, aligned and checked against the odometry like the loop's.
TrackStats track_with_tracker(Relocalizer<double>& rel, const TrackerParams& params, const std::vector<LoggedScan>& log,
                              const Pose2d& T_base_laser) {
  TrackStats st;
  Tracker<double> tr;
  REQUIRE(tr.init(rel, params).ok());
  for (const LoggedScan& s : log) {
    TrackerRequest<double> q;
    q.scan = &s.scan;
    q.T_base_laser = T_base_laser;
    q.has_odom = true;
    q.T_odom_base = s.odom;
    const TrackerResult<double> r = tr.track(q);
    ++st.requests;
    if (!r.ok()) continue;
    std::vector<Eigen::Vector2d> ends;
    scan_to_points(s.scan, T_base_laser, ends);
    st.add_found(rel.grid(), r.T_map_base, s.odom, std::move(ends));
  }
  return st;
}

}  // namespace

TEST_CASE("Real data: CMU Wean Hall scans line up with the BeeSoft map along robotdata1", "[reloc][data]") {
  LIDARLOC_REQUIRE_DATA(map_path, "cmu-wean/map/wean.dat.gz");
  LIDARLOC_REQUIRE_DATA(log_path, "cmu-wean/log/robotdata1.log.gz");
  Result<OccupancyGrid> grid = load_beesoft_map(map_path);
  REQUIRE(grid.ok());
  RelocalizerParams p;
  p.field.sigma_hit_m = 0.2;  // two cells of the 10 cm map
  p.accept_score = p.spiral_accept_score = p.global_accept_score = 0.5;
  p.min_free_space_consistency = 0.0;  // the map's walls are blurred bands: beams graze them
  Relocalizer<double> rel;
  REQUIRE(rel.build(grid.value(), tracking(p)).ok());
  const std::vector<LoggedScan> log = read_wean_log(log_path, 10, 25);
  REQUIRE(log.size() == 25);
  const TrackStats st = track(rel, log, Pose2d(0.25, 0.0, 0.0));
  INFO("found " << st.found << " consistent " << st.consistent << "/" << st.pairs << " aligned " << st.mean_aligned
                 << " first found " << st.first_found);
  // A single 180° scan of a Wean corridor fits many places: the first requests are ambiguous until
  // the earlier scans placed by odometry give a wider view; from then on the loop tracks.
  CHECK(st.first_used_extra);
  CHECK(st.first_found <= 5);
  CHECK(st.found >= 20);
  CHECK(st.consistent >= st.pairs - 2);
  CHECK(st.mean_aligned > 0.8);
}

TEST_CASE("Real data: socspioneer lgfloor Hokuyo scans line up with the map_server map", "[reloc][data]") {
  LIDARLOC_REQUIRE_DATA(yaml, "socspioneer-lgfloor/lgfloor.yaml");
  LIDARLOC_REQUIRE_DATA(scans, "socspioneer-lgfloor/scans.jsonl");
  LIDARLOC_REQUIRE_DATA(odom, "socspioneer-lgfloor/odom.txt");
  Result<OccupancyGrid> grid = load_map_yaml(yaml);
  REQUIRE(grid.ok());
  Relocalizer<double> rel;
  REQUIRE(rel.build(grid.value(), tracking(RelocalizerParams{})).ok());
  const std::vector<LoggedScan> log = read_lgfloor(scans, odom, 10, 30);
  REQUIRE(log.size() == 30);
  REQUIRE(log[0].scan.validate().ok());
  CHECK(log[0].scan.size() == 512);
  const TrackStats st = track(rel, log, Pose2d(0.135, 0.0, 0.0));
  INFO("found " << st.found << " consistent " << st.consistent << "/" << st.pairs << " aligned " << st.mean_aligned);
  CHECK(st.found >= 27);
  CHECK(st.consistent >= 0.8 * st.pairs);
  CHECK(st.mean_aligned > 0.75);
}

TEST_CASE("Real data: the Tracker follows lgfloor and Wean Hall with odometry, never jumping", "[reloc][data][tracker]") {
  LIDARLOC_REQUIRE_DATA(yaml, "socspioneer-lgfloor/lgfloor.yaml");
  LIDARLOC_REQUIRE_DATA(scans, "socspioneer-lgfloor/scans.jsonl");
  LIDARLOC_REQUIRE_DATA(odom, "socspioneer-lgfloor/odom.txt");
  LIDARLOC_REQUIRE_DATA(map_path, "cmu-wean/map/wean.dat.gz");
  LIDARLOC_REQUIRE_DATA(log_path, "cmu-wean/log/robotdata1.log.gz");
  {
    Result<OccupancyGrid> grid = load_map_yaml(yaml);
    REQUIRE(grid.ok());
    Relocalizer<double> rel;
    REQUIRE(rel.build(grid.value(), RelocalizerParams{}).ok());
    const TrackStats st = track_with_tracker(rel, TrackerParams{}, read_lgfloor(scans, odom, 10, 30), Pose2d(0.135, 0.0, 0.0));
    INFO("lgfloor: found " << st.found << " consistent " << st.consistent << "/" << st.pairs << " aligned " << st.mean_aligned);
    CHECK(st.found >= 26);
    CHECK(st.consistent == st.pairs);  // the loop of relocalize() has 0.8 · pairs here
    CHECK(st.mean_aligned > 0.8);
  }
  {
    Result<OccupancyGrid> grid = load_beesoft_map(map_path);
    REQUIRE(grid.ok());
    RelocalizerParams p;  // as in the Wean test above
    p.field.sigma_hit_m = 0.2;
    p.accept_score = p.spiral_accept_score = p.global_accept_score = 0.5;
    p.min_free_space_consistency = 0.0;
    Relocalizer<double> rel;
    REQUIRE(rel.build(grid.value(), p).ok());
    TrackerParams tp;
    tp.track_min_score = 0.5;
    tp.min_free_space_consistency = 0.0;
    const TrackStats st = track_with_tracker(rel, tp, read_wean_log(log_path, 10, 25), Pose2d(0.25, 0.0, 0.0));
    INFO("Wean: found " << st.found << " consistent " << st.consistent << "/" << st.pairs << " aligned " << st.mean_aligned);
    // The first scan is ambiguous to relocalize() (its corridors fit several places); the tracker
    // commits after 3 scans of a clear lead, and the long corridor then stays ambiguous a while.
    CHECK(st.found >= 16);
    CHECK(st.consistent == st.pairs);
    CHECK(st.mean_aligned > 0.8);
  }
}
