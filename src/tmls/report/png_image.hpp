#pragma once
// PNG images of the report's rasters (the lining and the cross-sections), encoded here
// rather than by gnuplot: gnuplot then draws only the axes around a stand-in image,
// whose picture is swapped for this one in the SVG (figures.hpp, FigureScript::images).
// PNG: ISO/IEC 15948 (W3C PNG 2nd edition), colour type 3 (palette), bit depth 8,
// filter type 0 per row, one zlib stream in one IDAT chunk.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace tmls::report {

struct Rgb8 {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb8&) const = default;
};

// `index`: width x height palette indices, row-major, the top row first; every index
// must be < palette.size() <= 256. The same pixels give the same bytes.
// Throws std::invalid_argument on sizes that do not fit.
std::string encode_png_palette(int width, int height, std::span<const std::uint8_t> index,
                               std::span<const Rgb8> palette);

// RFC 4648 base64 (with padding), as in a data: URL.
std::string base64_encode(std::string_view bytes);

}  // namespace tmls::report
