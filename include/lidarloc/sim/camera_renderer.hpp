#pragma once
/// @file
/// CameraRenderer — an RGB image of a Scene seen by a pinhole camera (camera/pinhole_camera.hpp,
/// no distortion), by casting one ray per pixel centre into the same primitives the LiDAR
/// simulator sees: the colour of the nearest hit is its albedo (sRGB, one per primitive id)
/// shaded by a sun (Lambert: ambient + diffuse · |n · sun|, the normal turned toward the camera,
/// no cast shadows), plus Gaussian noise per channel; rays that hit nothing within max_range_m
/// show the sky (a gradient from the horizon colour to the zenith colour by elevation).
///
/// Speed: per image, every bounded primitive (rectangle, box, cylinder, disc, triangle) gets a
/// bounding sphere, projected to a conservative pixel rectangle (the extremes of x/z over the
/// sphere's bounding box, or the whole image when the sphere reaches the camera plane) and
/// listed in the 16 × 16-pixel tiles it covers; a pixel tests the unbounded planes and its tile's
/// list only. Frames: the camera frame of pinhole_camera.hpp (x right, y down, z forward);
/// T_map_cam maps camera-frame points into the map (scene) frame.
///
/// Heap: the renderer owns its tile lists and the image its samples; a same-size image of a
/// scene of the same size allocates nothing after the first. Thread safety: one per thread.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/colour.hpp"
#include "lidarloc/core/image.hpp"
#include "lidarloc/camera/pinhole_camera.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/sim/scene.hpp"

namespace lidarloc::sim {

struct CameraRenderParams {
  Eigen::Vector3d sun_direction = Eigen::Vector3d(0.35, 0.25, 0.9);  ///< towards the sun, map frame (normalised here)
  double ambient = 0.6;        ///< shade of a surface facing away from the sun
  double diffuse = 0.4;        ///< added for a surface facing the sun
  double noise_sigma = 3.0;    ///< Gaussian noise per channel, 8-bit units (0: none)
  double max_range_m = 150.0;  ///< farther hits show the sky
  Rgb8 sky_horizon{205, 215, 230}, sky_zenith{95, 140, 205};

  const char* invalid_reason() const {
    if (!sun_direction.allFinite() || !(sun_direction.norm() > 0.0)) return "CameraRenderParams::sun_direction must be finite and non-zero";
    if (!(ambient >= 0.0) || !(diffuse >= 0.0) || !(ambient + diffuse <= 2.0)) return "CameraRenderParams: ambient, diffuse >= 0, sum <= 2";
    if (!(noise_sigma >= 0.0 && noise_sigma <= 100.0)) return "CameraRenderParams::noise_sigma must be in [0, 100]";
    if (!(max_range_m > 0.0)) return "CameraRenderParams::max_range_m must be > 0";
    return nullptr;
  }
  Status validate() const {
    if (const char* why = invalid_reason()) return {ErrorCode::invalid_argument, why};
    return {};
  }
};

struct CameraRenderStats {
  std::size_t pixels = 0, hits = 0;
  std::size_t intersection_tests = 0;  ///< culling diagnostic
};

class CameraRenderer {
 public:
  static constexpr std::uint32_t kTile = 16;
  static constexpr std::uint32_t kNoiseTable = 1u << 16;

  /// Renders `scene` (albedo[id]: the sRGB colour of primitive id; ids beyond it are grey) into
  /// `out` (camera.width × camera.height × 3, maxval 255). The noise is drawn from `rng` in pixel
  /// order: same inputs and seed → the same image.
  Status render(const Scene& scene, Span<const Rgb8> albedo, const PinholeCamera<double>& camera, const Rigid3d& T_map_cam,
                const CameraRenderParams& params, Rng& rng, Image& out, CameraRenderStats* stats = nullptr) {
    if (const char* why = params.invalid_reason()) return {ErrorCode::invalid_argument, why};
    if (Status s = camera.validate(); !s.ok()) return s;
    if (!camera.distortion.is_zero()) return {ErrorCode::unsupported, "CameraRenderer: the camera must have no distortion"};
    if (!T_map_cam.matrix().allFinite()) return {ErrorCode::invalid_argument, "CameraRenderer: T_map_cam is not finite"};
    const std::uint32_t w = camera.width, h = camera.height;
    out.resize(w, h, 3, 255);
    build_tiles(scene, camera, T_map_cam);
    CameraRenderStats st;
    const Eigen::Matrix3d R = T_map_cam.linear();
    const Eigen::Vector3d o = T_map_cam.translation();
    prepare(scene, o);
    const Eigen::Vector3d sun = params.sun_direction.normalized();
    const double sigma = params.noise_sigma;
    if (noise_.empty()) {
      // A fixed table of standard normals indexed by the caller's stream: three log/sqrt/cos per
      // pixel cost more than the ray casting (the table's own seed is a constant).
      Rng table_rng(0x6e6f697365ULL);
      noise_.resize(kNoiseTable);
      for (double& x : noise_) x = table_rng.normal();
    }
    if (ray_w_ != w || ray_h_ != h || ray_fx_ != camera.fx || ray_fy_ != camera.fy || ray_cx_ != camera.cx || ray_cy_ != camera.cy) {
      // Unit rays of the pixel centres, camera frame, kept while the intrinsics stay.
      rays_.resize(std::size_t(w) * h);
      for (std::uint32_t v = 0; v < h; ++v)
        for (std::uint32_t u = 0; u < w; ++u)
          rays_[std::size_t(v) * w + u] = Eigen::Vector3d((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0).normalized();
      ray_w_ = w;
      ray_h_ = h;
      ray_fx_ = camera.fx;
      ray_fy_ = camera.fy;
      ray_cx_ = camera.cx;
      ray_cy_ = camera.cy;
    }
    for (std::uint32_t v = 0; v < h; ++v) {
      for (std::uint32_t u = 0; u < w; ++u) {
        const Eigen::Vector3d d = R * rays_[std::size_t(v) * w + u];
        double best_t = params.max_range_m;
        PrimitiveId best = kNoHit;
        Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
        auto test = [&](PrimitiveId id) {
          ++st.intersection_tests;
          const ShapeHit hit = intersect_prepared(scene, id, o, d);
          if (hit.hit() && hit.t < best_t) {
            best_t = hit.t;
            best = id;
            normal = hit.normal;
          }
        };
        for (const PrimitiveId id : unbounded_) test(id);
        const std::size_t tile = std::size_t(v / kTile) * tiles_x_ + u / kTile;
        // Tile lists are sorted by a lower bound on the distance: stop once none can be nearer.
        for (std::uint32_t k = tile_first_[tile]; k < tile_first_[tile + 1] && tile_near_[k] < best_t; ++k) test(tile_ids_[k]);
        double rgb[3];
        if (best == kNoHit) {
          const double e = std::clamp(d.z(), 0.0, 1.0);
          const Rgb8 a = params.sky_horizon, b = params.sky_zenith;
          rgb[0] = a.r + e * (b.r - a.r);
          rgb[1] = a.g + e * (b.g - a.g);
          rgb[2] = a.b + e * (b.b - a.b);
        } else {
          ++st.hits;
          if (normal.dot(d) > 0.0) normal = -normal;  // the side the camera sees
          const double shade = params.ambient + params.diffuse * std::max(0.0, normal.dot(sun));
          const Rgb8 c = best < albedo.size() ? albedo[best] : Rgb8{128, 128, 128};
          rgb[0] = c.r * shade;
          rgb[1] = c.g * shade;
          rgb[2] = c.b * shade;
        }
        const std::size_t i = out.index(u, v);
        for (int c = 0; c < 3; ++c) {
          const double x = sigma > 0.0 ? rgb[c] + sigma * noise_[rng.next_u32() & (kNoiseTable - 1)] : rgb[c];
          out.samples[i + std::size_t(c)] = std::uint16_t(std::clamp(x, 0.0, 255.0) + 0.5);
        }
      }
    }
    st.pixels = std::size_t(w) * h;
    if (stats) *stats = st;
    return {};
  }

 private:
  /// Planes, rectangles, cylinders and boxes prepared once per image (primitives.hpp's prepared
  /// forms: unit axes, and the terms of the camera's single origin); the per-ray tests are
  /// primitives.hpp's, which its intersect() also runs, so every hit — and the image — is the
  /// same as with intersect() (docs/algorithms/bricks.md, "Camera renderer speed").
  void prepare(const Scene& scene, const Eigen::Vector3d& o) {
    box_ol_.resize(scene.boxes().size());
    for (std::size_t i = 0; i < scene.boxes().size(); ++i) box_ol_[i] = box_local_origin(scene.boxes()[i], o);
    planes_.resize(scene.planes().size());
    for (std::size_t i = 0; i < scene.planes().size(); ++i) planes_[i] = prepared(scene.planes()[i]);
    rect_prep_.resize(scene.rectangles().size());
    rect_co_.resize(scene.rectangles().size());
    for (std::size_t i = 0; i < scene.rectangles().size(); ++i) {
      rect_prep_[i] = prepared(scene.rectangles()[i]);
      rect_co_[i] = origin_term(rect_prep_[i], o);
    }
    cyl_prep_.resize(scene.cylinders().size());
    cyl_co_.resize(scene.cylinders().size());
    for (std::size_t i = 0; i < scene.cylinders().size(); ++i) {
      cyl_prep_[i] = prepared(scene.cylinders()[i]);
      cyl_co_[i] = origin_term(cyl_prep_[i], o);
    }
  }

  ShapeHit intersect_prepared(const Scene& s, PrimitiveId id, const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    const Scene::Entry& e = s.entry(id);
    switch (e.kind) {
      case PrimitiveKind::plane: return intersect(planes_[e.index], o, d);
      case PrimitiveKind::rectangle: return intersect(rect_prep_[e.index], rect_co_[e.index], o, d);
      case PrimitiveKind::cylinder: return intersect(cyl_prep_[e.index], cyl_co_[e.index], d);
      case PrimitiveKind::box: return intersect_local(s.boxes()[e.index], box_ol_[e.index], d);
      case PrimitiveKind::disc: return intersect(s.discs()[e.index], o, d);
      case PrimitiveKind::triangle: return intersect(s.triangles()[e.index], o, d);
    }
    return {};
  }

  /// Corners of a rectangle (4) or a box (8), map frame; 0 for other kinds.
  static int corners(const Scene& s, PrimitiveId id, Eigen::Vector3d out[8]) {
    const Scene::Entry& e = s.entry(id);
    if (e.kind == PrimitiveKind::rectangle) {
      const Rectangle& q = s.rectangles()[e.index];
      int n = 0;
      for (int i = -1; i <= 1; i += 2)
        for (int j = -1; j <= 1; j += 2) out[n++] = q.center + i * q.half_u_m * q.axis_u + j * q.half_v_m * q.axis_v;
      return n;
    }
    if (e.kind == PrimitiveKind::box) {
      const Box& q = s.boxes()[e.index];
      int n = 0;
      for (int i = -1; i <= 1; i += 2)
        for (int j = -1; j <= 1; j += 2)
          for (int k = -1; k <= 1; k += 2)
            out[n++] = q.center + q.rotation * Eigen::Vector3d(i * q.half_extents_m.x(), j * q.half_extents_m.y(), k * q.half_extents_m.z());
      return n;
    }
    return 0;
  }

  /// Bounding sphere (map frame); false for unbounded primitives (planes).
  static bool bounding_sphere(const Scene& s, PrimitiveId id, Eigen::Vector3d& c, double& r) {
    const Scene::Entry& e = s.entry(id);
    switch (e.kind) {
      case PrimitiveKind::plane: return false;
      case PrimitiveKind::rectangle: {
        const Rectangle& q = s.rectangles()[e.index];
        c = q.center;
        r = std::hypot(q.half_u_m, q.half_v_m);
        return true;
      }
      case PrimitiveKind::box: {
        const Box& q = s.boxes()[e.index];
        c = q.center;
        r = q.half_extents_m.norm();
        return true;
      }
      case PrimitiveKind::cylinder: {
        const Cylinder& q = s.cylinders()[e.index];
        c = q.base_center + 0.5 * q.height_m * q.axis.normalized();
        r = std::hypot(q.radius_m, 0.5 * q.height_m);
        return true;
      }
      case PrimitiveKind::disc: {
        const Disc& q = s.discs()[e.index];
        c = q.center;
        r = q.outer_radius_m;
        return true;
      }
      case PrimitiveKind::triangle: {
        const Triangle& q = s.triangles()[e.index];
        c = (q.a + q.b + q.c) / 3.0;
        r = std::max({(q.a - c).norm(), (q.b - c).norm(), (q.c - c).norm()});
        return true;
      }
    }
    return false;
  }

  /// Tile lists (counting sort of the primitives' tile rectangles).
  void build_tiles(const Scene& scene, const PinholeCamera<double>& cam, const Rigid3d& T_map_cam) {
    tiles_x_ = (cam.width + kTile - 1) / kTile;
    const std::uint32_t tiles_y = (cam.height + kTile - 1) / kTile;
    const Rigid3d T_cam_map = T_map_cam.inverse();
    unbounded_.clear();
    rects_.clear();
    for (PrimitiveId id = 0; id < scene.size(); ++id) {
      Eigen::Vector3d c;
      double r = 0;
      if (!bounding_sphere(scene, id, c, r)) {
        unbounded_.push_back(id);
        continue;
      }
      const Eigen::Vector3d p = T_cam_map * c;
      if (p.z() + r <= 0.0) continue;  // wholly behind the camera
      Rect q{id, 0, 0, tiles_x_ - 1, tiles_y - 1, std::max(0.0, p.norm() - r)};
      Eigen::Vector3d k[8];
      const int nk = corners(scene, id, k);
      bool corner_box = nk > 0;
      double u0 = 0, u1 = 0, v0 = 0, v1 = 0;
      if (corner_box) {
        // A convex polytope projects into the hull of its projected corners (all in front).
        u0 = v0 = std::numeric_limits<double>::infinity();
        u1 = v1 = -u0;
        for (int i = 0; i < nk && corner_box; ++i) {
          const Eigen::Vector3d pc = T_cam_map * k[i];
          if (!(pc.z() > 1e-3)) {
            corner_box = false;
            break;
          }
          const double uu = cam.fx * pc.x() / pc.z() + cam.cx, vv = cam.fy * pc.y() / pc.z() + cam.cy;
          u0 = std::min(u0, uu);
          u1 = std::max(u1, uu);
          v0 = std::min(v0, vv);
          v1 = std::max(v1, vv);
        }
      }
      if (!corner_box && p.z() - r > 1e-3) {
        // X/Z over the sphere's box [x ± r] × [z ± r] (z > 0) is extreme at its corners.
        const double zn = p.z() - r, zf = p.z() + r;
        const double x0 = std::min((p.x() - r) / zn, (p.x() - r) / zf), x1 = std::max((p.x() + r) / zn, (p.x() + r) / zf);
        const double y0 = std::min((p.y() - r) / zn, (p.y() - r) / zf), y1 = std::max((p.y() + r) / zn, (p.y() + r) / zf);
        u0 = cam.fx * x0 + cam.cx;
        u1 = cam.fx * x1 + cam.cx;
        v0 = cam.fy * y0 + cam.cy;
        v1 = cam.fy * y1 + cam.cy;
        corner_box = true;
      }
      if (corner_box) {
        if (u1 < -1.0 || v1 < -1.0 || u0 > double(cam.width) || v0 > double(cam.height)) continue;
        auto tile_of = [](double px, std::uint32_t n) {
          return std::uint32_t(std::clamp(std::floor((px) / double(kTile)), 0.0, double(n - 1)));
        };
        q.tx0 = tile_of(u0 - 1.0, tiles_x_);
        q.tx1 = tile_of(u1 + 1.0, tiles_x_);
        q.ty0 = tile_of(v0 - 1.0, tiles_y);
        q.ty1 = tile_of(v1 + 1.0, tiles_y);
      }
      rects_.push_back(q);
    }
    std::sort(rects_.begin(), rects_.end(), [](const Rect& a, const Rect& b) { return a.near < b.near; });
    const std::size_t tiles = std::size_t(tiles_x_) * tiles_y;
    tile_first_.assign(tiles + 1, 0);
    for (const Rect& q : rects_)
      for (std::uint32_t ty = q.ty0; ty <= q.ty1; ++ty)
        for (std::uint32_t tx = q.tx0; tx <= q.tx1; ++tx) ++tile_first_[std::size_t(ty) * tiles_x_ + tx + 1];
    for (std::size_t t = 0; t < tiles; ++t) tile_first_[t + 1] += tile_first_[t];
    tile_ids_.resize(tile_first_[tiles]);
    tile_near_.resize(tile_first_[tiles]);
    fill_.assign(tile_first_.begin(), tile_first_.end() - 1);
    for (const Rect& q : rects_)
      for (std::uint32_t ty = q.ty0; ty <= q.ty1; ++ty)
        for (std::uint32_t tx = q.tx0; tx <= q.tx1; ++tx) {
          const std::uint32_t slot = fill_[std::size_t(ty) * tiles_x_ + tx]++;
          tile_ids_[slot] = q.id;
          tile_near_[slot] = q.near;
        }
  }

  struct Rect {
    PrimitiveId id;
    std::uint32_t tx0, ty0, tx1, ty1;
    double near;  ///< lower bound on the distance from the camera (sphere)
  };
  std::uint32_t tiles_x_ = 0;
  std::vector<PrimitiveId> unbounded_, tile_ids_;
  std::vector<Rect> rects_;
  std::vector<std::uint32_t> tile_first_, fill_;
  std::vector<double> tile_near_, noise_;
  std::vector<Eigen::Vector3d> rays_;
  std::vector<PreparedPlane> planes_;
  std::vector<PreparedRectangle> rect_prep_;
  std::vector<double> rect_co_;  ///< origin_term() of each rectangle for the camera centre
  std::vector<PreparedCylinder> cyl_prep_;
  std::vector<CylinderOrigin> cyl_co_;
  std::vector<Eigen::Vector3d> box_ol_;  ///< the camera centre in each box's frame
  std::uint32_t ray_w_ = 0, ray_h_ = 0;
  double ray_fx_ = 0, ray_fy_ = 0, ray_cx_ = 0, ray_cy_ = 0;
};

}  // namespace lidarloc::sim
