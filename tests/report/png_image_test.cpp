// The report's PNG encoder and the swap of gnuplot's pictures for its images.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstdint>
#include <string>
#include <vector>

#include "tmls/report/gnuplot.hpp"
#include "tmls/report/png_image.hpp"

using namespace tmls::report;

namespace {

std::uint32_t be32(const std::string& s, std::size_t at) {
  return (static_cast<std::uint32_t>(static_cast<unsigned char>(s[at])) << 24) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 1])) << 16) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 2])) << 8) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 3]));
}

struct Chunk {
  std::string type, data;
};

// The chunks of a PNG file, each CRC checked (PNG 5.3).
std::vector<Chunk> png_chunks(const std::string& png) {
  std::vector<Chunk> out;
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  std::size_t at = 8;
  while (at + 12 <= png.size()) {
    const std::uint32_t n = be32(png, at);
    Chunk c{png.substr(at + 4, 4), png.substr(at + 8, n)};
    const uLong crc = crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(png.data() + at + 4), 4 + n);
    EXPECT_EQ(be32(png, at + 8 + n), static_cast<std::uint32_t>(crc)) << c.type;
    out.push_back(std::move(c));
    at += 12 + n;
  }
  EXPECT_EQ(at, png.size());
  return out;
}

}  // namespace

TEST(ReportPng, PaletteImageDecodesToItsPixels) {
  const int width = 5, height = 3;
  std::vector<std::uint8_t> index;
  for (int k = 0; k < width * height; ++k) index.push_back(static_cast<std::uint8_t>(k % 3));
  const std::vector<Rgb8> palette = {{219, 228, 238}, {0, 0, 0}, {255, 128, 7}};
  const std::string png = encode_png_palette(width, height, index, palette);
  const auto chunks = png_chunks(png);
  ASSERT_EQ(chunks.size(), 4u);
  EXPECT_EQ(chunks[0].type, "IHDR");
  EXPECT_EQ(be32(chunks[0].data, 0), 5u);
  EXPECT_EQ(be32(chunks[0].data, 4), 3u);
  EXPECT_EQ(chunks[0].data.substr(8), std::string("\x08\x03\x00\x00\x00", 5));  // 8 bit, palette
  EXPECT_EQ(chunks[1].type, "PLTE");
  EXPECT_EQ(chunks[1].data, std::string("\xdb\xe4\xee\x00\x00\x00\xff\x80\x07", 9));
  EXPECT_EQ(chunks[2].type, "IDAT");
  EXPECT_EQ(chunks[3].type, "IEND");
  std::string raw(static_cast<std::size_t>((width + 1) * height), '\0');
  uLongf raw_size = raw.size();
  ASSERT_EQ(uncompress(reinterpret_cast<Bytef*>(raw.data()), &raw_size,
                       reinterpret_cast<const Bytef*>(chunks[2].data.data()), chunks[2].data.size()),
            Z_OK);
  ASSERT_EQ(raw_size, raw.size());
  for (int j = 0; j < height; ++j) {
    EXPECT_EQ(raw[static_cast<std::size_t>(j * (width + 1))], '\0') << "filter type 0, row " << j;
    for (int i = 0; i < width; ++i) {
      EXPECT_EQ(static_cast<std::uint8_t>(raw[static_cast<std::size_t>(j * (width + 1) + 1 + i)]),
                index[static_cast<std::size_t>(j * width + i)]);
    }
  }
  EXPECT_EQ(encode_png_palette(width, height, index, palette), png);  // the same bytes again
  EXPECT_THROW(encode_png_palette(width, height + 1, index, palette), std::invalid_argument);
  index[4] = 3;
  EXPECT_THROW(encode_png_palette(width, height, index, palette), std::invalid_argument);
}

TEST(ReportPng, Base64AsRfc4648) {
  EXPECT_EQ(base64_encode(""), "");
  EXPECT_EQ(base64_encode("f"), "Zg==");
  EXPECT_EQ(base64_encode("fo"), "Zm8=");
  EXPECT_EQ(base64_encode("foo"), "Zm9v");
  EXPECT_EQ(base64_encode("foob"), "Zm9vYg==");
  EXPECT_EQ(base64_encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(base64_encode("foobar"), "Zm9vYmFy");
  EXPECT_EQ(base64_encode(std::string("\xff\xfe\x00", 3)), "//4A");
}

TEST(ReportPng, SubstitutesThePicturesInOrderAndKeepsThePlaces) {
  const std::string svg =
      "<svg><image x='1.5' width='9' xlink:href='data:image/png;base64,AAAA'/><g/>"
      "<image x='2' xlink:href=\"data:image/png;base64,BBBB\"/></svg>";
  std::string error;
  EXPECT_EQ(substitute_svg_images(svg, {"foo", "f"}, &error),
            "<svg><image x='1.5' width='9' xlink:href='data:image/png;base64,Zm9v'/><g/>"
            "<image x='2' xlink:href=\"data:image/png;base64,Zg==\"/></svg>");
  EXPECT_EQ(substitute_svg_images(svg, {"foo"}, &error), "");
  EXPECT_NE(error.find("2 image(s) where 1"), std::string::npos) << error;
  EXPECT_EQ(substitute_svg_images("<svg/>", {}, &error), "<svg/>");
}
