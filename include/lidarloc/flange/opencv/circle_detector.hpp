#pragma once
/// @file
/// Optional OpenCV image front end of the flange locator (paper 003 §3.3): illumination
/// assessment (eq. (18), flange/illumination.hpp) → median filter → histogram equalisation →
/// gradient-voting circle detection (cv::HoughCircles, HOUGH_GRADIENT) → CircleCandidate list for
/// FlangeCandidateSelector / FlangeLocator. Needs OpenCV (core, imgproc); link
/// lidarloc::opencv_frontend (built only when OpenCV is found). The core never includes this.
///
/// Mapping of the paper's MATLAB parameters (ImageFrontEndSet) to OpenCV:
///  - median filter: cv::medianBlur needs an odd size; an even size (the paper's 2×2 for low
///    light) is rounded up to the next odd one (3×3), a size of 1 skips the filter;
///  - smoothing (not in the paper): a Gaussian blur (σ = smoothing_sigma_px, 2 px) after the
///    equalisation — equalisation stretches the sensor noise of flat regions into strong
///    gradients, and HOUGH_GRADIENT then finds hundreds of circles (OpenCV's documentation
///    recommends the same);
///  - Canny: HoughCircles runs Canny with param1 as the upper threshold and param1/2 as the lower
///    one (the lower fraction cannot be set separately); param1 = canny_high × 306, 306 being the
///    3×3 Sobel response to a full 0 → 255 step after the 2 px blur (≈ 0.3 × 1020);
///  - sensitivity (MATLAB imfindcircles: the accumulator threshold is 1 − sensitivity, on its own
///    normalisation): param2 = max(min_votes, min(0.95, vote_scale × (1 − sensitivity)) × 2π r_min),
///    i.e. that fraction of the edge pixels of a circle of the smallest radius must vote for its
///    centre. vote_scale = 1.2 (set on the synthetic normal-light images of tests/opencv: 0.17 of
///    the circumference at the normal sensitivity 0.86). The low and high sets are the paper's
///    values mapped the same way and are NOT validated (docs/algorithms/flange.md).
/// HOUGH_GRADIENT keeps one circle per centre (minDist), so concentric circles — a flange's outer
/// edge and its hole — are found by separate passes, one per radius range (`ranges`).
///
/// Heap: OpenCV allocates (HoughCircles internally); the filtered images are members reused when
/// the size does not change. OpenCV errors (cv::Exception) are caught and reported as a status
/// when exceptions are enabled. Thread safety: one detector per thread.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "lidarloc/flange/candidates.hpp"
#include "lidarloc/flange/illumination.hpp"
#include "lidarloc/flange/radius_window.hpp"

namespace lidarloc {

enum class ImageCirclesStatus : std::uint8_t {
  ok,              ///< the passes ran (possibly finding no circle)
  invalid_params,  ///< the reason names the field
  empty_image,
  bad_image_type,  ///< not 8-bit with 1, 3 or 4 channels
  opencv_error,    ///< OpenCV threw (reason: its message is not kept; see status only)
};

inline const char* to_string(ImageCirclesStatus s) {
  switch (s) {
    case ImageCirclesStatus::ok: return "ok";
    case ImageCirclesStatus::invalid_params: return "invalid_params";
    case ImageCirclesStatus::empty_image: return "empty_image";
    case ImageCirclesStatus::bad_image_type: return "bad_image_type";
    case ImageCirclesStatus::opencv_error: return "opencv_error";
  }
  return "unknown";
}

struct ImageCirclesParams {
  IlluminationParams illumination{};   ///< levels and the low/normal/high sets (§3.3.2)
  PixelRadiusRange ranges[2] = {{10, 80}, {0, 0}};  ///< passes; a range with max_px ≤ 0 is skipped
  double accumulator_dp = 1.0;         ///< HoughCircles dp: accumulator resolution = image / dp
  double min_center_distance_px = 0;   ///< minDist within a pass; 0 = the pass's min radius
  double min_votes = 8;                ///< lower bound of param2 (see the file comment)
  double vote_scale = 1.2;             ///< (1 − sensitivity) → fraction of the circumference
  double canny_scale = 306;            ///< canny_high → HoughCircles param1
  double smoothing_sigma_px = 2.0;     ///< Gaussian blur after equalisation; 0 = none
  int max_circles_per_pass = 50;       ///< strongest kept (HoughCircles sorts by votes)
  bool equalize = true;                ///< histogram equalisation (the paper's "enhancement")

  /// Defaults with the two passes set to a flange's circles over a depth window
  /// (flange_radius_window: f·R/Z over [min_depth_m, max_depth_m], −20 % / +20 %).
  static ImageCirclesParams for_flange(const FlangeGeometry& geometry, double focal_px, double min_depth_m, double max_depth_m) {
    ImageCirclesParams p;
    const FlangeRadiusWindow w = flange_radius_window(geometry, focal_px, min_depth_m, max_depth_m);
    p.ranges[0] = w.outer;
    p.ranges[1] = w.hole;
    return p;
  }

  const char* invalid_reason() const {
    if (const char* bad = illumination.invalid_reason()) return bad;
    bool any = false;
    for (const PixelRadiusRange& r : ranges) {
      if (!(r.max_px > 0)) continue;
      any = true;
      if (!(r.min_px >= 1 && r.min_px <= r.max_px)) return "ImageCirclesParams::ranges: need 1 <= min_px <= max_px";
    }
    if (!any) return "ImageCirclesParams::ranges: at least one range with max_px > 0";
    if (!(accumulator_dp >= 1.0 && accumulator_dp <= 4.0)) return "ImageCirclesParams::accumulator_dp must be in [1, 4]";
    if (!(min_center_distance_px >= 0)) return "ImageCirclesParams::min_center_distance_px must be >= 0";
    if (!(min_votes >= 1)) return "ImageCirclesParams::min_votes must be >= 1";
    if (!(vote_scale > 0)) return "ImageCirclesParams::vote_scale must be > 0";
    if (!(canny_scale > 0)) return "ImageCirclesParams::canny_scale must be > 0";
    if (!(smoothing_sigma_px >= 0 && smoothing_sigma_px <= 20)) return "ImageCirclesParams::smoothing_sigma_px must be in [0, 20]";
    if (max_circles_per_pass < 1) return "ImageCirclesParams::max_circles_per_pass must be >= 1";
    return nullptr;
  }
};

struct ImageCirclesResult {
  ImageCirclesStatus status = ImageCirclesStatus::empty_image;
  const char* reason = "empty image";
  IlluminationAssessment illumination;  ///< L, level and the set used
  int median_kernel_px = 0;             ///< the odd size actually used (1 = none)
  double canny_high = 0;                ///< HoughCircles param1 used
  double votes[2] = {0, 0};             ///< HoughCircles param2 per pass
  std::size_t circles = 0;              ///< candidates written

  bool ok() const { return status == ImageCirclesStatus::ok; }
};

class ImageCircleDetector {
 public:
  /// Circles of `image` (8-bit grey, BGR or BGRA) appended to `out` (cleared first), pixel
  /// coordinates of the image as given (distorted): u right, v down, r radius; score = the pass
  /// rank (1 for the strongest, decreasing).
  ImageCirclesResult detect(const cv::Mat& image, const ImageCirclesParams& params, std::vector<CircleCandidate>& out) {
    ImageCirclesResult res;
    out.clear();
    if (const char* bad = params.invalid_reason()) {
      res.status = ImageCirclesStatus::invalid_params;
      res.reason = bad;
      return res;
    }
    if (image.empty()) return res;
    if (image.depth() != CV_8U || !(image.channels() == 1 || image.channels() == 3 || image.channels() == 4)) {
      res.status = ImageCirclesStatus::bad_image_type;
      res.reason = "need an 8-bit image with 1, 3 or 4 channels";
      return res;
    }
#if defined(__cpp_exceptions)
    try {
      run(image, params, res, out);
    } catch (const cv::Exception&) {
      out.clear();
      res.status = ImageCirclesStatus::opencv_error;
      res.reason = "OpenCV raised an error";
    }
#else
    run(image, params, res, out);
#endif
    return res;
  }

  /// The equalised image of the last call (for pictures and debugging).
  const cv::Mat& enhanced() const { return enhanced_; }

 private:
  void run(const cv::Mat& image, const ImageCirclesParams& params, ImageCirclesResult& res, std::vector<CircleCandidate>& out) {
    if (image.channels() == 1) gray_ = image;
    else cv::cvtColor(image, gray_, image.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
    // eq. (18): the mean grey level chooses the parameter set.
    res.illumination = assess_illumination(gray_.ptr<std::uint8_t>(0), std::size_t(gray_.cols), std::size_t(gray_.rows),
                                           gray_.step[0], params.illumination);
    const ImageFrontEndSet& set = res.illumination.set;
    int k = std::max(1, set.median_kernel_px);
    if (k % 2 == 0) ++k;  // cv::medianBlur: odd sizes only
    res.median_kernel_px = k;
    if (k > 1) cv::medianBlur(gray_, filtered_, k);
    else gray_.copyTo(filtered_);
    if (params.equalize) cv::equalizeHist(filtered_, enhanced_);
    else filtered_.copyTo(enhanced_);
    if (params.smoothing_sigma_px > 0) cv::GaussianBlur(enhanced_, enhanced_, cv::Size(0, 0), params.smoothing_sigma_px);
    res.canny_high = std::max(1.0, set.canny_high * params.canny_scale);
    for (int pass = 0; pass < 2; ++pass) {
      const PixelRadiusRange& rr = params.ranges[pass];
      if (!(rr.max_px > 0)) continue;
      const double fraction = std::min(0.95, params.vote_scale * (1.0 - set.circle_sensitivity));
      const double votes = std::max(params.min_votes, fraction * 6.283185307179586 * rr.min_px);
      res.votes[pass] = votes;
      const double min_dist = params.min_center_distance_px > 0 ? params.min_center_distance_px : rr.min_px;
      found_.clear();
      cv::HoughCircles(enhanced_, found_, cv::HOUGH_GRADIENT, params.accumulator_dp, min_dist, res.canny_high, votes,
                       int(std::floor(rr.min_px)), int(std::ceil(rr.max_px)));
      const std::size_t n = std::min(found_.size(), std::size_t(params.max_circles_per_pass));
      for (std::size_t i = 0; i < n; ++i) {
        CircleCandidate c;
        c.u = double(found_[i][0]);
        c.v = double(found_[i][1]);
        c.r = double(found_[i][2]);
        c.score = 1.0 / double(i + 1);
        out.push_back(c);
      }
    }
    res.circles = out.size();
    res.status = ImageCirclesStatus::ok;
    res.reason = "";
  }

  cv::Mat gray_, filtered_, enhanced_;
  std::vector<cv::Vec3f> found_;
};

}  // namespace lidarloc
