#include "tmls/report/png_image.hpp"

#include <zlib.h>

#include <limits>
#include <stdexcept>
#include <vector>

namespace tmls::report {
namespace {

// deflate's level 4: on the lining images of paper-260m (64 grey levels, little
// repetition), 2 ms instead of 8 ms an image at the default level 6, for a file
// 7 to 10 % larger.
constexpr int kDeflateLevel = 4;

void put_u32(std::string& out, std::uint32_t v) {
  out += static_cast<char>((v >> 24) & 0xff);
  out += static_cast<char>((v >> 16) & 0xff);
  out += static_cast<char>((v >> 8) & 0xff);
  out += static_cast<char>(v & 0xff);
}

// Length, type, data, CRC-32 of type and data (PNG section 5.3).
void put_chunk(std::string& out, const char (&type)[5], std::string_view data) {
  put_u32(out, static_cast<std::uint32_t>(data.size()));
  const std::size_t type_at = out.size();
  out.append(type, 4);
  out.append(data);
  uLong crc = crc32(0L, Z_NULL, 0);
  crc = crc32(crc, reinterpret_cast<const Bytef*>(out.data() + type_at), static_cast<uInt>(4 + data.size()));
  put_u32(out, static_cast<std::uint32_t>(crc));
}

}  // namespace

std::string encode_png_palette(int width, int height, std::span<const std::uint8_t> index,
                               std::span<const Rgb8> palette) {
  if (width <= 0 || height <= 0 || palette.empty() || palette.size() > 256 ||
      index.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
    throw std::invalid_argument("encode_png_palette: sizes do not fit");
  }
  // Rows with their filter byte (0: none); the indices repeat along a row, which
  // deflate handles well without a predictor.
  const std::size_t row_bytes = static_cast<std::size_t>(width) + 1;
  std::vector<Bytef> raw(row_bytes * static_cast<std::size_t>(height));
  for (int j = 0; j < height; ++j) {
    Bytef* row = raw.data() + static_cast<std::size_t>(j) * row_bytes;
    row[0] = 0;
    for (int i = 0; i < width; ++i) {
      const std::uint8_t k = index[static_cast<std::size_t>(j) * static_cast<std::size_t>(width) + static_cast<std::size_t>(i)];
      if (k >= palette.size()) throw std::invalid_argument("encode_png_palette: index outside the palette");
      row[1 + i] = k;
    }
  }
  if (raw.size() > std::numeric_limits<uLong>::max() / 2) throw std::invalid_argument("encode_png_palette: too large");
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::string packed(packed_size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(packed.data()), &packed_size, raw.data(), static_cast<uLong>(raw.size()),
                kDeflateLevel) != Z_OK) {
    throw std::runtime_error("encode_png_palette: zlib failed");
  }
  packed.resize(packed_size);

  std::string out("\x89PNG\r\n\x1a\n", 8);
  std::string header;
  put_u32(header, static_cast<std::uint32_t>(width));
  put_u32(header, static_cast<std::uint32_t>(height));
  header += '\x08';  // bit depth
  header += '\x03';  // colour type: palette
  header += '\0';    // compression: deflate
  header += '\0';    // filter method 0
  header += '\0';    // no interlace
  put_chunk(out, "IHDR", header);
  std::string colours;
  for (const Rgb8& c : palette) {
    colours += static_cast<char>(c.r);
    colours += static_cast<char>(c.g);
    colours += static_cast<char>(c.b);
  }
  put_chunk(out, "PLTE", colours);
  put_chunk(out, "IDAT", packed);
  put_chunk(out, "IEND", {});
  return out;
}

std::string base64_encode(std::string_view bytes) {
  static constexpr char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const std::uint32_t v = (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i])) << 16) |
                            (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i + 1])) << 8) |
                            static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i + 2]));
    out += kDigits[(v >> 18) & 63];
    out += kDigits[(v >> 12) & 63];
    out += kDigits[(v >> 6) & 63];
    out += kDigits[v & 63];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    std::uint32_t v = static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i])) << 16;
    if (rest == 2) v |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i + 1])) << 8;
    out += kDigits[(v >> 18) & 63];
    out += kDigits[(v >> 12) & 63];
    out += rest == 2 ? kDigits[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

}  // namespace tmls::report
