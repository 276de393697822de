#pragma once
/// @file
/// Colour clustering of a coloured ring (paper 002, §3.6, Algorithm 6).
///
/// Bricks stacked without gaps make one straight lidar segment; their colours tell them apart.
/// Algorithm 6 walks one ring ordered by azimuth and grows a cluster while the next point is
/// within C (m) of the cluster's last point and within T (colour distance) of the cluster's
/// running mean colour ("the color distance is computed from the whole cluster mean to a new
/// point ... the clusters are split only in sharp color transitions"); clusters of more than
/// min_size points are kept. Colours are compared in CIELAB (the thesis: green and blue separate
/// far better there than in HSV), as the CIE76 ΔE (Euclidean distance in L*a*b*).
/// Two details the pseudo-code leaves open: the point that ends a cluster starts the next one
/// (the pseudo-code would drop it), and the last cluster of the ring is kept too.
/// One deviation (`tolerate_outliers`, default 1; 0 = the thesis): up to that many consecutive
/// points that are near but of another colour are held back instead of ending the cluster; if the
/// next point matches the cluster again they join it (as points, not in the colour mean). Camera
/// noise on dark paint (the blue brick) otherwise cuts a brick in two at every noisy pixel.
/// A cluster's colour class is the nearest of the reference brick colours (within max_delta_e).
/// Colours: core/colour.hpp (Rgb8, CIELAB, ΔE).
/// Heap: the clusterer owns its buffers (allocation-free after the largest ring). Thread safety:
/// one clusterer per thread; the free functions are pure. No exceptions.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/bricks/brick_types.hpp"
#include "lidarloc/core/colour.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"

namespace lidarloc {

/// Reference paint colours of the four bricks (sRGB), for naming a cluster's colour.
struct BrickPalette {
  std::array<Rgb8, kBrickColourCount> rgb = {Rgb8{200, 30, 35}, Rgb8{40, 150, 60}, Rgb8{30, 70, 180}, Rgb8{240, 130, 20}};
  std::array<Lab, kBrickColourCount> lab() const {
    std::array<Lab, kBrickColourCount> l;
    for (std::size_t k = 0; k < kBrickColourCount; ++k) l[k] = rgb_to_lab(rgb[k]);
    return l;
  }
};

/// A palette's CIELAB, recomputed only when its sRGB colours change: rgb_to_lab costs three pow
/// and three cbrt per colour, and the clusterer names every cluster (once per segment in the
/// brick pipeline: hundreds per frame).
class PaletteLabCache {
 public:
  const std::array<Lab, kBrickColourCount>& get(const BrickPalette& p) {
    bool same = valid_;
    for (std::size_t k = 0; same && k < kBrickColourCount; ++k)
      same = p.rgb[k].r == rgb_[k].r && p.rgb[k].g == rgb_[k].g && p.rgb[k].b == rgb_[k].b;
    if (!same) {
      rgb_ = p.rgb;
      lab_ = p.lab();
      valid_ = true;
    }
    return lab_;
  }

 private:
  bool valid_ = false;
  std::array<Rgb8, kBrickColourCount> rgb_{};
  std::array<Lab, kBrickColourCount> lab_{};
};

struct ColourClusterParams {
  double cluster_distance_m = 0.07;  ///< C (3D distance to the cluster's last point)
  double colour_distance = 25.0;     ///< T: ΔE*ab to the cluster's running mean colour
  std::uint32_t min_size = 10;       ///< min_size (Table 4.1): clusters must have more points
  double max_delta_e = 40.0;         ///< a cluster is named after the nearest palette colour within this
  std::uint32_t tolerate_outliers = 1;  ///< consecutive off-colour points held back (0: thesis)
  BrickPalette palette{};

  const char* invalid_reason() const {
    if (!std::isfinite(cluster_distance_m) || !(cluster_distance_m > 0.0)) return "ColourClusterParams::cluster_distance_m must be > 0";
    if (!std::isfinite(colour_distance) || !(colour_distance > 0.0)) return "ColourClusterParams::colour_distance must be > 0";
    if (!std::isfinite(max_delta_e) || !(max_delta_e > 0.0)) return "ColourClusterParams::max_delta_e must be > 0";
    return nullptr;
  }
  Status validate() const {
    if (const char* why = invalid_reason()) return {ErrorCode::invalid_argument, why};
    return {};
  }
};

template <typename Scalar>
struct ColourCluster {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  std::uint32_t first = 0, count = 0;  ///< its points in ColourClusterer::point_indices()
  Vec3 a = Vec3::Zero(), b = Vec3::Zero();  ///< first and last point (scan order)
  Scalar length_m = 0;                 ///< xy distance a → b
  Lab mean_lab = Lab::Zero();
  BrickClass colour = BrickClass::none;  ///< nearest palette colour within max_delta_e, else none
  float colour_error = 0.f;            ///< ΔE to that palette colour
};

enum class ColourClusterStatus { ok = 0, invalid_params, empty_input };

inline const char* to_string(ColourClusterStatus s) {
  switch (s) {
    case ColourClusterStatus::ok: return "ok";
    case ColourClusterStatus::invalid_params: return "invalid_params";
    case ColourClusterStatus::empty_input: return "empty_input";
  }
  return "unknown";
}

struct ColourClusterResult {
  ColourClusterStatus status = ColourClusterStatus::empty_input;
  const char* reason = "no points";
  std::size_t points = 0;        ///< finite points with a finite colour
  std::size_t clusters = 0;      ///< kept
  std::size_t too_small = 0;     ///< clusters of ≤ min_size points
  std::size_t colour_splits = 0; ///< clusters ended by the colour test (not the distance)
  std::size_t held_outliers = 0; ///< off-colour points that rejoined their cluster
  bool ok() const { return status == ColourClusterStatus::ok; }
};

template <typename Scalar = float>
class ColourClusterer {
 public:
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Cluster = ColourCluster<Scalar>;

  void clear() {
    clusters_.clear();
    point_indices_.clear();
  }

  /// Algorithm 6 on one ring (view indices in azimuth order), `lab[i]` the colour of view point i.
  /// Clusters are appended (clear() between frames).
  ColourClusterResult cluster_ring(const PointView& view, IndexSpan ring, Span<const Lab> lab,
                                   const ColourClusterParams& params) {
    ColourClusterResult res;
    if (const char* why = params.invalid_reason()) {
      res.status = ColourClusterStatus::invalid_params;
      res.reason = why;
      return res;
    }
    LIDARLOC_ASSERT(lab.size() >= view.size(), "one colour per view point");
    palette_ = palette_cache_.get(params.palette);
    const Scalar c2 = Scalar(params.cluster_distance_m * params.cluster_distance_m);
    const float t = float(params.colour_distance);
    cur_.clear();
    pending_.clear();
    Vec3 last = Vec3::Zero();
    Lab sum = Lab::Zero();
    ring_ = ring;
    for (std::uint32_t pos = 0; pos < ring.size(); ++pos) {
      const std::uint32_t i = ring[pos];
      LIDARLOC_ASSERT(i < view.size(), "point index out of range");
      const Vec3 p = view.point<Scalar>(i);
      const Lab& c = lab[i];
      if (!p.allFinite() || !c.allFinite()) continue;
      ++res.points;
      if (!cur_.empty()) {
        const bool near = (p - last).squaredNorm() < c2;
        const bool same = delta_e76(c, Lab(sum / float(cur_.size()))) < t;
        if (near && same) {
          res.held_outliers += pending_.size();
          held_.insert(held_.end(), pending_.begin(), pending_.end());
          pending_.clear();
        } else if (near && pending_.size() < params.tolerate_outliers) {
          pending_.push_back(pos);  // off-colour, held back
          last = p;
          continue;
        } else {
          if (near) ++res.colour_splits;
          close(view, sum, params, res);
          sum = Lab::Zero();
          // Near: the held-back points start the next cluster with this one; far: dropped.
          if (near)
            for (const std::uint32_t q : pending_) {
              cur_.push_back(q);
              sum += lab[ring[q]];
            }
          pending_.clear();
        }
      }
      cur_.push_back(pos);
      sum += c;
      last = p;
    }
    if (!cur_.empty()) close(view, sum, params, res);
    if (res.points == 0) {
      res.reason = ring.empty() ? "no points" : "no finite point with a finite colour";
      return res;
    }
    res.status = ColourClusterStatus::ok;
    res.reason = "";
    return res;
  }

  const std::vector<Cluster>& clusters() const { return clusters_; }
  IndexSpan points(const Cluster& c) const { return IndexSpan(point_indices_.data() + c.first, c.count); }

 private:
  /// Ends the current cluster: cur_ holds the ring positions of its colour-counted points, held_
  /// those of the off-colour points that rejoined it.
  void close(const PointView& view, const Lab& sum, const ColourClusterParams& params, ColourClusterResult& res) {
    const std::size_t coloured = cur_.size();
    if (!held_.empty()) {
      cur_.insert(cur_.end(), held_.begin(), held_.end());
      held_.clear();
      std::sort(cur_.begin(), cur_.end());  // ring positions: back into scan order
    }
    if (cur_.size() <= params.min_size) {
      ++res.too_small;
      cur_.clear();
      return;
    }
    Cluster c;
    c.first = std::uint32_t(point_indices_.size());
    c.count = std::uint32_t(cur_.size());
    for (const std::uint32_t pos : cur_) point_indices_.push_back(ring_[pos]);
    c.a = view.point<Scalar>(ring_[cur_.front()]);
    c.b = view.point<Scalar>(ring_[cur_.back()]);
    c.length_m = std::hypot(c.b.x() - c.a.x(), c.b.y() - c.a.y());
    c.mean_lab = sum / float(coloured);
    float best = std::numeric_limits<float>::infinity();
    for (std::size_t k = 0; k < kBrickColourCount; ++k) {
      const float e = delta_e76(c.mean_lab, palette_[k]);
      if (e < best) {
        best = e;
        c.colour = BrickClass(k);
      }
    }
    c.colour_error = best;
    if (!(best <= float(params.max_delta_e))) c.colour = BrickClass::none;
    clusters_.push_back(c);
    ++res.clusters;
    cur_.clear();
  }

  std::vector<Cluster> clusters_;
  std::vector<std::uint32_t> point_indices_, cur_, pending_, held_;  // cur_, pending_, held_: ring positions
  IndexSpan ring_;
  std::array<Lab, kBrickColourCount> palette_{};
  PaletteLabCache palette_cache_;
};

}  // namespace lidarloc
