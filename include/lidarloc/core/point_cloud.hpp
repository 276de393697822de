#pragma once
/// @file
/// PointCloud — lidarloc's owning point container, structure of arrays (one std::vector per
/// field), used for library outputs (filtered clouds, voxel centroids, simulated frames, parsed
/// files). `view()` gives the PointView every algorithm takes.
///
/// `Intensity` is the intensity column's element type: float (the default; any sensor, any
/// scale) or std::uint8_t (a sensor's one-byte reflectivity, as a VLP-16 sends it: a quarter of
/// the bytes to stream; io/vlp16_frame.hpp). The view's intensity field carries that type, and
/// the algorithms read either through PointView.
///
/// Optional fields exist when their flag is set; their vectors then have size() elements.
/// An organised cloud (from a PCD with height > 1) keeps width × height with NaN points in place.
/// Heap: grows like std::vector; clear() keeps the capacity, so a reused cloud stops allocating
/// once it has seen its largest frame. Not thread-safe for writes.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "lidarloc/core/assert.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/span.hpp"

namespace lidarloc {

template <typename Scalar, typename Intensity = float>
class PointCloud {
  static_assert(std::is_same_v<Intensity, float> || std::is_same_v<Intensity, std::uint8_t>,
                "lidarloc: PointCloud intensities are float or std::uint8_t");

 public:
  using IntensityType = Intensity;
  std::vector<Scalar> x, y, z;
  std::vector<Intensity> intensity;   ///< used when has_intensity
  std::vector<std::uint16_t> ring;    ///< used when has_ring
  std::vector<double> time;           ///< s; used when has_time
  bool has_intensity = false;
  bool has_ring = false;
  bool has_time = false;
  std::uint32_t width = 0;   ///< organised clouds: points per row; 0 = unorganised
  std::uint32_t height = 1;  ///< organised clouds: rows

  std::size_t size() const { return x.size(); }
  bool empty() const { return x.empty(); }

  void clear() {
    x.clear(); y.clear(); z.clear();
    intensity.clear(); ring.clear(); time.clear();
    width = 0;
    height = 1;
  }

  void reserve(std::size_t n) {
    x.reserve(n); y.reserve(n); z.reserve(n);
    if (has_intensity) intensity.reserve(n);
    if (has_ring) ring.reserve(n);
    if (has_time) time.reserve(n);
  }

  /// Resizes every field in use (new points are zero).
  void resize(std::size_t n) {
    x.resize(n); y.resize(n); z.resize(n);
    intensity.resize(has_intensity ? n : 0);
    ring.resize(has_ring ? n : 0);
    time.resize(has_time ? n : 0);
  }

  /// Appends a point; optional fields in use get the given (or default) values.
  void push_back(Scalar px, Scalar py, Scalar pz, Intensity pi = Intensity(0), std::uint16_t pring = 0,
                 double pt = 0.0) {
    x.push_back(px); y.push_back(py); z.push_back(pz);
    if (has_intensity) intensity.push_back(pi);
    if (has_ring) ring.push_back(pring);
    if (has_time) time.push_back(pt);
  }

  Eigen::Matrix<Scalar, 3, 1> point(std::size_t i) const { return {x[i], y[i], z[i]}; }

  /// A view over this cloud; invalidated by anything that reallocates the vectors.
  PointView view() const {
    PointView v = view_of_arrays(size(), x.data(), y.data(), z.data(),
                                 has_intensity ? intensity.data() : static_cast<const Intensity*>(nullptr));
    if (!v.empty() && has_ring) v.ring = field_of_array(ring.data());
    if (!v.empty() && has_time) v.time = field_of_array(time.data());
    return v;
  }
};

using PointCloudf = PointCloud<float>;
using PointCloudd = PointCloud<double>;

namespace detail {
// An intensity in the cloud's column type: float as is; a byte rounded to nearest and saturated
// to [0, 255] (NaN: 0), so that no value converts out of range.
template <typename Intensity, typename T>
inline Intensity to_intensity(T value) {
  if constexpr (std::is_same_v<Intensity, float>) {
    return static_cast<float>(value);
  } else {
    const double r = static_cast<double>(value);
    return static_cast<std::uint8_t>(std::min(255.0, std::max(0.0, std::round(r))));  // (max(0, NaN) = 0)
  }
}
}  // namespace detail

namespace detail {
// Copies the points ids[0, n) of `v` into `out` (see copy_to_cloud).
template <typename Scalar, typename Intensity, typename Ids>
void copy_points(const PointView& v, const Ids& ids, std::size_t n, PointCloud<Scalar, Intensity>& out) {
  out.clear();
  out.has_intensity = v.has_intensity();
  out.has_ring = v.has_ring();
  out.has_time = v.has_time();
  out.resize(n);
  if (n == 0) return;
  visit_xyz(v, [&](const auto& acc) {
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Matrix<Scalar, 3, 1> p = acc.template operator[]<Scalar>(ids(i));
      out.x[i] = p.x();
      out.y[i] = p.y();
      out.z[i] = p.z();
    }
  });
  if (out.has_intensity)
    visit_field(v.intensity, [&](const auto& f) {
      for (std::size_t i = 0; i < n; ++i) out.intensity[i] = detail::to_intensity<Intensity>(f[ids(i)]);
    });
  for (std::size_t i = 0; out.has_ring && i < n; ++i) out.ring[i] = static_cast<std::uint16_t>(v.ring_at(ids(i)));
  for (std::size_t i = 0; out.has_time && i < n; ++i) out.time[i] = v.time_at(ids(i));
}
}  // namespace detail

/// Copies a view into an owning cloud (keeps the optional fields the view has). `out` is cleared
/// first and reuses its capacity (a container fill, like std::vector::assign: the caller owns the
/// storage so a stream of frames stops allocating). One type dispatch per field, not per point.
/// Into a byte column (Intensity = std::uint8_t) intensities are rounded and saturated to
/// [0, 255]; Vlp16Frame::assign refuses a view whose intensities a byte would not hold exactly
/// instead.
template <typename Scalar, typename Intensity>
void copy_to_cloud(const PointView& v, PointCloud<Scalar, Intensity>& out) {
  detail::copy_points(v, [](std::size_t i) { return i; }, v.size(), out);
}

/// The same for the points `subset` of `v` (view indices, in subset order; each must be < v.size(),
/// asserted): e.g. a filter's kept indices into an unorganised cloud.
template <typename Scalar, typename Intensity>
void copy_to_cloud(const PointView& v, IndexSpan subset, PointCloud<Scalar, Intensity>& out) {
  const auto ids = [&](std::size_t k) {
    LIDARLOC_ASSERT(subset[k] < v.size(), "copy_to_cloud: index outside the view");
    return std::size_t(subset[k]);
  };
  detail::copy_points(v, ids, subset.size(), out);
}

}  // namespace lidarloc
