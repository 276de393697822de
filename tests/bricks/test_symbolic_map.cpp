// SymbolicMap (paper 002 §2.5.1): merging within cluster_size, confidence-weighted running means,
// arena bounds, polling; against a brute-force linear-scan oracle.
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/bricks/symbolic_map.hpp"
#include "lidarloc/core/rng.hpp"

using namespace lidarloc;

namespace {
/// The definition, written as plainly as possible.
struct OracleMap {
  double cluster = 0.5;
  std::vector<MapObject> objects;
  void insert(std::uint8_t type, const Eigen::Vector2d& xy, double z, double conf) {
    int best = -1;
    double best_d = cluster;
    for (std::size_t i = 0; i < objects.size(); ++i) {
      if (objects[i].type != type) continue;
      const double d = (objects[i].position - xy).norm();
      if (d <= best_d) {
        best_d = d;
        best = int(i);
      }
    }
    if (best < 0) {
      MapObject o;
      o.position = xy;
      o.z = z;
      o.confidence = conf;
      o.detections = 1;
      o.type = type;
      objects.push_back(o);
      return;
    }
    MapObject& o = objects[std::size_t(best)];
    o.position = (o.confidence * o.position + conf * xy) / (o.confidence + conf);
    o.z = (o.confidence * o.z + conf * z) / (o.confidence + conf);
    o.confidence += conf;
    ++o.detections;
  }
};
}  // namespace

TEST_CASE("SymbolicMap merges detections within cluster_size into confidence-weighted means", "[bricks][symbolic_map]") {
  SymbolicMapParams p;
  p.min_x_m = 0;
  p.max_x_m = 60;
  p.min_y_m = 0;
  p.max_y_m = 40;
  SymbolicMap map(p);
  REQUIRE(map.status().ok());
  const MapInsertResult a = map.insert(0, {10.0, 10.0}, 0.1, 0.1, 1);
  CHECK(a.what == MapInsert::added);
  const MapInsertResult b = map.insert(0, {10.3, 10.0}, 0.3, 0.3, 2);
  CHECK(b.what == MapInsert::merged);
  CHECK(b.object == a.object);
  const MapObject& o = map.object(a.object);
  CHECK(o.confidence == Approx(0.4));
  CHECK(o.position.x() == Approx((0.1 * 10.0 + 0.3 * 10.3) / 0.4));
  CHECK(o.z == Approx((0.1 * 0.1 + 0.3 * 0.3) / 0.4));
  CHECK(o.detections == 2);
  CHECK(o.last_update == 2);
  CHECK(map.insert(1, {10.0, 10.0}, 0, 0.1).what == MapInsert::added);      // other type
  CHECK(map.insert(0, {10.9, 10.0}, 0, 0.1).what == MapInsert::added);      // 0.675 m away
  CHECK(map.insert(0, {-1.0, 10.0}, 0, 0.1).what == MapInsert::outside_bounds);
  CHECK(map.insert(0, {10.0, 41.0}, 0, 0.1).what == MapInsert::outside_bounds);
  CHECK(map.insert(0, {std::nan(""), 1.0}, 0, 0.1).what == MapInsert::invalid);
  CHECK(map.insert(0, {1.0, 1.0}, 0, 0.0).what == MapInsert::invalid);
  CHECK(map.size() == 3);
  CHECK(map.counts().outside == 2);
  CHECK(map.counts().invalid == 2);
  std::vector<std::uint32_t> polled;
  map.poll(0, 0.2, polled);
  REQUIRE(polled.size() == 1);
  CHECK(polled[0] == a.object);
  polled.clear();
  map.poll(0, 0.0, polled);
  CHECK(polled.size() == 2);
  CHECK(map.strongest(0) == a.object);
  CHECK(map.strongest(7) == SymbolicMap::kNone);
  CHECK(map.nearest(0, {10.8, 10.0}, 0.5) != a.object);
  map.clear();
  CHECK(map.empty());
  SymbolicMapParams bad;
  bad.cluster_size_m = 0;
  SymbolicMap broken(bad);
  CHECK(!broken.status().ok());
  CHECK(broken.insert(0, {1, 1}, 0, 1).what == MapInsert::invalid);
}

TEST_CASE("SymbolicMap equals the linear-scan definition on random detections", "[bricks][symbolic_map]") {
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    Rng rng(seed);
    SymbolicMapParams p;
    p.initial_capacity = 16;  // force table growth and rehashes
    SymbolicMap map(p);
    OracleMap oracle;
    // Clustered detections (objects that drift across cells as their means move) plus noise.
    std::vector<Eigen::Vector2d> centres;
    for (int k = 0; k < 60; ++k) centres.push_back({rng.uniform(-20, 20), rng.uniform(-20, 20)});
    for (int i = 0; i < 4000; ++i) {
      const std::uint8_t type = std::uint8_t(rng.uniform_index(3));
      Eigen::Vector2d xy;
      if (rng.uniform01() < 0.8) {
        const Eigen::Vector2d& c = centres[rng.uniform_index(std::uint32_t(centres.size()))];
        // (named draws: a call's argument order is unspecified; this is the order g++ used)
        const double dy = rng.normal(0, 0.2), dx = rng.normal(0, 0.2);
        xy = c + Eigen::Vector2d(dx, dy);
      } else {
        xy = {rng.uniform(-25, 25), rng.uniform(-25, 25)};
      }
      const double conf = rng.uniform(0.05, 1.0), z = rng.uniform(0, 0.4);
      map.insert(type, xy, z, conf);
      oracle.insert(type, xy, z, conf);
    }
    REQUIRE(map.size() == oracle.objects.size());
    for (std::size_t i = 0; i < map.size(); ++i) {
      CHECK(map.object(std::uint32_t(i)).type == oracle.objects[i].type);
      CHECK(map.object(std::uint32_t(i)).detections == oracle.objects[i].detections);
      CHECK((map.object(std::uint32_t(i)).position - oracle.objects[i].position).norm() < 1e-9);
      CHECK(map.object(std::uint32_t(i)).confidence == Approx(oracle.objects[i].confidence));
    }
  }
}

TEST_CASE("SymbolicMap rejects new objects beyond max_objects", "[bricks][symbolic_map]") {
  SymbolicMapParams p;
  p.max_objects = 2;
  SymbolicMap map(p);
  CHECK(map.insert(0, {0, 0}, 0, 1).accepted());
  CHECK(map.insert(0, {5, 0}, 0, 1).accepted());
  CHECK(map.insert(0, {10, 0}, 0, 1).what == MapInsert::full);
  CHECK(map.insert(0, {10.2, 0}, 0, 1).what == MapInsert::full);
  CHECK(map.insert(0, {5.2, 0}, 0, 1).what == MapInsert::merged);
  CHECK(map.counts().full == 2);
}
