#pragma once
/// @file
/// BrickColourStage — the colour path of the brick pipeline (paper 002, §3.6, Algorithm 6):
/// colours the frame's non-ground points from a camera image through camera/ (LiDAR → camera
/// projection, nearest pixel, sRGB → CIELAB), then, per split-and-merge segment, runs
/// Algorithm 6 (ColourClusterer, running CIELAB mean) over its points in scan order and returns
/// the colour pieces the pipeline classifies (pipeline.hpp, BrickPipeline::classify).
///
/// Where Algorithm 6 runs: on the points of each split-and-merge segment, not on the whole ring
/// before split-and-merge. Both orders cut a ring where the colour changes sharply; since a
/// colour cut inside a straight run leaves two straight runs, split-and-merge would return the
/// same pieces, and this order keeps the LiDAR-only segmentation exactly as it is (the colour
/// path only refines and filters its segments).
///
/// Constants (BrickColourParams::cluster): C = 0.09 m (the pipeline's split-and-merge C, not the
/// thesis's 0.07 m: inside one segment consecutive points are < 0.09 m apart by construction, and
/// C = 0.07 m would cut faces on range noise — the deviation of brick_split_defaults()), T = 25
/// ΔE*ab (the thesis gives no value; the paints are ≥ 50 ΔE apart, camera noise and shading move
/// a face's points by < 15), min_size = 10 (Table 4.1) for a piece of a split; a segment that
/// yields no piece of more than min_size points keeps one piece with its mean colour.
///
/// The rules (decided on seeds 1–10 with brick_study --colour; docs/algorithms/bricks.md), for a
/// piece whose length class is a brick colour L and whose colour (nearest palette paint within
/// max_delta_e, else "not paint") is K:
///  - fewer than min_coloured_fraction of its points coloured (out of the image): no colour, the
///    LiDAR-only decision stands;
///  - K = L: confirmed; K ≠ L (another paint): rejected (a partial face of a neighbouring pile,
///    a person in red); K = not paint (sand, the grey wall, clothes, trunks, a shaded face):
///    kept by default (reject_not_paint, see there);
///  - no length class (too short or between classes) but K a paint other than red
///    (partial_colours), the piece at least partial_min_length_m long and not longer than K's
///    brick + max_err: a partial face of a K brick — assigned class K (a face cut by the field
///    of view or occlusion still tells where its pile is).
///
/// Heap: the stage owns its buffers (projection, colours, clusters); after a frame of the same
/// size, no allocation. Thread safety: one per pipeline. No exceptions.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/bricks/brick_types.hpp"
#include "lidarloc/bricks/colour_cluster.hpp"
#include "lidarloc/core/image.hpp"
#include "lidarloc/camera/projection.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/core/span.hpp"

namespace lidarloc {

/// Algorithm 6 constants of the colour path (see the file comment).
inline ColourClusterParams brick_colour_cluster_defaults() {
  ColourClusterParams p;
  p.cluster_distance_m = 0.09;
  p.colour_distance = 25.0;
  p.min_size = 10;
  return p;
}

struct BrickColourParams {
  ColourClusterParams cluster = brick_colour_cluster_defaults();
  ProjectionParams projection{0.3, 30.0, true, 0.0};  ///< depth window [0.3, 30] m (bricks are seen at 1–10 m)
  double min_coloured_fraction = 0.5;  ///< of a piece's points, else it has no colour
  bool reject_mismatch = true;         ///< length class ≠ colour → rejected
  /// Colour matches no paint → rejected. Off: on seeds 1–10 it rejected 2382 brick-length pieces,
  /// among them shaded true red faces (red line recall 46.7 → 43.8 %, red pile recall 91.3 →
  /// 90.8 %); a face of no paint colour is inconclusive (shadow, glare), another paint is not.
  bool reject_not_paint = false;
  bool assign_partial = true;          ///< no length class + paint colour → a partial face of that colour
  /// Paints whose partial faces are assigned (red, green, blue, orange).
  /// Not red: a red brick is 0.3 m, so its partial faces (0.15–0.34 m) are the size of any
  /// clutter piece of a red-ish surface; with red partials the red piles' precision fell to
  /// 99.5 % on seeds 1–10 (3 false of 609), without them 100 %.
  std::array<bool, kBrickColourCount> partial_colours = {false, true, true, true};
  double partial_min_length_m = 0.15;

  const char* invalid_reason() const {
    if (const char* w = cluster.invalid_reason()) return w;
    if (const char* w = projection.first_invalid_field()) return w;
    if (!(min_coloured_fraction >= 0.0 && min_coloured_fraction <= 1.0)) return "BrickColourParams::min_coloured_fraction must be in [0, 1]";
    if (!(partial_min_length_m >= 0.0)) return "BrickColourParams::partial_min_length_m must be >= 0";
    return nullptr;
  }
  Status validate() const {
    if (const char* why = invalid_reason()) return {ErrorCode::invalid_argument, why};
    return {};
  }
};

/// One colour piece of a segment (scan order), sensor frame.
template <typename Scalar>
struct BrickColourPiece {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  Vec3 a = Vec3::Zero(), b = Vec3::Zero();  ///< first and last point
  std::uint32_t count = 0;                  ///< points
  std::uint32_t coloured = 0;               ///< points with a colour
  double length_m = 0.0;                    ///< xy a → b
  BrickClass colour = BrickClass::none;     ///< nearest paint within max_delta_e, else none
  bool has_colour = false;                  ///< coloured ≥ min_coloured_fraction · count
  float colour_error = 0.f;                 ///< ΔE to that paint
};

template <typename Scalar = float>
class BrickColourStage {
 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Piece = BrickColourPiece<Scalar>;

  /// Intervals of the CIELAB f(t) table over [0, kLabTableMax] (see lab_of).
  static constexpr std::size_t kLabTableSize = 4096;
  static constexpr float kLabTableMax = 1.0625f;  ///< X/Xn, Y/Yn, Z/Zn of sRGB are ≤ 1.0000x

  BrickColourStage() {
    for (int i = 0; i < 256; ++i) linear_[std::size_t(i)] = float(detail::srgb_to_linear(i / 255.0));
    for (std::size_t i = 0; i <= kLabTableSize; ++i)
      lab_f_[i] = float(detail::lab_f(double(kLabTableMax) * double(i) / double(kLabTableSize)));
  }

  /// Camera and LiDAR → camera extrinsics (p_cam = R p_lidar + t). Invalid: reported, no colour.
  Status set_camera(const PinholeCamera<double>& camera, const Rigid3d& T_cam_lidar) {
    has_camera_ = false;
    Status s = projector_.set_camera(camera.template cast<Scalar>(), Rigid3<Scalar>(T_cam_lidar.template cast<Scalar>()));
    has_camera_ = s.ok();
    return s;
  }
  bool has_camera() const { return has_camera_; }
  const LidarCameraProjector<Scalar>& projector() const { return projector_; }

  /// Colours the points `subset` of the view from `image`; the other points get NaN (the
  /// pipeline passes the points of the segments whose class can depend on colour). Returns
  /// nullptr on success, else why the frame has no colour (no camera, an image of another size).
  const char* colour_points(const PointView& view, IndexSpan subset, const Image& image, const BrickColourParams& params) {
    // lab_ stays NaN but for the points coloured by the previous call (projected_.index): reset
    // those instead of refilling the whole view (12 bytes per point, ~17k points a frame).
    const Lab nan = Lab::Constant(std::numeric_limits<float>::quiet_NaN());
    for (const std::uint32_t i : projected_.index)
      if (i < lab_.size()) lab_[i] = nan;
    projected_.clear();
    lab_.resize(view.size(), nan);
    coloured_ = 0;
    if (!has_camera_) return "no valid camera";
    const PinholeCamera<Scalar>& cam = projector_.camera();
    if (image.empty() || image.width != cam.width || image.height != cam.height)
      return "the image size differs from the camera's";
    if (image.samples.size() != std::size_t(image.width) * image.height * image.channels) return "inconsistent image";
    projector_.project(view, subset, params.projection, projected_);
    for (std::size_t k = 0; k < projected_.size(); ++k) {
      const Vec2& px = projected_.pixel[k];
      const std::uint32_t u = std::min(image.width - 1, std::uint32_t(std::max(Scalar(0), px.x() + Scalar(0.5))));
      const std::uint32_t v = std::min(image.height - 1, std::uint32_t(std::max(Scalar(0), px.y() + Scalar(0.5))));
      std::uint8_t rgb[3];
      image.rgb8(u, v, rgb);
      lab_[projected_.index[k]] = lab_of(rgb);
      ++coloured_;
    }
    return nullptr;
  }
  /// CIELAB of every view point of the last colour_points (NaN: no colour).
  Span<const Lab> lab() const { return Span<const Lab>(lab_.data(), lab_.size()); }
  std::size_t coloured_points() const { return coloured_; }

  /// Algorithm 6 over one segment's points (scan order): its colour pieces (see the file comment).
  const std::vector<Piece>& pieces(const PointView& view, IndexSpan points, const BrickColourParams& params) {
    pieces_.clear();
    clusterer_.clear();
    if (points.empty() || lab_.size() < view.size()) return pieces_;
    // No point coloured (the segment is outside the camera's image: the arena camera sees 100° of
    // the LiDAR's 360°): Algorithm 6 finds no cluster, and the one piece below has no colour. Said at once
    // (a coloured point's L*a*b* is finite, the others are NaN: colour_points).
    bool any_colour = false;
    for (const std::uint32_t i : points)
      if (!std::isnan(lab_[i].x())) {
        any_colour = true;
        break;
      }
    if (!any_colour) {
      Piece p;
      p.count = std::uint32_t(points.size());
      p.a = view.point<Scalar>(points[0]);
      p.b = view.point<Scalar>(points[points.size() - 1]);
      p.length_m = double(std::hypot(p.b.x() - p.a.x(), p.b.y() - p.a.y()));
      pieces_.push_back(p);
      return pieces_;
    }
    const ColourClusterResult res = clusterer_.cluster_ring(view, points, lab(), params.cluster);
    if (res.ok() && clusterer_.clusters().size() > 1) {
      for (const auto& c : clusterer_.clusters()) {
        Piece p;
        p.a = c.a;
        p.b = c.b;
        p.count = c.count;
        p.coloured = c.count;
        p.length_m = double(c.length_m);
        p.colour = c.colour;
        p.colour_error = c.colour_error;
        p.has_colour = true;
        pieces_.push_back(p);
      }
      return pieces_;
    }
    // One piece (no split, or nothing above min_size): the whole segment with its mean colour.
    Piece p;
    p.count = std::uint32_t(points.size());
    p.a = view.point<Scalar>(points[0]);
    p.b = view.point<Scalar>(points[points.size() - 1]);
    p.length_m = double(std::hypot(p.b.x() - p.a.x(), p.b.y() - p.a.y()));
    Lab sum = Lab::Zero();
    for (const std::uint32_t i : points)
      if (lab_[i].allFinite()) {
        sum += lab_[i];
        ++p.coloured;
      }
    p.has_colour = p.coloured > 0 && double(p.coloured) >= params.min_coloured_fraction * double(p.count);
    if (p.has_colour) {
      const Lab mean = sum / float(p.coloured);
      const std::array<Lab, kBrickColourCount>& pal = palette_cache_.get(params.cluster.palette);
      float best = std::numeric_limits<float>::infinity();
      for (std::size_t k = 0; k < kBrickColourCount; ++k) {
        const float e = delta_e76(mean, pal[k]);
        if (e < best) {
          best = e;
          p.colour = BrickClass(k);
        }
      }
      p.colour_error = best;
      if (!(best <= float(params.cluster.max_delta_e))) p.colour = BrickClass::none;
    }
    pieces_.push_back(p);
    return pieces_;
  }

  /// rgb_to_lab (colour_cluster.hpp) as the colour path computes it: the sRGB linearisation from
  /// a 256-entry table, float XYZ, and CIELAB's f(t) (cube root above (6/29)³, linear below) by
  /// linear interpolation in a 4097-entry table over [0, 1.0625] instead of cbrtf (≈ 30 % of the
  /// colour path's time). f is C¹ (its linear part is tangent to the cube root at (6/29)³), so
  /// the interpolation error is ≤ h²/8 · max|f''| = 4.9e-6 for h = 1.0625/4096 (f'' peaks at
  /// the joint, 2/9 · t^(−5/3) = 5.9e2): ≤ 5.7e-4 in L*, ≤ 4.9e-3 in a*, ≤ 2.0e-3 in b*. Measured
  /// over the whole 8-bit cube against the double rgb_to_lab: ≤ 2.6e-3 ΔE*ab (L* 5.4e-4, a*
  /// 2.3e-3, b* 9.4e-4; the float cbrtf path was 8e-5) — four orders below the clustering's
  /// T = 25 (tests/bricks/test_colour_fast_lab.cpp).
  Lab lab_of(const std::uint8_t rgb[3]) const {
    const float r = linear_[rgb[0]], g = linear_[rgb[1]], b = linear_[rgb[2]];
    const float x = (0.4124564f * r + 0.3575761f * g + 0.1804375f * b) / 0.95047f;
    const float y = (0.2126729f * r + 0.7151522f * g + 0.0721750f * b);
    const float z = (0.0193339f * r + 0.1191920f * g + 0.9503041f * b) / 1.08883f;
    const float fx = lab_f(x), fy = lab_f(y), fz = lab_f(z);
    return Lab(116.f * fy - 16.f, 500.f * (fx - fy), 200.f * (fy - fz));
  }

 private:
  float lab_f(float t) const {
    constexpr float scale = float(kLabTableSize) / kLabTableMax;
    const float s = std::max(0.f, t * scale);
    // Above the table (t > 1.0625, not reached by 8-bit sRGB): the last interval extrapolated.
    const std::size_t i = std::min(std::size_t(s), kLabTableSize - 1);
    const float w = s - float(i);
    return lab_f_[i] + w * (lab_f_[i + 1] - lab_f_[i]);
  }

  LidarCameraProjector<Scalar> projector_;
  bool has_camera_ = false;
  ProjectedPoints<Scalar> projected_;
  std::vector<Lab> lab_;
  std::size_t coloured_ = 0;
  ColourClusterer<Scalar> clusterer_;
  std::vector<Piece> pieces_;
  std::array<float, 256> linear_{};
  std::array<float, kLabTableSize + 1> lab_f_{};
  PaletteLabCache palette_cache_;
};

}  // namespace lidarloc
