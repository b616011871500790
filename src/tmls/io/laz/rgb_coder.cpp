// LASzip colour coding (rgb_coder.hpp).
#include "tmls/io/laz/rgb_coder.hpp"

#include <algorithm>
#include <cstring>

namespace tmls::laz {
namespace {

constexpr int lo(std::uint16_t v) { return v & 0xFF; }
constexpr int hi(std::uint16_t v) { return v >> 8; }
constexpr int clamp_u8(int v) { return std::clamp(v, 0, 255); }

}  // namespace

void encode_rgb(ArithmeticEncoder& enc, RgbModels& m, const Rgb& last, const Rgb& rgb) {
  const auto [r, g, b] = rgb;
  const unsigned sym = ((lo(last[0]) != lo(r)) << 0) | ((hi(last[0]) != hi(r)) << 1) | ((lo(last[1]) != lo(g)) << 2) |
                       ((hi(last[1]) != hi(g)) << 3) | ((lo(last[2]) != lo(b)) << 4) | ((hi(last[2]) != hi(b)) << 5) |
                       ((r != g || r != b) << 6);
  enc.encode_symbol(m.byte_used, sym);
  int diff_l = 0, diff_h = 0;
  if (sym & 1) {
    diff_l = lo(r) - lo(last[0]);
    enc.encode_symbol(m.red_low, static_cast<std::uint8_t>(diff_l));
  }
  if (sym & 2) {
    diff_h = hi(r) - hi(last[0]);
    enc.encode_symbol(m.red_high, static_cast<std::uint8_t>(diff_h));
  }
  if (!(sym & (1 << 6))) return;
  if (sym & (1 << 2)) enc.encode_symbol(m.green_low, static_cast<std::uint8_t>(lo(g) - clamp_u8(diff_l + lo(last[1]))));
  if (sym & (1 << 4)) {
    diff_l = (diff_l + lo(g) - lo(last[1])) / 2;
    enc.encode_symbol(m.blue_low, static_cast<std::uint8_t>(lo(b) - clamp_u8(diff_l + lo(last[2]))));
  }
  if (sym & (1 << 3)) enc.encode_symbol(m.green_high, static_cast<std::uint8_t>(hi(g) - clamp_u8(diff_h + hi(last[1]))));
  if (sym & (1 << 5)) {
    diff_h = (diff_h + hi(g) - hi(last[1])) / 2;
    enc.encode_symbol(m.blue_high, static_cast<std::uint8_t>(hi(b) - clamp_u8(diff_h + hi(last[2]))));
  }
}

Rgb decode_rgb(ArithmeticDecoder& dec, RgbModels& m, const Rgb& last) {
  const unsigned sym = dec.decode_symbol(m.byte_used);
  auto add = [](unsigned corr, int base) { return static_cast<std::uint16_t>(static_cast<std::uint8_t>(corr + base)); };
  Rgb v{};
  v[0] = (sym & 1) ? add(dec.decode_symbol(m.red_low), lo(last[0])) : static_cast<std::uint16_t>(last[0] & 0x00FF);
  v[0] |= (sym & 2) ? static_cast<std::uint16_t>(add(dec.decode_symbol(m.red_high), hi(last[0])) << 8)
                    : static_cast<std::uint16_t>(last[0] & 0xFF00);
  if (!(sym & (1 << 6))) {
    v[1] = v[2] = v[0];
    return v;
  }
  int diff = lo(v[0]) - lo(last[0]);
  v[1] = (sym & (1 << 2)) ? add(dec.decode_symbol(m.green_low), clamp_u8(diff + lo(last[1])))
                          : static_cast<std::uint16_t>(last[1] & 0x00FF);
  if (sym & (1 << 4)) {
    const unsigned corr = dec.decode_symbol(m.blue_low);
    diff = (diff + lo(v[1]) - lo(last[1])) / 2;
    v[2] = add(corr, clamp_u8(diff + lo(last[2])));
  } else {
    v[2] = static_cast<std::uint16_t>(last[2] & 0x00FF);
  }
  diff = hi(v[0]) - hi(last[0]);
  if (sym & (1 << 3)) {
    v[1] |= static_cast<std::uint16_t>(add(dec.decode_symbol(m.green_high), clamp_u8(diff + hi(last[1]))) << 8);
  } else {
    v[1] |= static_cast<std::uint16_t>(last[1] & 0xFF00);
  }
  if (sym & (1 << 5)) {
    const unsigned corr = dec.decode_symbol(m.blue_high);
    diff = (diff + hi(v[1]) - hi(last[1])) / 2;
    v[2] |= static_cast<std::uint16_t>(add(corr, clamp_u8(diff + hi(last[2]))) << 8);
  } else {
    v[2] |= static_cast<std::uint16_t>(last[2] & 0xFF00);
  }
  return v;
}

Rgb unpack_rgb(const std::uint8_t* p) {
  Rgb v;
  std::memcpy(v.data(), p, 6);
  return v;
}
void pack_rgb(const Rgb& rgb, std::uint8_t* p) { std::memcpy(p, rgb.data(), 6); }

}  // namespace tmls::laz
