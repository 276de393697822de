#pragma once
/// @file
/// Scene primitives of the synthetic LiDAR (sim module): surfaces with a reflectivity, and the
/// shapes a ray can hit — infinite planes, oriented rectangles, oriented boxes, finite cylinders
/// (optionally with a reflective band), discs / annuli, triangles — with closed-form ray
/// intersections for a ray of any origin.
///
/// Frames: a shape is given in the frame of the Scene that holds it ("world", REP-103, metres).
/// Every surface is two-sided. Axes and normals need not be unit length (they are normalised where
/// used) but must be finite and non-zero; Scene::validate() says which primitive breaks a rule.
/// Plain value types, no heap, no exceptions.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace lidarloc::sim {

/// How a surface returns light. `automatic` follows the VLP-16 calibrated-reflectivity scale:
/// a reflectivity of 0–100 is diffuse, 101–255 retro-reflective.
enum class Reflection : std::uint8_t {
  automatic,  ///< diffuse when reflectivity ≤ 100, retro-reflective above
  diffuse,    ///< diffuse whatever the value: above 100 it models a surface brighter than the
              ///< diffuse full scale, which a VLP-16 reports saturated at exactly 100
  retro,      ///< retro-reflective: reported in 101–255
};

inline const char* to_string(Reflection r) {
  switch (r) {
    case Reflection::automatic: return "automatic";
    case Reflection::diffuse: return "diffuse";
    case Reflection::retro: return "retro";
  }
  return "unknown";
}

/// Optical property of a primitive. `reflectivity` is on the VLP-16 calibrated scale (0–255):
/// matte black ≈ 2–10, concrete/wood ≈ 10–40, white paint ≈ 70–100, retro-reflective tape 200–255.
struct Surface {
  float reflectivity = 50.f;
  Reflection reflection = Reflection::automatic;

  bool is_retro() const {
    return reflection == Reflection::retro ||
           (reflection == Reflection::automatic && reflectivity > 100.f);
  }
  static Surface diffuse(float r) { return {r, Reflection::diffuse}; }
  static Surface retro(float r) { return {r, Reflection::retro}; }
};

/// Infinite plane {p : normal·p = offset_m} (with a unit normal, offset_m is the signed distance
/// of the plane from the origin along the normal).
struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset_m = 0.0;

  /// The horizontal plane z = z_m (ground, ceiling).
  static Plane horizontal(double z_m) { return {Eigen::Vector3d::UnitZ(), z_m}; }
};

/// Oriented rectangle: centre ± half_u_m·axis_u ± half_v_m·axis_v; axis_u ⟂ axis_v; normal
/// axis_u × axis_v (it is two-sided, the normal only names its orientation).
struct Rectangle {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_u = Eigen::Vector3d::UnitY();
  Eigen::Vector3d axis_v = Eigen::Vector3d::UnitZ();
  double half_u_m = 0.5;
  double half_v_m = 0.5;

  /// A vertical rectangle whose face normal points along heading `facing_yaw_rad` (REP-103 yaw):
  /// normal (cos ψ, sin ψ, 0), axis_u = z × normal (horizontal), axis_v = z.
  static Rectangle vertical(const Eigen::Vector3d& center, double facing_yaw_rad, double width_m,
                            double height_m) {
    const Eigen::Vector3d n(std::cos(facing_yaw_rad), std::sin(facing_yaw_rad), 0.0);
    return {center, Eigen::Vector3d::UnitZ().cross(n), Eigen::Vector3d::UnitZ(), 0.5 * width_m,
            0.5 * height_m};
  }
  Eigen::Vector3d normal() const { return axis_u.cross(axis_v).normalized(); }
};

/// Oriented box: centre + rotation (columns = the box axes in the parent frame, orthonormal) and
/// half extents along those axes. A ray starting inside the box hits its inner surface, so a box
/// can also serve as a closed room.
struct Box {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Constant(0.5);

  static Box axis_aligned(const Eigen::Vector3d& min_corner, const Eigen::Vector3d& max_corner) {
    return {0.5 * (min_corner + max_corner), Eigen::Matrix3d::Identity(),
            0.5 * (max_corner - min_corner).cwiseAbs()};
  }
  /// A box turned by `yaw_rad` about the vertical; size_m = full edge lengths along its own axes.
  static Box oriented(const Eigen::Vector3d& center, const Eigen::Vector3d& size_m, double yaw_rad) {
    return {center, Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
            0.5 * size_m.cwiseAbs()};
  }
};

/// Finite cylinder from base_center along `axis` for height_m, radius radius_m; closed by two
/// caps when `capped`. Optionally a band of its lateral surface, axial coordinates
/// [band_from_m, band_to_m] from the base, has its own surface (a reflective vest on a person,
/// reflective tape round a pole).
struct Cylinder {
  Eigen::Vector3d base_center = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double radius_m = 0.25;
  double height_m = 1.0;
  bool capped = true;
  bool has_band = false;
  double band_from_m = 0.0;
  double band_to_m = 0.0;
  Surface band_surface{230.f};

  /// A vertical cylinder standing at (x, y) on z = base_z_m.
  static Cylinder vertical(double x_m, double y_m, double base_z_m, double radius_m, double height_m) {
    Cylinder c;
    c.base_center = {x_m, y_m, base_z_m};
    c.radius_m = radius_m;
    c.height_m = height_m;
    return c;
  }
};

/// Planar disc of outer_radius_m round `center` with normal `normal`, with a central hole of
/// inner_radius_m (0 = full disc; > 0 = annulus, e.g. a flange face).
struct Disc {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();
  double outer_radius_m = 0.5;
  double inner_radius_m = 0.0;
};

/// Triangle a, b, c (two-sided).
struct Triangle {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::UnitX();
  Eigen::Vector3d c = Eigen::Vector3d::UnitY();
};

// ------------------------------------------------------------------------------------------------
// Closed-form ray intersections, any ray origin. The ray is o + t·d with d of unit length; hits
// count for t > t_min. These are the reference forms (Scene's cast_ray uses them). For many rays,
// the prepared forms below hold a shape's ray-independent terms (unit axes and normals) and, for
// rays from one origin, the terms of the origin alone: CameraRenderer prepares them once per
// image. intersect(shape, o, d) is the prepared test on the freshly prepared shape — one
// implementation, the same operations on the same operands, so both give the same bits. The
// LiDAR simulator re-expresses the shapes in its sensor frame instead (origin 0, a distance
// bound, the part hit: sim/detail/prepared_primitive.hpp) and is tested against these.

/// A ray–shape hit: distance along the ray (infinity when none), unit surface normal at the hit
/// (either orientation) and whether the hit lies on a cylinder's band.
struct ShapeHit {
  double t = std::numeric_limits<double>::infinity();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  bool on_band = false;
  bool hit() const { return t < std::numeric_limits<double>::infinity(); }
};

constexpr double kRayMinT = 1e-9;  ///< m; hits at or before this distance are ignored

/// A plane with a unit normal: {p : n·p = offset}.
struct PreparedPlane {
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  double offset = 0.0;  ///< offset_m / |normal|
};
inline PreparedPlane prepared(const Plane& s) {
  const double len = s.normal.norm();
  return {s.normal / len, s.offset_m / len};
}
inline ShapeHit intersect(const PreparedPlane& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  ShapeHit h;
  const double denom = p.n.dot(d);
  if (std::abs(denom) < 1e-15) return h;
  const double t = (p.offset - p.n.dot(o)) / denom;
  if (t > kRayMinT) {
    h.t = t;
    h.normal = p.n;
  }
  return h;
}
inline ShapeHit intersect(const Plane& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  return intersect(prepared(s), o, d);
}

/// A rectangle with unit axes u, v and unit normal n = u × v.
struct PreparedRectangle {
  Eigen::Vector3d center = Eigen::Vector3d::Zero(), u = Eigen::Vector3d::UnitY(), v = Eigen::Vector3d::UnitZ(),
                  n = Eigen::Vector3d::UnitX();
  double half_u = 0.5, half_v = 0.5;
};
inline PreparedRectangle prepared(const Rectangle& s) {
  PreparedRectangle r;
  r.center = s.center;
  r.u = s.axis_u.normalized();
  r.v = s.axis_v.normalized();
  r.n = r.u.cross(r.v).normalized();
  r.half_u = s.half_u_m;
  r.half_v = s.half_v_m;
  return r;
}
/// The origin's term of a rectangle test: n·(centre − o).
inline double origin_term(const PreparedRectangle& r, const Eigen::Vector3d& o) { return r.n.dot(r.center - o); }
inline ShapeHit intersect(const PreparedRectangle& r, double n_dot_co, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  ShapeHit h;
  const double denom = r.n.dot(d);
  if (std::abs(denom) < 1e-15) return h;
  const double t = n_dot_co / denom;
  if (!(t > kRayMinT)) return h;
  const Eigen::Vector3d q = o + t * d - r.center;
  if (std::abs(q.dot(r.u)) > r.half_u || std::abs(q.dot(r.v)) > r.half_v) return h;
  h.t = t;
  h.normal = r.n;
  return h;
}
inline ShapeHit intersect(const Rectangle& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const PreparedRectangle r = prepared(s);
  return intersect(r, origin_term(r, o), o, d);
}

/// The origin of a ray in a box's frame: Rᵀ(o − centre).
inline Eigen::Vector3d box_local_origin(const Box& s, const Eigen::Vector3d& o) {
  return s.rotation.transpose() * (o - s.center);
}
/// The box test with the ray origin ol in the box's frame (box_local_origin); d in the parent frame.
/// Forced inline (with the prepared cylinder test): GCC -O2 kept both out of line in intersect(Box)
/// and intersect(Cylinder), ×1.05 on Scene's brute-force cast_ray (BM_Sim_Vlp16_Room_BruteForce,
/// paired); with both inline it is unchanged. Forcing every prepared test inline was ×1.35.
#if defined(__GNUC__) || defined(__clang__)
__attribute__((always_inline))
#endif
inline ShapeHit intersect_local(const Box& s, const Eigen::Vector3d& ol, const Eigen::Vector3d& d) {
  ShapeHit h;
  // Slab method in the box frame.
  const Eigen::Vector3d dl = s.rotation.transpose() * d;
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  int axis_near = -1, axis_far = -1;
  for (int i = 0; i < 3; ++i) {
    const double e = s.half_extents_m[i];
    if (std::abs(dl[i]) < 1e-15) {
      if (std::abs(ol[i]) > e) return h;
      continue;
    }
    double t1 = (-e - ol[i]) / dl[i], t2 = (e - ol[i]) / dl[i];
    if (t1 > t2) std::swap(t1, t2);
    if (t1 > t_near) { t_near = t1; axis_near = i; }
    if (t2 < t_far) { t_far = t2; axis_far = i; }
  }
  if (t_near > t_far) return h;
  // Entering hit in front of the origin, else (origin inside) the exit hit: the inner surface.
  const bool use_near = t_near > kRayMinT;
  const double t = use_near ? t_near : t_far;
  const int axis = use_near ? axis_near : axis_far;
  if (!(t > kRayMinT) || axis < 0) return h;
  h.t = t;
  h.normal = s.rotation.col(axis);
  return h;
}
inline ShapeHit intersect(const Box& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  return intersect_local(s, box_local_origin(s, o), d);
}

/// A cylinder with a unit axis a.
struct PreparedCylinder {
  Eigen::Vector3d a = Eigen::Vector3d::UnitZ(), base = Eigen::Vector3d::Zero();
  double r2 = 0.0, radius = 0.25, height = 1.0, band_from = 0.0, band_to = 0.0;
  bool capped = true, has_band = false;
};
inline PreparedCylinder prepared(const Cylinder& s) {
  PreparedCylinder c;
  c.a = s.axis.normalized();
  c.base = s.base_center;
  c.r2 = s.radius_m * s.radius_m;
  c.radius = s.radius_m;
  c.height = s.height_m;
  c.capped = s.capped;
  c.has_band = s.has_band;
  c.band_from = s.band_from_m;
  c.band_to = s.band_to_m;
  return c;
}
/// The origin's terms of a cylinder test: w = o − base, wa = w·a, w⊥ = w − wa·a, |w⊥|² − r².
struct CylinderOrigin {
  Eigen::Vector3d w_perp = Eigen::Vector3d::Zero();
  double wa = 0.0, qc = 0.0;
};
inline CylinderOrigin origin_term(const PreparedCylinder& c, const Eigen::Vector3d& o) {
  CylinderOrigin k;
  const Eigen::Vector3d w = o - c.base;
  k.wa = w.dot(c.a);
  k.w_perp = w - k.wa * c.a;
  k.qc = k.w_perp.squaredNorm() - c.r2;
  return k;
}
/// Forced inline like intersect_local: GCC -O2 kept it out of line in intersect(Cylinder).
#if defined(__GNUC__) || defined(__clang__)
__attribute__((always_inline))
#endif
inline ShapeHit intersect(const PreparedCylinder& c, const CylinderOrigin& k, const Eigen::Vector3d& d) {
  ShapeHit h;
  const double da = d.dot(c.a);
  const Eigen::Vector3d d_perp = d - da * c.a;
  // Lateral surface: |w⊥ + t·d⊥|² = r².
  const double qa = d_perp.squaredNorm(), qb = k.w_perp.dot(d_perp), qc = k.qc;
  auto consider = [&](double t, const Eigen::Vector3d& normal, bool band) {
    if (t > kRayMinT && t < h.t) {
      h.t = t;
      h.normal = normal;
      h.on_band = band;
    }
  };
  if (qa > 1e-15) {
    const double disc = qb * qb - qa * qc;
    if (disc >= 0.0) {
      const double root = std::sqrt(disc);
      for (const double t : {(-qb - root) / qa, (-qb + root) / qa}) {
        const double z = k.wa + t * da;
        if (z < 0.0 || z > c.height) continue;
        const Eigen::Vector3d radial = k.w_perp + t * d_perp;
        const bool band = c.has_band && z >= c.band_from && z <= c.band_to;
        consider(t, radial / c.radius, band);
      }
    }
  }
  if (c.capped && std::abs(da) > 1e-15) {
    for (const double z_cap : {0.0, c.height}) {
      const double t = (z_cap - k.wa) / da;
      if ((k.w_perp + t * d_perp).squaredNorm() <= c.r2) consider(t, c.a, false);
    }
  }
  return h;
}
inline ShapeHit intersect(const Cylinder& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const PreparedCylinder c = prepared(s);
  return intersect(c, origin_term(c, o), d);
}

inline ShapeHit intersect(const Disc& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  ShapeHit h;
  const Eigen::Vector3d n = s.normal.normalized();
  const double denom = n.dot(d);
  if (std::abs(denom) < 1e-15) return h;
  const double t = n.dot(s.center - o) / denom;
  if (!(t > kRayMinT)) return h;
  const double rho2 = (o + t * d - s.center).squaredNorm();
  if (rho2 > s.outer_radius_m * s.outer_radius_m || rho2 < s.inner_radius_m * s.inner_radius_m) return h;
  h.t = t;
  h.normal = n;
  return h;
}

inline ShapeHit intersect(const Triangle& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  ShapeHit h;
  // Möller–Trumbore.
  const Eigen::Vector3d e1 = s.b - s.a, e2 = s.c - s.a;
  const Eigen::Vector3d p = d.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-18) return h;
  const double inv = 1.0 / det;
  const Eigen::Vector3d tv = o - s.a;
  const double u = tv.dot(p) * inv;
  if (u < 0.0 || u > 1.0) return h;
  const Eigen::Vector3d q = tv.cross(e1);
  const double v = d.dot(q) * inv;
  if (v < 0.0 || u + v > 1.0) return h;
  const double t = e2.dot(q) * inv;
  if (!(t > kRayMinT)) return h;
  h.t = t;
  h.normal = e1.cross(e2).normalized();
  return h;
}

}  // namespace lidarloc::sim
