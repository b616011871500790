#pragma once
// LASzip colour coding shared by RGB12 (v2) and RGB14 (v3): a 7-bit symbol says which
// bytes of red, green and blue changed and whether green and blue differ from red;
// each changed byte is its difference from the last, green and blue predicted from
// the change of red (docs/formats.md#laz).
#include <array>
#include <cstdint>

#include "tmls/io/laz/arithmetic_decoder.hpp"
#include "tmls/io/laz/arithmetic_encoder.hpp"

namespace tmls::laz {

using Rgb = std::array<std::uint16_t, 3>;

struct RgbModels {
  explicit RgbModels(bool decoder)
      : byte_used(128, decoder), red_low(256, decoder), red_high(256, decoder), green_low(256, decoder),
        green_high(256, decoder), blue_low(256, decoder), blue_high(256, decoder) {}
  SymbolModel byte_used, red_low, red_high, green_low, green_high, blue_low, blue_high;
};

void encode_rgb(ArithmeticEncoder& enc, RgbModels& m, const Rgb& last, const Rgb& rgb);
Rgb decode_rgb(ArithmeticDecoder& dec, RgbModels& m, const Rgb& last);

Rgb unpack_rgb(const std::uint8_t* p);
void pack_rgb(const Rgb& rgb, std::uint8_t* p);

}  // namespace tmls::laz
