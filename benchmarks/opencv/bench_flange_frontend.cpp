// The optional OpenCV image front end of the flange locator (flange/opencv/circle_detector.hpp) on
// a 1280×720 grey image: two flanges (outer edge + hole) on a ramp with noise, the two radius
// passes of flange_locate --image (f = 1430 px, depth 1.0–2.5 m). Built only when OpenCV is found.
#include <cmath>
#include <cstdint>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/flange/opencv/circle_detector.hpp"

namespace {

cv::Mat frontend_bench_image() {
  cv::Mat img(720, 1280, CV_8UC1);
  lidarloc::Rng rng(5);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      img.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(120 + 30.0 * ((x + y) / 1000.0 - 1.0));
  for (const cv::Point c : {cv::Point(450, 360), cv::Point(860, 350)}) {
    cv::circle(img, c, 58, cv::Scalar(200), cv::FILLED, cv::LINE_AA);
    cv::circle(img, c, 19, cv::Scalar(40), cv::FILLED, cv::LINE_AA);
  }
  for (int y = 0; y < img.rows; ++y) {
    std::uint8_t* row = img.ptr<std::uint8_t>(y);
    for (int x = 0; x < img.cols; ++x) row[x] = cv::saturate_cast<std::uint8_t>(row[x] + 4.0 * rng.normal());
  }
  return img;
}

void BM_FlangeImageFrontEnd(benchmark::State& state) {
  const cv::Mat img = frontend_bench_image();
  lidarloc::ImageCirclesParams p;
  const double f = 1430.53, ro = 0.07, rh = 0.0225;
  p.ranges[0] = {0.8 * f * ro / 2.5, 1.2 * f * ro / 1.0};
  p.ranges[1] = {0.8 * f * rh / 2.5, 1.2 * f * rh / 1.0};
  lidarloc::ImageCircleDetector det;
  std::vector<lidarloc::CircleCandidate> out;
  std::size_t n = 0;
  for (auto _ : state) {
    const lidarloc::ImageCirclesResult r = det.detect(img, p, out);
    benchmark::DoNotOptimize(r.circles);
    n = out.size();
  }
  state.counters["circles"] = double(n);
}
BENCHMARK(BM_FlangeImageFrontEnd)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
