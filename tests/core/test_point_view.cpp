#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/point_buffer.hpp"
#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/point_view.hpp"

using namespace lidarloc;

namespace {
struct XYZI {
  float x, y, z, intensity;
  std::uint16_t ring;
};
struct Named {
  double px, py, pz;
  std::uint8_t refl;
};
}  // namespace

TEST_CASE("view over an array of structs reads members in place", "[core][point_view]") {
  std::vector<XYZI> pts = {{1, 2, 3, 10, 0}, {4, 5, 6, 200, 7}};
  const PointView v = make_point_view(pts);
  REQUIRE(v.size() == 2);
  REQUIRE(v.has_intensity());
  REQUIRE(v.has_ring());
  REQUIRE_FALSE(v.has_time());
  CHECK(v.x.stride == sizeof(XYZI));
  CHECK(v.point(1) == Eigen::Vector3f(4, 5, 6));
  CHECK(v.intensity_at(1) == 200.f);
  CHECK(v.ring_at(1) == 7u);
  pts[1].x = 40;  // no copy: the view sees the change
  CHECK(v.point(1).x() == 40.f);
}

TEST_CASE("view over named members and a uint8 intensity", "[core][point_view]") {
  std::array<Named, 3> pts{{{1, 1, 1, 5}, {2, 2, 2, 250}, {3, 3, 3, 101}}};
  PointView v = view_of_members(pts.data(), pts.size(), &Named::px, &Named::py, &Named::pz)
                    .with_intensity(field_of_member(pts.data(), &Named::refl));
  CHECK(v.x.type == DataType::float64);
  CHECK(v.intensity_at(1) == 250.f);
  CHECK(v.point<double>(2) == Eigen::Vector3d(3, 3, 3));
}

TEST_CASE("view over separate arrays and slicing", "[core][point_view]") {
  const float xs[] = {0, 1, 2, 3}, ys[] = {0, 10, 20, 30}, zs[] = {5, 6, 7, 8}, is[] = {1, 2, 3, 4};
  const PointView v = view_of_arrays(4, xs, ys, zs, is);
  REQUIRE(v.size() == 4);
  const PointView s = v.slice(1, 2);
  CHECK(s.size() == 2);
  CHECK(s.point(0) == Eigen::Vector3f(1, 10, 6));
  CHECK(s.intensity_at(1) == 3.f);
  CHECK(view_of_arrays<float>(0, xs, ys, zs).empty());
  CHECK(view_of_arrays<float>(4, nullptr, ys, zs).empty());
}

TEST_CASE("visit_xyz hands a typed accessor", "[core][point_view]") {
  const double xs[] = {1, 2}, ys[] = {3, 4}, zs[] = {5, 6};
  const PointView v = view_of_arrays(2, xs, ys, zs);
  const double sum = visit_xyz(v, [&](const auto& acc) {
    double s = 0;
    for (std::size_t i = 0; i < v.size(); ++i) s += acc.template operator[]<double>(i).sum();
    return s;
  });
  CHECK(sum == Approx(21.0));
  // Mixed types fall back to the converting accessor.
  const float zf[] = {5, 6};
  PointView mixed = v;
  mixed.z = field_of_array(zf);
  const double sum2 = visit_xyz(mixed, [&](const auto& acc) {
    double s = 0;
    for (std::size_t i = 0; i < mixed.size(); ++i) s += acc.template operator[]<double>(i).sum();
    return s;
  });
  CHECK(sum2 == Approx(21.0));
}

TEST_CASE("NaN points are detected", "[core][point_view]") {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float xs[] = {0, nan}, ys[] = {0, 0}, zs[] = {0, 0};
  const PointView v = view_of_arrays(2, xs, ys, zs);
  CHECK(v.is_finite(0));
  CHECK_FALSE(v.is_finite(1));
}

TEST_CASE("PointCloud2-style buffer view", "[core][point_buffer]") {
  // Packed, unaligned layout: x y z float32 at 0, 4, 8; intensity uint8 at 12; ring uint16 at 13.
  const std::uint32_t step = 15;
  std::vector<unsigned char> buf(step * 3);
  for (int i = 0; i < 3; ++i) {
    const float p[3] = {float(i), float(2 * i), float(3 * i)};
    std::memcpy(&buf[i * step], p, 12);
    buf[i * step + 12] = static_cast<unsigned char>(100 + i);
    const std::uint16_t ring = static_cast<std::uint16_t>(i + 4);
    std::memcpy(&buf[i * step + 13], &ring, 2);
  }
  const PointFieldDesc fields[] = {{"x", 0, 7, 1},         {"y", 4, 7, 1},       {"z", 8, 7, 1},
                                   {"intensity", 12, 2, 1}, {"ring", 13, 4, 1}, {"unknown", 0, 7, 1}};
  PointBufferLayout layout;
  layout.width = 3;
  layout.point_step = step;
  layout.fields = fields;
  layout.field_count = 6;
  auto r = view_of_buffer(buf.data(), buf.size(), layout);
  REQUIRE(r.ok());
  const PointView v = *r;
  CHECK(v.size() == 3);
  CHECK(v.point(2) == Eigen::Vector3f(2, 4, 6));
  CHECK(v.intensity_at(2) == 102.f);
  CHECK(v.ring_at(1) == 5u);

  SECTION("too small a buffer is an error, not a read past the end") {
    auto bad = view_of_buffer(buf.data(), buf.size() - 1, layout);
    CHECK_FALSE(bad.ok());
    CHECK(bad.status().code() == ErrorCode::out_of_range);
  }
  SECTION("a field outside point_step is an error") {
    PointFieldDesc f2[] = {{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 12, 7, 1}};
    layout.fields = f2;
    layout.field_count = 3;
    layout.point_step = 14;
    CHECK_FALSE(view_of_buffer(buf.data(), buf.size(), layout).ok());
  }
  SECTION("missing z is an error") {
    layout.field_count = 2;
    CHECK_FALSE(view_of_buffer(buf.data(), buf.size(), layout).ok());
  }
  SECTION("bad datatype code is an error") {
    PointFieldDesc f3[] = {{"x", 0, 9, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}};
    layout.fields = f3;
    layout.field_count = 3;
    CHECK_FALSE(view_of_buffer(buf.data(), buf.size(), layout).ok());
  }
}

TEST_CASE("PointCloud owns SoA data and gives views", "[core][point_cloud]") {
  PointCloudf c;
  c.has_intensity = true;
  c.push_back(1, 2, 3, 77.f);
  c.push_back(4, 5, 6, 88.f);
  const PointView v = c.view();
  REQUIRE(v.size() == 2);
  CHECK(v.intensity_at(1) == 88.f);
  PointCloudd d;
  copy_to_cloud(v, d);
  CHECK(d.size() == 2);
  CHECK(d.has_intensity);
  CHECK(d.point(1) == Eigen::Vector3d(4, 5, 6));
  c.clear();
  CHECK(c.view().empty());
}

TEST_CASE("PointCloud with a one-byte intensity column views it as uint8", "[core][point_cloud]") {
  PointCloud<float, std::uint8_t> c;
  CHECK(c.view().empty());
  c.push_back(1, 2, 3, 7);  // intensity unused: not stored
  CHECK(c.intensity.empty());
  CHECK(!c.view().has_intensity());
  c.clear();
  c.has_intensity = c.has_ring = true;
  c.push_back(1, 2, 3, 255, 4);
  c.push_back(4, 5, 6, 101, 9);
  const PointView v = c.view();
  REQUIRE(v.size() == 2);
  REQUIRE(v.has_intensity());
  CHECK(v.intensity.type == DataType::uint8);
  CHECK(v.intensity_at(0) == 255.f);
  CHECK(v.intensity_at(1) == 101.f);
  CHECK(v.ring_at(1) == 9);
  PointCloudf f;  // (copy_to_cloud widens the byte to float)
  copy_to_cloud(v, f);
  CHECK(f.intensity == std::vector<float>{255.f, 101.f});
  c.resize(3);
  CHECK(c.intensity.size() == 3);
  CHECK(c.intensity[2] == 0);
}

TEST_CASE("copy_to_cloud into a byte column rounds and saturates, never converts out of range", "[core][point_cloud]") {
  PointCloudf src;
  src.has_intensity = true;
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const std::vector<float> in = {0.f, 101.4f, 101.6f, 255.f, 300.f, -5.f, 1e30f, nan, inf, -inf};
  for (std::size_t i = 0; i < in.size(); ++i) src.push_back(float(i), 0.f, 0.f, in[i]);
  PointCloud<double, std::uint8_t> dst;
  copy_to_cloud(src.view(), dst);
  REQUIRE(dst.size() == in.size());
  CHECK(dst.has_intensity);
  CHECK(dst.intensity == std::vector<std::uint8_t>{0, 101, 102, 255, 255, 0, 255, 0, 255, 0});
  CHECK(dst.x[9] == 9.0);
}
