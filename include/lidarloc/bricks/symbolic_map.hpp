#pragma once
/// @file
/// SymbolicMap — the global model of the arena (paper 002, §2.5.1): typed objects in the map frame,
/// each with a confidence. A detection within `cluster_size_m` of an object of its type does not
/// add an object but raises that object's confidence, and moves it to the confidence-weighted
/// running mean of its detections; a detection outside the arena bounds is rejected. Objects are
/// polled by type and confidence (the EM pattern fitter's input, §3.4.2).
///
/// Types are small integers (the brick pipeline uses BrickClass values); the map does not
/// interpret them. Positions are 2D (x, y) plus a mean height z (informative only).
/// Lookup: a hash of cluster_size cells per type, so an insertion costs O(1) whatever the map's
/// size. An object that drifts into another cell is re-linked.
///
/// Heap: reserve(n) makes the first n objects allocation-free (the default constructor reserves
/// `SymbolicMapParams::initial_capacity`); past that the map grows like a vector. Thread safety:
/// const functions may run concurrently; insert/clear need exclusive access. No exceptions.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/grid_index.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"

namespace lidarloc {

struct SymbolicMapParams {
  double cluster_size_m = 0.5;  ///< Table 4.1: detections closer than this to an object merge into it
  /// Arena bounds (map frame): detections outside [min, max] are rejected (§2.5.1). ±inf: none.
  double min_x_m = -std::numeric_limits<double>::infinity();
  double max_x_m = std::numeric_limits<double>::infinity();
  double min_y_m = -std::numeric_limits<double>::infinity();
  double max_y_m = std::numeric_limits<double>::infinity();
  std::size_t initial_capacity = 4096;  ///< objects reserved up front
  std::size_t max_objects = 1000000;    ///< further new objects are rejected (counted)

  const char* invalid_reason() const {
    if (!std::isfinite(cluster_size_m) || !(cluster_size_m > 0.0)) return "SymbolicMapParams::cluster_size_m must be finite and > 0";
    if (std::isnan(min_x_m) || std::isnan(max_x_m) || !(max_x_m > min_x_m)) return "SymbolicMapParams: max_x_m must exceed min_x_m";
    if (std::isnan(min_y_m) || std::isnan(max_y_m) || !(max_y_m > min_y_m)) return "SymbolicMapParams: max_y_m must exceed min_y_m";
    if (max_objects < 1) return "SymbolicMapParams::max_objects must be >= 1";
    return nullptr;
  }
  bool inside(double x, double y) const { return x >= min_x_m && x <= max_x_m && y >= min_y_m && y <= max_y_m; }
};

/// One object of the map.
struct MapObject {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  ///< confidence-weighted mean (map frame, m)
  double z = 0.0;                  ///< weighted mean height of its detections (m)
  double confidence = 0.0;         ///< sum of the detections' confidences
  std::uint32_t detections = 0;    ///< how many detections merged into it
  std::uint32_t last_update = 0;   ///< stamp of the latest detection (caller's frame counter)
  std::uint8_t type = 0;
};

enum class MapInsert : std::uint8_t {
  added,           ///< a new object
  merged,          ///< raised an existing object's confidence
  outside_bounds,  ///< rejected: outside the arena
  invalid,         ///< rejected: non-finite position or confidence ≤ 0
  full,            ///< rejected: max_objects reached
};

inline const char* to_string(MapInsert m) {
  switch (m) {
    case MapInsert::added: return "added";
    case MapInsert::merged: return "merged";
    case MapInsert::outside_bounds: return "outside_bounds";
    case MapInsert::invalid: return "invalid";
    case MapInsert::full: return "full";
  }
  return "unknown";
}

struct MapInsertResult {
  MapInsert what = MapInsert::invalid;
  std::uint32_t object = std::numeric_limits<std::uint32_t>::max();  ///< the object added or raised
  bool accepted() const { return what == MapInsert::added || what == MapInsert::merged; }
};

class SymbolicMap {
 public:
  explicit SymbolicMap(const SymbolicMapParams& params = {}) { reset(params); }

  /// Empties the map and takes new parameters (invalid parameters: every insert is rejected as
  /// invalid; see status()).
  Status reset(const SymbolicMapParams& params) {
    params_ = params;
    status_ = lidarloc::validate(params);
    objects_.clear();
    next_.clear();
    cell_key_.clear();
    table_.assign(1024, Slot{});
    used_slots_ = 0;
    counts_ = {};
    if (status_.ok()) reserve(params.initial_capacity);
    inv_cell_ = status_.ok() ? 1.0 / params.cluster_size_m : 1.0;
    return status_;
  }
  void clear() { reset(params_); }
  void reserve(std::size_t n) {
    objects_.reserve(n);
    next_.reserve(n);
    cell_key_.reserve(n);
    std::size_t cap = table_.size();
    while (cap < 2 * n) cap *= 2;
    if (cap != table_.size()) rehash(cap);
  }

  const Status& status() const { return status_; }
  const SymbolicMapParams& params() const { return params_; }

  /// Adds a detection of `type` at xy (map frame) with confidence > 0 (`stamp`: e.g. frame index).
  MapInsertResult insert(std::uint8_t type, const Eigen::Vector2d& xy, double z, double confidence,
                         std::uint32_t stamp = 0) {
    MapInsertResult r;
    if (!status_.ok() || !xy.allFinite() || !std::isfinite(z) || !(confidence > 0.0) || !std::isfinite(confidence)) {
      ++counts_.invalid;
      r.what = MapInsert::invalid;
      return r;
    }
    if (!params_.inside(xy.x(), xy.y())) {
      ++counts_.outside;
      r.what = MapInsert::outside_bounds;
      return r;
    }
    const std::uint32_t near = nearest(type, xy, params_.cluster_size_m);
    if (near != kNone) {
      MapObject& o = objects_[near];
      const double w = o.confidence + confidence;
      o.position = (o.confidence * o.position + confidence * xy) / w;
      o.z = (o.confidence * o.z + confidence * z) / w;
      o.confidence = w;
      ++o.detections;
      o.last_update = stamp;
      relink(near);
      ++counts_.merged;
      r.what = MapInsert::merged;
      r.object = near;
      return r;
    }
    if (objects_.size() >= params_.max_objects) {
      ++counts_.full;
      r.what = MapInsert::full;
      return r;
    }
    MapObject o;
    o.position = xy;
    o.z = z;
    o.confidence = confidence;
    o.detections = 1;
    o.last_update = stamp;
    o.type = type;
    grow_if_needed();
    const std::uint32_t id = std::uint32_t(objects_.size());
    objects_.push_back(o);
    next_.push_back(kNone);
    cell_key_.push_back(key_of(type, xy));
    link(id);
    ++counts_.added;
    r.what = MapInsert::added;
    r.object = id;
    return r;
  }

  /// The object of `type` nearest to xy within radius_m, or kNone.
  std::uint32_t nearest(std::uint8_t type, const Eigen::Vector2d& xy, double radius_m) const {
    std::uint32_t best = kNone;
    double best_d2 = radius_m * radius_m;
    const std::int64_t cx = cell_coord(xy.x()), cy = cell_coord(xy.y());
    const std::int64_t reach = std::int64_t(std::ceil(radius_m * inv_cell_));
    for (std::int64_t dx = -reach; dx <= reach; ++dx)
      for (std::int64_t dy = -reach; dy <= reach; ++dy) {
        const std::size_t slot = find_slot(pack(type, cx + dx, cy + dy));
        if (table_[slot].head == kNone) continue;
        for (std::uint32_t o = table_[slot].head; o != kNone; o = next_[o]) {
          const double d2 = (objects_[o].position - xy).squaredNorm();
          if (d2 <= best_d2) {
            best_d2 = d2;
            best = o;
          }
        }
      }
    return best;
  }

  /// Indices of the objects of `type` with confidence ≥ min_confidence (appended to `out`).
  void poll(std::uint8_t type, double min_confidence, std::vector<std::uint32_t>& out) const {
    for (std::uint32_t i = 0; i < objects_.size(); ++i)
      if (objects_[i].type == type && objects_[i].confidence >= min_confidence) out.push_back(i);
  }
  /// The object of `type` with the highest confidence, or kNone.
  std::uint32_t strongest(std::uint8_t type) const {
    std::uint32_t best = kNone;
    for (std::uint32_t i = 0; i < objects_.size(); ++i)
      if (objects_[i].type == type && (best == kNone || objects_[i].confidence > objects_[best].confidence)) best = i;
    return best;
  }

  const std::vector<MapObject>& objects() const { return objects_; }
  const MapObject& object(std::uint32_t i) const { return objects_[i]; }
  std::size_t size() const { return objects_.size(); }
  bool empty() const { return objects_.empty(); }

  /// Insert outcomes since the last reset.
  struct Counts {
    std::size_t added = 0, merged = 0, outside = 0, invalid = 0, full = 0;
  };
  const Counts& counts() const { return counts_; }

  static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

 private:
  struct Slot {
    std::uint64_t key = 0;
    std::uint32_t head = kNone;  ///< first object of the cell; kNone with used = false: empty
    bool used = false;
  };

  std::int64_t cell_coord(double v) const { return floor_index<std::int64_t>(v * inv_cell_); }
  /// (type, cell x, cell y) → 64 bits: 8 bits type, 28 bits per coordinate (±1.3e8 cells).
  static std::uint64_t pack(std::uint8_t type, std::int64_t cx, std::int64_t cy) {
    const std::uint64_t mask = (std::uint64_t(1) << 28) - 1;
    return (std::uint64_t(type) << 56) | ((std::uint64_t(cx) & mask) << 28) | (std::uint64_t(cy) & mask);
  }
  std::uint64_t key_of(std::uint8_t type, const Eigen::Vector2d& xy) const {
    return pack(type, cell_coord(xy.x()), cell_coord(xy.y()));
  }
  static std::size_t hash(std::uint64_t k) {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    return std::size_t(k);
  }
  /// Slot holding `key`, or the empty slot where it would go (linear probing; cells are never
  /// deleted, only emptied, so probing stays correct).
  std::size_t find_slot(std::uint64_t key) const {
    const std::size_t mask = table_.size() - 1;
    std::size_t s = hash(key) & mask;
    while (table_[s].used && table_[s].key != key) s = (s + 1) & mask;
    return s;
  }
  /// Keeps the table at most half full before a link may occupy a new slot.
  void grow_if_needed() {
    if (2 * (used_slots_ + 1) > table_.size()) rehash(table_.size() * 2);
  }
  void link(std::uint32_t id) {
    const std::size_t s = find_slot(cell_key_[id]);
    if (!table_[s].used) {
      table_[s].used = true;
      table_[s].key = cell_key_[id];
      ++used_slots_;
    }
    next_[id] = table_[s].head;
    table_[s].head = id;
  }
  void unlink(std::uint32_t id) {
    const std::size_t s = find_slot(cell_key_[id]);
    std::uint32_t* p = &table_[s].head;
    while (*p != kNone && *p != id) p = &next_[*p];
    if (*p == id) *p = next_[id];
    next_[id] = kNone;
  }
  void relink(std::uint32_t id) {
    const std::uint64_t k = key_of(objects_[id].type, objects_[id].position);
    if (k == cell_key_[id]) return;
    grow_if_needed();  // first: a rehash links every object under its current key
    unlink(id);
    cell_key_[id] = k;
    link(id);
  }
  void rehash(std::size_t cap) {
    table_.assign(cap, Slot{});
    used_slots_ = 0;
    for (std::uint32_t id = 0; id < objects_.size(); ++id) next_[id] = kNone;
    for (std::uint32_t id = 0; id < objects_.size(); ++id) link(id);
  }

  SymbolicMapParams params_{};
  Status status_;
  double inv_cell_ = 2.0;
  std::vector<MapObject> objects_;
  std::vector<std::uint32_t> next_;
  std::vector<std::uint64_t> cell_key_;
  std::vector<Slot> table_;
  std::size_t used_slots_ = 0;
  Counts counts_{};
};

}  // namespace lidarloc
