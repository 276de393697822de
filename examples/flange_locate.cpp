// flange_locate — 3D centre of the right flange from a LiDAR frame and the circles an image
// detector found (paper 003, LiDAR–camera fusion; lidarloc/flange/locator.hpp).
//
//   flange_locate --calib CALIB.yaml --cloud CLOUD.pcd (--circles CIRCLES.json | --image IMG)
//   (--image needs the optional OpenCV front end, flange/opencv/circle_detector.hpp)
//                 [--method fused|rim|camera_ray|paper] [--target right|left] [--range-sigma S]
//                 [--radius-filter lidar|fixed] [--clamp-depth]
//
// CALIB: flat YAML (lidarloc/flange/calibration.hpp): fx fy cx cy width height k1 k2 p1 p2 [k3],
// R (9 numbers, row-major) and t (3) with p_cam = R·p_lidar + t, flange_outer_diameter and
// flange_inner_diameter (m). CIRCLES: a JSON array of {"u", "v", "r"} (pixels, the distorted
// image). Prints one JSON line {"file", "found", "left_px", "right_px", "center" (camera frame,
// the right flange = larger u), "center_lidar", "normal" (camera frame, toward the camera),
// "radius", "roi_points", "inliers", "lidar_rejected" (circle groups the LiDAR face test ruled out),
// "ms"} and, when not found, "reason". Exit 0 when the input was
// read (found or not), 1 on an unreadable input, 2 on a usage error.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/cli.hpp"
#include "common/json_writer.hpp"
#include "lidarloc/flange/calibration.hpp"
#include "lidarloc/flange/locator.hpp"
#include "lidarloc/io/pcd.hpp"
#if defined(LIDARLOC_HAVE_OPENCV)
#include <opencv2/imgcodecs.hpp>

#include "lidarloc/flange/opencv/circle_detector.hpp"
#endif

using namespace lidarloc;

namespace {

/// Reads CIRCLES.json; an error names the file and the cause (byte offset for a JSON error).
bool read_circles(const std::string& path, std::vector<CircleCandidate>& out, std::string& error) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    error = path + ": cannot open";
    return false;
  }
  std::stringstream ss;
  ss << f.rdbuf();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::parse_error& e) {
    error = path + ": byte " + std::to_string(e.byte) + ": invalid JSON (" + e.what() + ")";
    return false;
  }
  if (!j.is_array()) {
    error = path + ": expected a JSON array of {\"u\", \"v\", \"r\"}";
    return false;
  }
  for (std::size_t i = 0; i < j.size(); ++i) {
    const nlohmann::json& c = j[i];
    CircleCandidate cc;
    double* dst[3] = {&cc.u, &cc.v, &cc.r};
    const char* keys[3] = {"u", "v", "r"};
    if (!c.is_object()) {
      error = path + ": element " + std::to_string(i) + " is not an object";
      return false;
    }
    for (int k = 0; k < 3; ++k) {
      const auto it = c.find(keys[k]);
      if (it == c.end() || !it->is_number()) {
        error = path + ": element " + std::to_string(i) + ": \"" + keys[k] + "\" must be a number";
        return false;
      }
      *dst[k] = it->get<double>();
    }
    if (!(cc.r > 0.0)) {
      error = path + ": element " + std::to_string(i) + ": \"r\" must be > 0";
      return false;
    }
    const auto s = c.find("score");
    if (s != c.end() && s->is_number()) cc.score = s->get<double>();
    out.push_back(cc);
  }
  return true;
}

std::vector<double> vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
std::vector<double> vec(const Eigen::Vector2d& v) { return {v.x(), v.y()}; }

}  // namespace

int main(int argc, char** argv) {
  cli::Args args(argc, argv, "flange_locate --calib CALIB.yaml --cloud CLOUD.pcd (--circles CIRCLES.json | --image IMG) [options]",
                 {{"--calib", "FILE", "camera + extrinsics + flange size (flat YAML)"},
                  {"--cloud", "FILE", "LiDAR frame (PCD, LiDAR frame)"},
                  {"--circles", "FILE", "detected circles: JSON array of {\"u\", \"v\", \"r\"} (pixels)"},
                  {"--image", "FILE", "camera image (needs the OpenCV front end)"},
                  {"--method", "M", "fused (default) | rim | camera_ray | paper"},
                  {"--target", "SIDE", "right (default, the paper's) | left"},
                  {"--range-sigma", "S", "LiDAR range noise sigma (m, default 0.02)"},
                  {"--radius-filter", "F", "lidar (expected radius f R / Z, default) | fixed (0.91 px/mm)"},
                  {"--clamp-depth", "", "clamp the centre's depth into the ROI's (paper Alg. 1)"}});
  if (!args.ok()) return args.fail();
  const std::string calib_path = args.get_string("--calib"), cloud_path = args.get_string("--cloud");
  const std::string circles_path = args.get_string("--circles"), image_path = args.get_string("--image");
  FlangeLocatorParams p;
  p.fit.range_sigma_m = args.get_double("--range-sigma", p.fit.range_sigma_m);
  const std::string method = args.get_string("--method", "fused");
  if (method == "fused") p.method = FlangeFitMethod::fused;
  else if (method == "rim") p.method = FlangeFitMethod::rim;
  else if (method == "camera_ray") p.method = FlangeFitMethod::camera_ray;
  else if (method == "paper") p.method = FlangeFitMethod::paper;
  else args.set_error("--method must be fused, rim, camera_ray or paper");
  const std::string target = args.get_string("--target", "right");
  if (target == "left") p.target = FlangeTarget::left;
  else if (target != "right") args.set_error("--target must be right or left");
  const std::string filter = args.get_string("--radius-filter", "lidar");
  if (filter == "fixed") p.candidates.radius_filter = RadiusFilter::fixed_scale;
  else if (filter != "lidar") args.set_error("--radius-filter must be lidar or fixed");
  p.clamp_depth_to_roi = args.has("--clamp-depth");
  if (calib_path.empty()) args.set_error("--calib FILE is required");
  if (cloud_path.empty()) args.set_error("--cloud FILE is required");
  if (circles_path.empty() == image_path.empty()) args.set_error("give exactly one of --circles and --image");
  if (!args.ok()) return args.fail();
#if !defined(LIDARLOC_HAVE_OPENCV)
  if (!image_path.empty()) {
    std::fprintf(stderr, "flange_locate: --image needs the OpenCV image front end, which this build does not have; "
                         "detect circles elsewhere and pass --circles\n");
    return 2;
  }
#endif

  const Result<FlangeCalibration> calib = read_flange_calibration(calib_path);
  if (!calib.ok()) {
    std::fprintf(stderr, "flange_locate: %s\n", calib.error_message().c_str());
    return 1;
  }
  p.candidates.geometry = calib.value().geometry;
  if (Status s = p.validate(); !s.ok()) {
    std::fprintf(stderr, "flange_locate: %s\n", s.message().c_str());
    return 2;
  }
  std::vector<CircleCandidate> circles;
  std::string error;
  if (!image_path.empty()) {
#if defined(LIDARLOC_HAVE_OPENCV)
    // The image front end (paper §3.3): one HoughCircles pass per flange circle, radius range
    // f·R/Z over the locator's depth window, ±20 % (the candidate filter's tolerance).
    const cv::Mat img = cv::imread(image_path, cv::IMREAD_GRAYSCALE);
    if (img.empty()) {
      std::fprintf(stderr, "flange_locate: %s: cannot read the image (missing or not an image OpenCV decodes)\n",
                   image_path.c_str());
      return 1;
    }
    const double f = calib.value().camera.fx;
    const double z0 = p.roi_window.min_depth_m, z1 = p.roi_window.max_depth_m;
    ImageCirclesParams ip;
    const double ro = calib.value().geometry.outer_radius_m(), rh = calib.value().geometry.hole_radius_m();
    ip.ranges[0] = {std::max(1.0, 0.8 * f * ro / z1), 1.2 * f * ro / z0};
    ip.ranges[1] = rh > 0 ? PixelRadiusRange{std::max(1.0, 0.8 * f * rh / z1), 1.2 * f * rh / z0} : PixelRadiusRange{0, 0};
    ImageCircleDetector detector;
    const ImageCirclesResult ir = detector.detect(img, ip, circles);
    if (!ir.ok()) {
      std::fprintf(stderr, "flange_locate: %s: %s: %s\n", image_path.c_str(), to_string(ir.status), ir.reason);
      return 1;
    }
#endif
  } else if (!read_circles(circles_path, circles, error)) {
    std::fprintf(stderr, "flange_locate: %s\n", error.c_str());
    return 1;
  }
  Result<PointCloudf> cloud = read_pcd(cloud_path);
  if (!cloud.ok()) {
    std::fprintf(stderr, "flange_locate: %s\n", cloud.error_message().c_str());
    return 1;
  }

  FlangeLocator<float> locator(p);
  if (Status s = locator.set_camera(calib.value().camera, calib.value().T_cam_lidar); !s.ok()) {
    std::fprintf(stderr, "flange_locate: %s: %s\n", calib_path.c_str(), s.message().c_str());
    return 1;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const FlangeLocation& r = locator.locate(cloud.value().view(), Span<const CircleCandidate>(circles.data(), circles.size()));
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  cli::JsonLine j;
  j.add("file", cloud_path).add("found", r.found());
  if (r.has_left) j.add("left_px", vec(r.left_px));
  else j.add_null("left_px");
  if (r.has_right) j.add("right_px", vec(r.right_px));
  else j.add_null("right_px");
  if (r.found()) {
    j.add("center", vec(r.center_cam)).add("center_lidar", vec(r.center_lidar)).add("normal", vec(r.normal_cam)).add("radius", r.radius_m);
  } else {
    j.add_null("center").add_null("center_lidar").add_null("normal").add_null("radius");
  }
  j.add("roi_points", static_cast<unsigned long>(r.roi_points)).add("inliers", static_cast<unsigned long>(r.inliers));
  j.add("lidar_rejected", static_cast<unsigned long>(locator.candidates().lidar_rejected)).add("ms", ms);
  if (!r.found()) j.add("reason", std::string(to_string(r.status)) + ": " + r.reason);
  std::printf("%s\n", j.str().c_str());
  return 0;
}
