#pragma once
/// @file
/// Vlp16Frame — an owning structure-of-arrays frame in the layout a VLP-16 sends: x, y, z as
/// float, the calibrated reflectivity as ONE BYTE (0–100 diffuse, 101–255 retro-reflective; the
/// packet's own field, no float conversion), ring, and per-point time. `view()` is the PointView
/// every algorithm takes; its intensity field has DataType::uint8, which the intensity filter
/// reads as bytes (a 29k-point rotation is then a 29 KB intensity stream instead of 116 KB).
///
/// What firmware uses: packets → Vlp16FrameAssembler (io/vlp16_scan_assembler.hpp) → this frame →
/// BeaconDetector::detect(frame.view()). Any sensor with a one-byte reflectivity fits (the
/// benchmarks convert 128-beam frames too); PointCloud<float> remains the general container.
///
/// The container is PointCloud<float, std::uint8_t> (core/point_cloud.hpp: the same members,
/// growth and view as every cloud) with the intensity always in use; ring and time exist when
/// their flag is set (the assembler sets both). Unorganised (width 0): missing returns are simply
/// absent, as in a decoded packet stream. clear() keeps the capacity, so a reused frame stops
/// allocating once it has seen its largest rotation. Not thread-safe for writes.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"

namespace lidarloc {

class Vlp16Frame : public PointCloud<float, std::uint8_t> {
 public:
  Vlp16Frame() { has_intensity = true; }  // the reflectivity byte is the point of this layout

  /// Copies a view into this frame (cleared first, capacity kept), for frames that were built as
  /// float clouds (PCD files, the simulator). Lossless only where the view's intensities are
  /// integers in [0, 255]: otherwise nothing is kept (the frame is left empty) and the status
  /// names the first offending point. x, y, z are converted to float (NaN points are kept as
  /// they are); ring and time are copied when the view has them. Heap: the vectors' growth, and
  /// the message of a failure.
  Status assign(const PointView& v) {
    clear();
    has_intensity = true;
    has_ring = v.has_ring();
    has_time = v.has_time();
    if (v.empty()) return {};
    if (!v.has_intensity())
      return {ErrorCode::invalid_argument, "Vlp16Frame::assign: the view has no intensity field"};
    // One field-type dispatch for the check (no type switch per point); copy_to_cloud then copies
    // with one per field.
    const std::size_t n = v.size();
    const std::size_t bad = visit_field(v.intensity, [&](const auto& f) {
      for (std::size_t i = 0; i < n; ++i) {
        const double r = static_cast<double>(f[i]);
        if (!(r >= 0.0 && r <= 255.0 && std::floor(r) == r)) return i;
      }
      return n;
    });
    if (bad != n) {
      const double r = v.intensity.get<double>(bad);
      return {ErrorCode::invalid_argument, "Vlp16Frame::assign: point " + std::to_string(bad) + " has intensity " +
                                               std::to_string(r) + ", not an integer in [0, 255]"};
    }
    copy_to_cloud(v, *this);  // (exact: every intensity is a byte value)
    return {};
  }
};

}  // namespace lidarloc
