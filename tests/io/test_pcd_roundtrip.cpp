// write_pcd → read_pcd round trips: all encodings, float and double clouds, NaN / inf / denormal
// values, organised clouds, empty clouds, optional fields.
#include <cmath>
#include <cstring>
#include <limits>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/io.hpp"
#include "pcd_test_util.hpp"

using namespace lidarloc;

namespace {

constexpr PcdFormat kRoundtripFormats[] = {PcdFormat::ascii, PcdFormat::binary, PcdFormat::binary_compressed};

template <typename T>
bool same_bits(T a, T b) {
  if (std::isnan(a) && std::isnan(b)) return true;  // NaN payloads may differ through text
  return std::memcmp(&a, &b, sizeof a) == 0;
}

template <typename Scalar>
PointCloud<Scalar> random_cloud(std::size_t n, std::uint64_t seed, bool with_specials) {
  Rng rng(seed);
  PointCloud<Scalar> c;
  c.has_intensity = c.has_ring = c.has_time = true;
  for (std::size_t i = 0; i < n; ++i) {
    // (named draws: a call's argument order is unspecified; this is the order g++ used)
    const double t = 1.7e9 + rng.uniform(0, 0.1);
    const auto ring = std::uint16_t(rng.uniform_index(64));
    const auto intensity = float(rng.uniform(0, 255));
    const double z = rng.uniform(-3, 10), y = rng.uniform(-80, 80), x = rng.uniform(-80, 80);
    c.push_back(Scalar(x), Scalar(y), Scalar(z), intensity, ring, t);
  }
  if (with_specials && n >= 8) {
    const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
    c.x[0] = c.y[0] = c.z[0] = nan;
    c.x[1] = std::numeric_limits<Scalar>::infinity();
    c.y[1] = -std::numeric_limits<Scalar>::infinity();
    c.z[2] = std::numeric_limits<Scalar>::denorm_min();
    c.x[3] = std::numeric_limits<Scalar>::max();
    c.y[3] = std::numeric_limits<Scalar>::lowest();
    c.z[3] = Scalar(-0.0);
    c.intensity[4] = std::numeric_limits<float>::quiet_NaN();
    c.ring[5] = 65535;
    c.time[6] = std::numeric_limits<double>::denorm_min();
    c.x[7] = Scalar(0.1);
  }
  return c;
}

template <typename A, typename B>
void require_same(const PointCloud<A>& a, const PointCloud<B>& b) {
  REQUIRE(a.size() == b.size());
  REQUIRE(a.has_intensity == b.has_intensity);
  REQUIRE(a.has_ring == b.has_ring);
  REQUIRE(a.has_time == b.has_time);
  std::size_t bad = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    bool ok = same_bits<A>(a.x[i], A(b.x[i])) && same_bits<A>(a.y[i], A(b.y[i])) && same_bits<A>(a.z[i], A(b.z[i]));
    if (a.has_intensity) ok = ok && same_bits(a.intensity[i], b.intensity[i]);
    if (a.has_ring) ok = ok && a.ring[i] == b.ring[i];
    if (a.has_time) ok = ok && same_bits(a.time[i], b.time[i]);
    if (!ok && bad++ < 5) FAIL_CHECK("point " << i << " differs");
  }
  REQUIRE(bad == 0);
}

}  // namespace

TEMPLATE_TEST_CASE("PCD round trip keeps every value bit for bit", "[io][pcd]", float, double) {
  const auto cloud = random_cloud<TestType>(500, 7, true);
  for (PcdFormat fmt : kRoundtripFormats) {
    INFO("format " << to_string(fmt));
    std::string bytes;
    REQUIRE(write_pcd_to_memory(bytes, cloud.view(), fmt).ok());
    PcdReader reader;
    PointCloud<TestType> back;
    const Status s = reader.read_from_memory(bytes.data(), bytes.size(), "rt.pcd", back);
    REQUIRE(s.ok());
    require_same(cloud, back);
    CHECK(back.width == 0);
    CHECK(back.height == 1);
    CHECK(reader.header().format == fmt);
    CHECK(reader.header().points == 500);
    // double clouds are written as F8, float clouds as F4
    CHECK(reader.header().fields[0].size == sizeof(TestType));
  }
}

TEST_CASE("binary_compressed output is smaller than binary for structured data", "[io][pcd]") {
  PointCloudf c;
  c.has_intensity = c.has_ring = true;
  for (int i = 0; i < 2000; ++i) c.push_back(float(i % 50) * 0.1f, 0.f, 1.5f, 10.f, std::uint16_t(i % 16));
  std::string bin, comp;
  REQUIRE(write_pcd_to_memory(bin, c.view(), PcdFormat::binary).ok());
  REQUIRE(write_pcd_to_memory(comp, c.view(), PcdFormat::binary_compressed).ok());
  CHECK(comp.size() * 4 < bin.size());
  auto back = read_pcd_from_memory(comp.data(), comp.size());
  REQUIRE(back.ok());
  require_same(c, *back);
}

TEST_CASE("organised cloud keeps width, height and NaN points in place", "[io][pcd]") {
  PointCloudf c;
  c.has_intensity = true;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 4; ++k) {
      const bool missing = (r * 4 + k) % 5 == 0;
      c.push_back(missing ? nan : float(k), missing ? nan : float(r), missing ? nan : 1.f, float(r * 4 + k));
    }
  c.width = 4;
  c.height = 3;
  test::TempDir dir;
  for (PcdFormat fmt : kRoundtripFormats) {
    INFO("format " << to_string(fmt));
    const std::string path = dir.file(std::string("organised_") + to_string(fmt) + ".pcd");
    REQUIRE(write_pcd(path, c, fmt).ok());
    auto back = read_pcd(path);
    REQUIRE(back.ok());
    CHECK(back->width == 4);
    CHECK(back->height == 3);
    require_same(c, *back);
    for (std::size_t i = 0; i < back->size(); ++i) CHECK(std::isnan(back->x[i]) == (i % 5 == 0));
    auto header = read_pcd_header(path);
    REQUIRE(header.ok());
    CHECK(header->organised());
    CHECK(header->width == 4);
    CHECK(header->height == 3);
  }
}

TEST_CASE("write_pcd organises a view through PcdWriteParams and checks its size", "[io][pcd]") {
  const auto c = random_cloud<float>(12, 3, false);
  std::string bytes;
  PcdWriteParams p;
  p.width = 6;
  p.height = 2;
  REQUIRE(write_pcd_to_memory(bytes, c.view(), PcdFormat::binary, p).ok());
  auto back = read_pcd_from_memory(bytes.data(), bytes.size());
  REQUIRE(back.ok());
  CHECK(back->width == 6);
  CHECK(back->height == 2);
  p.width = 5;  // 5 × 2 ≠ 12
  const Status s = write_pcd_to_memory(bytes, c.view(), PcdFormat::binary, p);
  CHECK(s.code() == ErrorCode::invalid_argument);
  CHECK_THAT(s.message(), Catch::Contains("12 points"));
  PcdWriteParams bad;
  bad.height = 0;
  CHECK(validate(bad).code() == ErrorCode::invalid_argument);
  CHECK_THAT(validate(bad).message(), Catch::Contains("height"));
  bad.height = 2;  // width 0 means unorganised: height must be 1
  CHECK(bad.invalid_reason() != nullptr);
}

TEST_CASE("empty clouds round-trip in every format", "[io][pcd]") {
  const PointCloudf empty;
  for (PcdFormat fmt : kRoundtripFormats) {
    INFO("format " << to_string(fmt));
    std::string bytes;
    REQUIRE(write_pcd_to_memory(bytes, empty.view(), fmt).ok());
    auto back = read_pcd_from_memory(bytes.data(), bytes.size(), "empty.pcd");
    REQUIRE(back.ok());
    CHECK(back->empty());
    CHECK_FALSE(back->has_intensity);
  }
}

TEST_CASE("only the optional fields the view has are written, and write flags drop them", "[io][pcd]") {
  struct P {
    float x, y, z;
  };
  const P pts[3] = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}};
  const PointView v = make_point_view(pts, 3);
  std::string bytes;
  REQUIRE(write_pcd_to_memory(bytes, v, PcdFormat::ascii).ok());
  CHECK_THAT(bytes, Catch::Contains("FIELDS x y z\n"));
  CHECK_THAT(bytes, Catch::Contains("\n1 2 3\n4 5 6\n7 8 9\n"));
  auto back = read_pcd_from_memory(bytes.data(), bytes.size());
  REQUIRE(back.ok());
  CHECK_FALSE(back->has_intensity);
  CHECK_FALSE(back->has_ring);
  CHECK_FALSE(back->has_time);
  CHECK(back->point(2) == Eigen::Vector3f(7, 8, 9));

  const auto full = random_cloud<float>(4, 1, false);
  PcdWriteParams p;
  p.write_ring = false;
  p.write_time = false;
  REQUIRE(write_pcd_to_memory(bytes, full.view(), PcdFormat::binary, p).ok());
  CHECK_THAT(bytes, Catch::Contains("FIELDS x y z intensity\n"));
}

TEST_CASE("a view over foreign structs with uint8 intensity is written as F4", "[io][pcd]") {
  struct P {
    double x, y, z;
    std::uint8_t intensity;
    std::uint32_t ring;
  };
  const P pts[2] = {{1.25, 2.5, -3, 200, 70000}, {0, 0, 0, 7, 3}};
  std::string bytes;
  REQUIRE(write_pcd_to_memory(bytes, make_point_view(pts, 2), PcdFormat::binary).ok());
  CHECK_THAT(bytes, Catch::Contains("SIZE 8 8 8 4 2\nTYPE F F F F U\n"));
  PcdReader reader;
  PointCloudd back;
  REQUIRE(reader.read_from_memory(bytes.data(), bytes.size(), "s.pcd", back).ok());
  CHECK(back.x[0] == 1.25);
  CHECK(back.intensity[0] == 200.f);
  CHECK(back.ring[0] == 65535);  // saturated to uint16
  CHECK(back.ring[1] == 3);
}

TEST_CASE("VIEWPOINT is written and parsed", "[io][pcd]") {
  const auto c = random_cloud<float>(3, 2, false);
  PcdWriteParams p;
  p.viewpoint = {1.5, -2, 0.25, 0.5, 0.5, -0.5, 0.5};
  std::string bytes;
  REQUIRE(write_pcd_to_memory(bytes, c.view(), PcdFormat::binary_compressed, p).ok());
  auto h = parse_pcd_header(bytes.data(), bytes.size(), "vp.pcd");
  REQUIRE(h.ok());
  CHECK(h->viewpoint.tx == 1.5);
  CHECK(h->viewpoint.ty == -2);
  CHECK(h->viewpoint.tz == 0.25);
  CHECK(h->viewpoint.qw == 0.5);
  CHECK(h->viewpoint.qz == 0.5);
  CHECK(h->version == "0.7");
  CHECK(h->format == PcdFormat::binary_compressed);
  REQUIRE(h->fields.size() == 6);
  CHECK(h->point_size == 4 * 4 + 2 + 8);
  CHECK(h->fields[4].name == "ring");
  CHECK(h->fields[4].offset == 16);
  CHECK(h->find("time") == &h->fields[5]);
  CHECK(h->find("rgb") == nullptr);
}

TEST_CASE("a reused PcdReader reads frames of changing layout and size correctly", "[io][pcd]") {
  PcdReader reader;
  PointCloudf cloud;
  for (int round = 0; round < 3; ++round) {
    for (std::size_t n : {50u, 10u, 80u}) {
      for (PcdFormat fmt : kRoundtripFormats) {
        auto c = random_cloud<float>(n, n + round, round == 1);
        if (n == 10) c.has_time = false, c.time.clear();
        std::string bytes;
        REQUIRE(write_pcd_to_memory(bytes, c.view(), fmt).ok());
        REQUIRE(reader.read_from_memory(bytes.data(), bytes.size(), "f.pcd", cloud).ok());
        require_same(c, cloud);
      }
    }
  }
}

TEST_CASE("writing to an impossible path names it", "[io][pcd]") {
  const PointCloudf c;
  const Status s = write_pcd("/nonexistent_dir_lidarloc/x.pcd", c.view());
  CHECK(s.code() == ErrorCode::io_error);
  CHECK_THAT(s.message(), Catch::Contains("/nonexistent_dir_lidarloc/x.pcd"));
}

TEST_CASE("fuzzer regressions: empty clouds with an organised header", "[io][pcd]") {
  // Found by fuzz_pcd: WIDTH 0 HEIGHT 2 POINTS 0 gave an "organised" empty cloud that the writer
  // then refused. An empty cloud is unorganised.
  const std::string in = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 0\nHEIGHT 2\nPOINTS 0\nDATA binary\n";
  auto c = read_pcd_from_memory(in.data(), in.size());
  REQUIRE(c.ok());
  CHECK(c->empty());
  CHECK(c->width == 0);
  CHECK(c->height == 1);
  std::string bytes;
  CHECK(write_pcd_to_memory(bytes, c->view()).ok());
}
