// PGM / PPM reader and writer (io/pnm.hpp): round trips of every variant, and malformed input
// (truncated, bad magic, huge declared sizes, non-numeric fields, maxval 0) → an error naming the
// source and the cause, never a crash or a huge allocation.
#include <cstdint>
#include <cstdio>
#include <string>

#include <catch2/catch.hpp>

#include "lidarloc/io/pnm.hpp"

using namespace lidarloc;

namespace {

Image pnm_test_image(std::uint32_t w, std::uint32_t h, std::uint32_t ch, std::uint32_t maxval) {
  Image img;
  img.resize(w, h, ch, maxval);
  for (std::size_t i = 0; i < img.samples.size(); ++i) img.samples[i] = std::uint16_t((i * 7919u + 13u) % (maxval + 1u));
  return img;
}

Status pnm_parse_text(const std::string& s, Image& out) { return parse_pnm(s.data(), s.size(), "test.pnm", out); }

}  // namespace

TEST_CASE("pnm: round trip of P2, P3, P5, P6 at 8 and 16 bits", "[io][pnm]") {
  for (const std::uint32_t ch : {1u, 3u})
    for (const std::uint32_t maxval : {1u, 255u, 1000u, 65535u})
      for (const PnmEncoding enc : {PnmEncoding::binary, PnmEncoding::ascii}) {
        const Image a = pnm_test_image(7, 5, ch, maxval);
        const Result<std::string> bytes = format_pnm(a, enc);
        REQUIRE(bytes.ok());
        Image b;
        const Status s = pnm_parse_text(bytes.value(), b);
        INFO("channels " << ch << " maxval " << maxval << " ascii " << (enc == PnmEncoding::ascii));
        REQUIRE(s.ok());
        CHECK(b.width == 7);
        CHECK(b.height == 5);
        CHECK(b.channels == ch);
        CHECK(b.maxval == maxval);
        CHECK(b.samples == a.samples);
      }
}

TEST_CASE("pnm: file round trip and comments", "[io][pnm]") {
  const std::string path = "lidarloc_test_pnm_roundtrip.ppm";
  const Image a = pnm_test_image(32, 24, 3, 255);
  REQUIRE(write_pnm(path, a).ok());
  const Result<Image> b = read_pnm(path);
  std::remove(path.c_str());
  REQUIRE(b.ok());
  CHECK(b.value().samples == a.samples);

  Image c;
  REQUIRE(pnm_parse_text("P2 # grey\n# a comment line\n3 # w\n1\n# maxval next\n9\n0 4 9\n", c).ok());
  CHECK(c.channels == 1);
  CHECK(c.samples == std::vector<std::uint16_t>{0, 4, 9});
  REQUIRE(pnm_parse_text(std::string("P6\n1 1\n255\n\x01\x02\x03", 14), c).ok());
  std::uint8_t rgb[3];
  c.rgb8(0, 0, rgb);
  CHECK(int(rgb[0]) == 1);
  CHECK(int(rgb[2]) == 3);
  // 16-bit big-endian, scaled to 8 bits by rgb8.
  REQUIRE(pnm_parse_text(std::string("P5\n1 1\n65535\n\xff\xff", 15), c).ok());
  CHECK(c.samples[0] == 65535);
  c.rgb8(0, 0, rgb);
  CHECK(int(rgb[0]) == 255);
}

TEST_CASE("pnm: malformed input names the source and the cause", "[io][pnm]") {
  struct Case {
    std::string bytes, cause;
  };
  const Case cases[] = {
      {"", "magic"},
      {"P7\n1 1\n255\n", "magic"},
      {"GIF89a", "magic"},
      {"P6", "missing width"},
      {"P6\n2", "missing height"},
      {"P6\n2 2\n", "missing maxval"},
      {"P6\nx 2 255\n", "non-numeric width"},
      {"P6\n2 2x 255\n", "non-numeric height"},
      {"P6\n2 2 -1\n", "non-numeric maxval"},
      {"P6\n2 2\n0\n", "maxval is 0"},
      {"P6\n0 2\n255\n", "width is 0"},
      {"P6\n2 2\n65536\n", "maxval larger than 65535"},
      {"P6\n99999999999 2\n255\n", "width larger than"},
      {"P6\n65536 65536\n255\n", "truncated"},  // 12 GiB declared: refused before allocating
      {"P3\n65536 65536\n255\n1 2 3", "truncated"},
      {"P6\n2 2\n255\nabc", "truncated"},
      {"P5\n2 1\n65535\n\x01\x02\x03", "truncated"},
      {"P5\n2 1\n255", "whitespace byte"},
      {"P2\n2 1\n9\n3", "truncated"},
      {"P2\n2 1\n9\n3 12\n", "exceeds maxval"},
      {"P2\n2 1\n9\n3 z\n", "non-numeric sample"},
      {"P5\n2 1\n9\n\x03\x0c", "exceeds maxval"},
  };
  for (const Case& c : cases) {
    Image img;
    img.resize(2, 2, 3);
    const Status s = pnm_parse_text(c.bytes, img);
    INFO(c.bytes);
    INFO(s.message());
    CHECK_FALSE(s.ok());
    CHECK(s.message().find("test.pnm: byte ") == 0);
    CHECK(s.message().find(c.cause) != std::string::npos);
    CHECK(img.empty());
    CHECK(img.samples.capacity() < (std::size_t(1) << 20));
  }
  const Result<Image> missing = read_pnm("/nonexistent/lidarloc_no_such.ppm");
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.status().message().find("lidarloc_no_such.ppm") != std::string::npos);
  CHECK_FALSE(format_pnm(Image{}).ok());
}
