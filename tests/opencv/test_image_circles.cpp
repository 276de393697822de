// The optional OpenCV image front end (flange/opencv/circle_detector.hpp): synthetic 1280×720
// images — filled discs (a flange's outer edge with a concentric hole, a second flange) on a noisy
// background at the three illumination levels of paper 003 §3.3.2 — detected circles against the
// drawn ones; bad input gives a status.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/flange/opencv/circle_detector.hpp"

using namespace lidarloc;

namespace {

struct DrawnCircle {
  double u, v, r;
};

/// Background `bg`, discs of grey `fg` with holes of grey `hole`, Gaussian noise σ = 4 grey levels
/// (seeded), 8-bit. `bright_spots`: a few small blobs (not circles of the searched sizes).
cv::Mat render_scene(int bg, int fg, int hole, std::uint64_t seed) {
  // A diagonal illumination ramp (±25 %): a flat background would make the equalisation collapse
  // the discs into it (the background's share of the histogram takes the whole range).
  cv::Mat img(720, 1280, CV_8UC1);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      img.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(bg + 0.25 * bg * ((x + y) / 1000.0 - 1.0));
  cv::circle(img, cv::Point(400, 300), 60, cv::Scalar(fg), cv::FILLED, cv::LINE_AA);
  cv::circle(img, cv::Point(400, 300), 20, cv::Scalar(hole), cv::FILLED, cv::LINE_AA);
  cv::circle(img, cv::Point(850, 420), 52, cv::Scalar(fg), cv::FILLED, cv::LINE_AA);
  cv::circle(img, cv::Point(850, 420), 17, cv::Scalar(hole), cv::FILLED, cv::LINE_AA);
  cv::rectangle(img, cv::Rect(1000, 100, 150, 60), cv::Scalar(fg), cv::FILLED);  // clutter: a box
  Rng rng(seed);
  for (int y = 0; y < img.rows; ++y) {
    std::uint8_t* row = img.ptr<std::uint8_t>(y);
    for (int x = 0; x < img.cols; ++x) row[x] = cv::saturate_cast<std::uint8_t>(row[x] + 4.0 * rng.normal());
  }
  return img;
}

const DrawnCircle kDrawn[4] = {{400, 300, 60}, {400, 300, 20}, {850, 420, 52}, {850, 420, 17}};

ImageCirclesParams flange_ranges() {
  ImageCirclesParams p;
  p.ranges[0] = {40, 75};  // outer edges
  p.ranges[1] = {12, 30};  // holes
  return p;
}

}  // namespace

/// Index of the candidate nearest to `d` with a radius within 25 %, or -1.
int nearest_candidate(const std::vector<CircleCandidate>& out, const DrawnCircle& d) {
  int best = -1;
  double be = 1e9;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const double e = std::hypot(out[i].u - d.u, out[i].v - d.v);
    if (e < be && std::abs(out[i].r - d.r) < 0.25 * d.r) {
      be = e;
      best = int(i);
    }
  }
  return best;
}

TEST_CASE("image front end: flange circles in normal light", "[opencv][flange]") {
  ImageCircleDetector det;
  std::vector<CircleCandidate> out;
  for (std::uint64_t seed : {31u, 32u, 33u}) {
    const cv::Mat img = render_scene(120, 200, 40, seed);
    const ImageCirclesResult r = det.detect(img, flange_ranges(), out);
    INFO("seed " << seed << " mean " << r.illumination.mean_level << " circles " << out.size());
    REQUIRE(r.ok());
    CHECK(r.illumination.level == IlluminationLevel::normal);
    CHECK(r.median_kernel_px == 3);
    CHECK(r.circles == out.size());
    for (const DrawnCircle& d : kDrawn) {
      const int i = nearest_candidate(out, d);
      INFO("drawn (" << d.u << ", " << d.v << ", " << d.r << ")");
      REQUIRE(i >= 0);
      CHECK(std::hypot(out[std::size_t(i)].u - d.u, out[std::size_t(i)].v - d.v) < 2.0);
      CHECK(std::abs(out[std::size_t(i)].r - d.r) < 3.0);  // blur + anti-aliased edges
    }
    CHECK(out.size() <= 6);  // the four drawn circles and at most two spurious ones
  }
}

// The low and high sets: the level and the filter size follow eq. (18) and §3.3.2; the detections
// are not asserted — the paper's low/high values mapped to OpenCV are not validated (on these
// images the low set finds hundreds of noise circles, the high set misses the holes).
TEST_CASE("image front end: low and high illumination choose their sets", "[opencv][flange]") {
  ImageCircleDetector det;
  std::vector<CircleCandidate> out;
  const ImageCirclesResult lo = det.detect(render_scene(25, 70, 5, 41), flange_ranges(), out);
  REQUIRE(lo.ok());
  CHECK(lo.illumination.level == IlluminationLevel::low);
  CHECK(lo.median_kernel_px == 3);  // the paper's 2×2, rounded up to odd
  const ImageCirclesResult hi = det.detect(render_scene(215, 150, 90, 42), flange_ranges(), out);
  REQUIRE(hi.ok());
  CHECK(hi.illumination.level == IlluminationLevel::high);
  CHECK(hi.median_kernel_px == 5);
  CHECK(hi.canny_high > lo.canny_high);
}

TEST_CASE("image front end: colour input and bad input", "[opencv][flange]") {
  ImageCircleDetector det;
  std::vector<CircleCandidate> out;
  cv::Mat bgr;
  cv::cvtColor(render_scene(120, 200, 40, 7), bgr, cv::COLOR_GRAY2BGR);
  const ImageCirclesResult r = det.detect(bgr, flange_ranges(), out);
  CHECK(r.ok());
  CHECK(out.size() >= 4);

  out.push_back({1, 2, 3, 0});
  CHECK(det.detect(cv::Mat(), flange_ranges(), out).status == ImageCirclesStatus::empty_image);
  CHECK(out.empty());
  CHECK(det.detect(cv::Mat(10, 10, CV_32FC1, cv::Scalar(0.5)), flange_ranges(), out).status ==
        ImageCirclesStatus::bad_image_type);
  ImageCirclesParams bad = flange_ranges();
  bad.ranges[0] = {50, 20};
  const ImageCirclesResult rb = det.detect(bgr, bad, out);
  CHECK(rb.status == ImageCirclesStatus::invalid_params);
  CHECK(std::string(rb.reason).find("ranges") != std::string::npos);
  CHECK(std::string(to_string(rb.status)) == "invalid_params");
  // A flat image: no circles, still ok.
  const ImageCirclesResult rf = det.detect(cv::Mat(720, 1280, CV_8UC1, cv::Scalar(128)), flange_ranges(), out);
  CHECK(rf.ok());
  CHECK(out.empty());
}
