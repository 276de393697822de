#pragma once
/// @file
/// 2D circle fits:
///  - fit_circle_kasa: algebraic (Kåsa 1976) — linear least squares on x² + y² + Dx + Ey + F = 0;
///    closed form, no iteration; biased toward small radii on short, noisy arcs.
///  - fit_circle_geometric: geometric (orthogonal distance) fit, min Σ(‖p − c‖ − r)², by
///    Levenberg–Marquardt seeded with Kåsa.
///  - fit_circle_fixed_radius: centre only, radius known (Flange Interface §3.5.4: the flange
///    radius is a prior, eq. (24)), min Σ(‖p − c‖ − R)², Gauss–Newton with Levenberg damping,
///    seeded with the Kåsa centre (or the caller's guess).
/// RANSAC for circles with outliers: circle_ransac.hpp.
///
/// All take an array of 2D points (metres, any planar frame, e.g. PlaneFrame coordinates) and an
/// optional index subset; non-finite points are skipped. Computation runs about the centroid,
/// so coordinates far from the origin do not hurt float. Heap: none. Thread safety: pure.
/// Reference (Flange Interface): "Robust Localization of Flange Interface for LNG Tanker Loading
///   and Unloading Under Variable Illumination: a Fusion Approach of Monocular Vision and LiDAR".

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/geometry/detail/small_lm.hpp"
#include "lidarloc/geometry/fit_status.hpp"

namespace lidarloc {

template <typename Scalar>
struct Circle2 {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  Vec2 center = Vec2::Zero();
  Scalar radius = 0;

  /// ‖p − c‖ − r: negative inside.
  Scalar signed_distance(const Vec2& p) const { return (p - center).norm() - radius; }
  Scalar distance(const Vec2& p) const { return std::abs(signed_distance(p)); }
};

struct CircleFitParams {
  std::uint32_t max_iterations = 100;  ///< LM / Gauss–Newton iterations (≥ 1)
  /// Relative step / cost-decrease tolerance; 0 = √ε of the Scalar (≈1.5e-8 double, 3.5e-4 float).
  double tolerance = 0.0;

  const char* invalid_reason() const {
    if (max_iterations < 1) return "CircleFitParams.max_iterations must be >= 1";
    if (!(tolerance >= 0.0) || !std::isfinite(tolerance)) return "CircleFitParams.tolerance must be >= 0";
    return nullptr;
  }
};

template <typename Scalar>
struct CircleFitResult {
  FitStatus status = FitStatus::empty_input;
  const char* reason = "no points";
  Circle2<Scalar> circle;
  Scalar rms = 0;                ///< RMS of ‖p − c‖ − r over the points used, metres
  std::size_t n_used = 0;        ///< finite points
  std::uint32_t iterations = 0;  ///< 0 for Kåsa

  bool ok() const { return status == FitStatus::ok; }
};

namespace detail {

/// Finite points of (points, subset) relative to their centroid.
template <typename Scalar>
struct CirclePoints {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  const Vec2* pts;
  const std::uint32_t* idx;  // nullptr = all
  std::size_t n;
  std::size_t size_limit;
  Vec2 centroid = Vec2::Zero();
  std::size_t used = 0;
  Scalar spread = 0;  ///< RMS distance from the centroid: the length unit of the stopping rule

  CirclePoints(const Vec2* p, std::size_t np, const std::uint32_t* ix, std::size_t ni)
      : pts(p), idx(ix), n(ix ? ni : np), size_limit(np) {
    // Centroid about the first finite point (precision far from the origin).
    Vec2 ref = Vec2::Zero(), sum = Vec2::Zero();
    for_each([&](const Vec2& q) {
      if (used == 0) ref = q;
      sum += q - ref;
      ++used;
    }, false);
    centroid = used ? Vec2(ref + sum / Scalar(used)) : Vec2::Zero();
    Scalar ss = 0;
    for_each([&](const Vec2& q) { ss += q.squaredNorm(); });
    spread = used ? std::sqrt(ss / Scalar(used)) : Scalar(0);
  }
  /// fn(q) for each finite point, q relative to the centroid when `centred`.
  template <typename Fn>
  void for_each(Fn&& fn, bool centred = true) const {
    for (std::size_t k = 0; k < n; ++k) {
      std::size_t i = k;
      if (idx) {
        i = idx[k];
        LIDARLOC_ASSERT(i < size_limit, "point index out of range");
      }
      const Vec2& q = pts[i];
      if (!q.allFinite()) continue;
      if (centred) fn(Vec2(q - centroid));
      else fn(q);
    }
  }
};

template <typename Scalar>
Scalar circle_tolerance(double tol) {
  return tol > 0.0 ? Scalar(tol) : std::sqrt(std::numeric_limits<Scalar>::epsilon());
}

/// Kåsa in centred coordinates u (Σu = 0): F = −Σ‖u‖²/n and a 2×2 system for D, E.
template <typename Scalar>
bool kasa_centred(const CirclePoints<Scalar>& cp, Eigen::Matrix<Scalar, 2, 1>& c, Scalar& r) {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  Scalar suu = 0, suv = 0, svv = 0, suz = 0, svz = 0, sz = 0;
  cp.for_each([&](const Vec2& q) {
    const Scalar z = q.squaredNorm();
    suu += q.x() * q.x(); suv += q.x() * q.y(); svv += q.y() * q.y();
    suz += q.x() * z; svz += q.y() * z; sz += z;
  });
  const Scalar det = suu * svv - suv * suv;
  const Scalar tr = suu + svv;
  // Collinear points: the 2×2 scatter is singular (relative to its size).
  if (!(tr > Scalar(0)) || !(det > Scalar(64) * std::numeric_limits<Scalar>::epsilon() * tr * tr)) return false;
  const Scalar d = -(svv * suz - suv * svz) / det;
  const Scalar e = -(suu * svz - suv * suz) / det;
  c = Vec2(-d / 2, -e / 2);
  r = std::sqrt(c.squaredNorm() + sz / Scalar(cp.used));  // r² = (D² + E²)/4 − F
  return std::isfinite(r);
}

template <typename Scalar>
Scalar circle_rms(const CirclePoints<Scalar>& cp, const Eigen::Matrix<Scalar, 2, 1>& c, Scalar r) {
  Scalar sse = 0;
  cp.for_each([&](const Eigen::Matrix<Scalar, 2, 1>& q) {
    const Scalar e = (q - c).norm() - r;
    sse += e * e;
  });
  return cp.used ? std::sqrt(sse / Scalar(cp.used)) : Scalar(0);
}

template <typename Scalar>
CircleFitResult<Scalar> kasa_impl(const CirclePoints<Scalar>& cp) {
  CircleFitResult<Scalar> res;
  res.n_used = cp.used;
  if (cp.used == 0) {
    res.reason = cp.n > 0 ? "every point is non-finite" : "no points";
    return res;
  }
  if (cp.used < 3) {
    res.status = FitStatus::too_few_points;
    res.reason = "a circle needs three points";
    return res;
  }
  Eigen::Matrix<Scalar, 2, 1> c;
  Scalar r;
  if (!kasa_centred(cp, c, r)) {
    res.status = FitStatus::degenerate;
    res.reason = "the points are collinear or coincident";
    return res;
  }
  res.circle.center = c + cp.centroid;
  res.circle.radius = r;
  res.rms = circle_rms(cp, c, r);
  res.status = FitStatus::ok;
  res.reason = "";
  return res;
}

template <typename Scalar>
CircleFitResult<Scalar> geometric_impl(const CirclePoints<Scalar>& cp, const CircleFitParams& params) {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
  if (const char* bad = params.invalid_reason()) {
    CircleFitResult<Scalar> res;
    res.status = FitStatus::invalid_params;
    res.reason = bad;
    return res;
  }
  CircleFitResult<Scalar> res = kasa_impl(cp);
  if (!res.ok()) return res;
  const Vec3 x0(res.circle.center.x() - cp.centroid.x(), res.circle.center.y() - cp.centroid.y(), res.circle.radius);
  // Residual e_i = ‖u_i − c‖ − r; ∂e/∂c = −(u_i − c)/‖u_i − c‖, ∂e/∂r = −1.
  const auto out = small_lm<Scalar, 3>(x0, params.max_iterations, circle_tolerance<Scalar>(params.tolerance), cp.spread,
                                       [&](const Vec3& x, Mat3& jtj, Vec3& jtr) {
    const Vec2 c(x.x(), x.y());
    Scalar cost = 0;
    cp.for_each([&](const Vec2& q) {
      const Vec2 d = q - c;
      const Scalar dist = d.norm();
      const Scalar e = dist - x.z();
      Vec3 j(Scalar(0), Scalar(0), Scalar(-1));
      if (dist > Scalar(0)) j.template head<2>() = -d / dist;
      jtj.noalias() += j * j.transpose();
      jtr += j * e;
      cost += e * e;
    });
    return Scalar(0.5) * cost;
  });
  res.iterations = out.iterations;
  if (!(out.x.z() > Scalar(0)) || !out.x.allFinite()) {
    res.status = FitStatus::degenerate;
    res.reason = "the geometric fit diverged (points nearly collinear?)";
    return res;
  }
  res.circle.center = Vec2(out.x.x(), out.x.y()) + cp.centroid;
  res.circle.radius = out.x.z();
  res.rms = std::sqrt(Scalar(2) * out.cost / Scalar(cp.used));
  res.status = out.converged ? FitStatus::ok : FitStatus::not_converged;
  res.reason = out.converged ? "" : "iteration limit reached";
  return res;
}

template <typename Scalar>
CircleFitResult<Scalar> fixed_radius_impl(const CirclePoints<Scalar>& cp, Scalar radius, const CircleFitParams& params,
                                          const Eigen::Matrix<Scalar, 2, 1>* initial_center) {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Mat2 = Eigen::Matrix<Scalar, 2, 2>;
  CircleFitResult<Scalar> res;
  res.n_used = cp.used;
  if (const char* bad = params.invalid_reason()) {
    res.status = FitStatus::invalid_params;
    res.reason = bad;
    return res;
  }
  if (!(radius > Scalar(0)) || !std::isfinite(radius)) {
    res.status = FitStatus::invalid_params;
    res.reason = "the known radius must be > 0 and finite";
    return res;
  }
  if (cp.used == 0) {
    res.reason = cp.n > 0 ? "every point is non-finite" : "no points";
    return res;
  }
  const std::size_t needed = initial_center ? 2 : 3;
  if (cp.used < needed) {
    res.status = FitStatus::too_few_points;
    res.reason = initial_center ? "a known-radius circle needs two points" :
                                  "a known-radius circle needs three points without an initial centre";
    return res;
  }
  Vec2 c0;
  if (initial_center) {
    if (!initial_center->allFinite()) {
      res.status = FitStatus::invalid_params;
      res.reason = "the initial centre is not finite";
      return res;
    }
    c0 = *initial_center - cp.centroid;
  } else {
    Scalar rk;
    if (!kasa_centred(cp, c0, rk)) {
      res.status = FitStatus::degenerate;
      res.reason = "the points are collinear: no side of the arc to put the centre on";
      return res;
    }
  }
  // Residual e_i = ‖u_i − c‖ − R; ∂e/∂c = −(u_i − c)/‖u_i − c‖.
  const auto out = small_lm<Scalar, 2>(c0, params.max_iterations, circle_tolerance<Scalar>(params.tolerance), std::max(cp.spread, radius),
                                       [&](const Vec2& c, Mat2& jtj, Vec2& jtr) {
    Scalar cost = 0;
    cp.for_each([&](const Vec2& q) {
      const Vec2 d = q - c;
      const Scalar dist = d.norm();
      const Scalar e = dist - radius;
      if (dist > Scalar(0)) {
        const Vec2 j = -d / dist;
        jtj.noalias() += j * j.transpose();
        jtr += j * e;
      }
      cost += e * e;
    });
    return Scalar(0.5) * cost;
  });
  res.iterations = out.iterations;
  res.circle.center = out.x + cp.centroid;
  res.circle.radius = radius;
  res.rms = std::sqrt(Scalar(2) * out.cost / Scalar(cp.used));
  if (!out.valid || !out.x.allFinite()) {
    res.status = FitStatus::degenerate;
    res.reason = "the normal equations are singular";
    return res;
  }
  res.status = out.converged ? FitStatus::ok : FitStatus::not_converged;
  res.reason = out.converged ? "" : "iteration limit reached";
  return res;
}

}  // namespace detail

/// Algebraic (Kåsa) circle fit. Status: empty_input, too_few_points (< 3), degenerate (collinear /
/// coincident), ok.
template <typename Scalar>
CircleFitResult<Scalar> fit_circle_kasa(Span<const Eigen::Matrix<Scalar, 2, 1>> points) {
  return detail::kasa_impl(detail::CirclePoints<Scalar>(points.data(), points.size(), nullptr, 0));
}
template <typename Scalar>
CircleFitResult<Scalar> fit_circle_kasa(Span<const Eigen::Matrix<Scalar, 2, 1>> points, IndexSpan subset) {
  return detail::kasa_impl(detail::CirclePoints<Scalar>(points.data(), points.size(), subset.data(), subset.size()));
}

/// Geometric circle fit (LM on the orthogonal distance, seeded by Kåsa). Adds not_converged.
template <typename Scalar>
CircleFitResult<Scalar> fit_circle_geometric(Span<const Eigen::Matrix<Scalar, 2, 1>> points,
                                             const CircleFitParams& params = {}) {
  return detail::geometric_impl(detail::CirclePoints<Scalar>(points.data(), points.size(), nullptr, 0), params);
}
template <typename Scalar>
CircleFitResult<Scalar> fit_circle_geometric(Span<const Eigen::Matrix<Scalar, 2, 1>> points, IndexSpan subset,
                                             const CircleFitParams& params = {}) {
  return detail::geometric_impl(
      detail::CirclePoints<Scalar>(points.data(), points.size(), subset.data(), subset.size()), params);
}

/// Known-radius circle fit: centre only. Seeded by the Kåsa centre, or by `initial_center` (then
/// two points suffice). Note a known radius admits two mirror solutions for a short, flat arc; the
/// seed picks the side. Status adds invalid_params for radius ≤ 0.
template <typename Scalar>
CircleFitResult<Scalar> fit_circle_fixed_radius(Span<const Eigen::Matrix<Scalar, 2, 1>> points, Scalar radius,
                                                const CircleFitParams& params = {},
                                                const Eigen::Matrix<Scalar, 2, 1>* initial_center = nullptr) {
  return detail::fixed_radius_impl(detail::CirclePoints<Scalar>(points.data(), points.size(), nullptr, 0), radius,
                                   params, initial_center);
}
template <typename Scalar>
CircleFitResult<Scalar> fit_circle_fixed_radius(Span<const Eigen::Matrix<Scalar, 2, 1>> points, IndexSpan subset,
                                                Scalar radius, const CircleFitParams& params = {},
                                                const Eigen::Matrix<Scalar, 2, 1>* initial_center = nullptr) {
  return detail::fixed_radius_impl(
      detail::CirclePoints<Scalar>(points.data(), points.size(), subset.data(), subset.size()), radius, params,
      initial_center);
}

/// The circle through three points; false when they are (nearly) collinear.
template <typename Scalar>
bool circle_through_points(const Eigen::Matrix<Scalar, 2, 1>& a, const Eigen::Matrix<Scalar, 2, 1>& b,
                           const Eigen::Matrix<Scalar, 2, 1>& c, Circle2<Scalar>& out) {
  const Eigen::Matrix<Scalar, 2, 1> ab = b - a, ac = c - a;
  const Scalar cross = ab.x() * ac.y() - ab.y() * ac.x();
  const Scalar l_ab = ab.squaredNorm(), l_ac = ac.squaredNorm();
  // |sin| of the angle at a below ~1e-6 (double) / 1e-3 (float): no usable circle.
  const Scalar min_sine = std::sqrt(std::numeric_limits<Scalar>::epsilon()) * Scalar(0.1);
  if (!(cross * cross > min_sine * min_sine * l_ab * l_ac)) return false;
  // Circumcentre relative to a: solves 2 [ab; ac] o = [|ab|²; |ac|²].
  const Scalar inv = Scalar(0.5) / cross;
  const Eigen::Matrix<Scalar, 2, 1> o((ac.y() * l_ab - ab.y() * l_ac) * inv, (ab.x() * l_ac - ac.x() * l_ab) * inv);
  out.center = a + o;
  out.radius = o.norm();
  return std::isfinite(out.radius);
}

/// The (up to two) circles of radius r through a and b; returns how many (0 when ‖a − b‖ > 2r or
/// a = b, 1 when ‖a − b‖ = 2r).
template <typename Scalar>
std::size_t circles_through_two_points(const Eigen::Matrix<Scalar, 2, 1>& a, const Eigen::Matrix<Scalar, 2, 1>& b,
                                       Scalar r, Circle2<Scalar>* out) {
  const Eigen::Matrix<Scalar, 2, 1> d = b - a;
  const Scalar l2 = d.squaredNorm();
  if (!(l2 > Scalar(0))) return 0;
  const Scalar h2 = r * r - l2 / Scalar(4);
  if (h2 < Scalar(0)) return 0;
  const Eigen::Matrix<Scalar, 2, 1> mid = Scalar(0.5) * (a + b);
  const Eigen::Matrix<Scalar, 2, 1> perp = Eigen::Matrix<Scalar, 2, 1>(-d.y(), d.x()) / std::sqrt(l2);
  const Scalar h = std::sqrt(h2);
  out[0].center = mid + h * perp;
  out[0].radius = r;
  if (h == Scalar(0)) return 1;
  out[1].center = mid - h * perp;
  out[1].radius = r;
  return 2;
}

}  // namespace lidarloc
