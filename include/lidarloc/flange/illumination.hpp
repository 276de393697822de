#pragma once
/// @file
/// Illumination assessment of paper 003 §3.3.2: the mean grey level L ∈ [0, 1] of an 8-bit image
/// (eq. (18)) and the parameter set chosen from it — low (L < 0.3), normal, high (L > 0.7) — for
/// the image front end (median filter size, Canny thresholds, circle-detector sensitivity).
///
/// The sets are plain data with the paper's values as defaults; callers may override any field.
/// The thresholds are MATLAB's conventions (Canny thresholds as fractions of the maximum gradient,
/// `imfindcircles` sensitivity in [0, 1]); flange/opencv/circle_detector.hpp documents how its
/// OpenCV front end maps them. The paper's 2×2 median filter for low light has no centred OpenCV
/// equivalent; the OpenCV front end rounds even sizes up to the next odd one.
///
/// Heap: none. Thread safety: pure functions.

#include <cstddef>
#include <cstdint>

#include "lidarloc/core/result.hpp"

namespace lidarloc {

enum class IlluminationLevel : std::uint8_t { low, normal, high };

inline const char* to_string(IlluminationLevel l) {
  switch (l) {
    case IlluminationLevel::low: return "low";
    case IlluminationLevel::normal: return "normal";
    case IlluminationLevel::high: return "high";
  }
  return "unknown";
}

/// Edge and circle detection parameters for one illumination level.
struct ImageFrontEndSet {
  int median_kernel_px = 3;        ///< median filter size (square)
  double canny_low = 0.15;         ///< lower hysteresis threshold, fraction of the maximum gradient
  double canny_high = 0.30;        ///< upper hysteresis threshold, fraction of the maximum gradient
  double circle_sensitivity = 0.86;  ///< in (0, 1): higher finds weaker circles (and more false ones)
};

struct IlluminationParams {
  double low_below = 0.3;   ///< L < this → low illumination
  double high_above = 0.7;  ///< L > this → high illumination
  ImageFrontEndSet low{2, 0.10, 0.20, 0.92};
  ImageFrontEndSet normal{3, 0.15, 0.30, 0.86};
  ImageFrontEndSet high{5, 0.25, 0.40, 0.80};

  const char* invalid_reason() const {
    if (!(low_below >= 0.0 && low_below <= high_above && high_above <= 1.0))
      return "IlluminationParams: need 0 <= low_below <= high_above <= 1";
    for (const ImageFrontEndSet* s : {&low, &normal, &high}) {
      if (s->median_kernel_px < 1) return "IlluminationParams: median_kernel_px must be >= 1";
      if (!(s->canny_low > 0.0 && s->canny_low <= s->canny_high && s->canny_high <= 1.0))
        return "IlluminationParams: need 0 < canny_low <= canny_high <= 1";
      if (!(s->circle_sensitivity > 0.0 && s->circle_sensitivity < 1.0))
        return "IlluminationParams: circle_sensitivity must be in (0, 1)";
    }
    return nullptr;
  }

  IlluminationLevel classify(double mean_level) const {
    if (mean_level < low_below) return IlluminationLevel::low;
    if (mean_level > high_above) return IlluminationLevel::high;
    return IlluminationLevel::normal;
  }
  const ImageFrontEndSet& set_for(IlluminationLevel l) const {
    return l == IlluminationLevel::low ? low : (l == IlluminationLevel::high ? high : normal);
  }
};

/// Mean grey level of an 8-bit single-channel image, normalised to [0, 1] (eq. (18)).
/// `stride_bytes` is the distance between rows (≥ width; 0 = width). An empty image gives 0.
inline double mean_gray_level(const std::uint8_t* pixels, std::size_t width, std::size_t height,
                              std::size_t stride_bytes = 0) {
  if (pixels == nullptr || width == 0 || height == 0) return 0.0;
  if (stride_bytes == 0) stride_bytes = width;
  std::uint64_t sum = 0;
  for (std::size_t y = 0; y < height; ++y) {
    const std::uint8_t* row = pixels + y * stride_bytes;
    std::uint32_t row_sum = 0;  // ≤ 255 · width: fits for widths below 16 M
    for (std::size_t x = 0; x < width; ++x) row_sum += row[x];
    sum += row_sum;
  }
  return double(sum) / (255.0 * double(width) * double(height));
}

/// Level and parameter set of an image, in one call.
struct IlluminationAssessment {
  double mean_level = 0.0;
  IlluminationLevel level = IlluminationLevel::normal;
  ImageFrontEndSet set;
};

inline IlluminationAssessment assess_illumination(const std::uint8_t* pixels, std::size_t width, std::size_t height,
                                                  std::size_t stride_bytes = 0,
                                                  const IlluminationParams& params = {}) {
  IlluminationAssessment a;
  a.mean_level = mean_gray_level(pixels, width, height, stride_bytes);
  a.level = params.classify(a.mean_level);
  a.set = params.set_for(a.level);
  return a;
}

}  // namespace lidarloc
