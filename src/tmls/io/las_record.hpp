#pragma once
// One point data record of format 6 (LAS 1.4 R15 table 13), the record every cloud
// TMLS writes uses (docs/formats.md#las): the LAS and LAZ tiles (las.cpp) and the COPC
// file (copc/copc_writer.cpp) pack it here, so they store a point the same way.
#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>

#include "tmls/io/byte_order.hpp"
#include "tmls/io/las.hpp"

namespace tmls::las_record {

constexpr std::size_t kFormat6Length = 30;   // bytes; the chainage double follows when present
constexpr double kScanAngleUnitDeg = 0.006;  // formats 6-10

// Round half to even without a libm call (nearbyint is a call at the x86-64 baseline,
// which has no roundsd). Exact for |v| < 2^51; larger values stay out of the int32
// range and NaN stays NaN, so a range check after it still catches them.
constexpr double kRoundMagic = 6755399441055744.0;  // 1.5 * 2^52
inline double round_even(double v) { return (v + kRoundMagic) - kRoundMagic; }

// A return number or number of returns as stored: within 1-15, the four bits R15
// gives each (0 counts as 1).
inline constexpr std::array<std::uint8_t, 256> kStoredReturn = [] {
  std::array<std::uint8_t, 256> t{};
  for (unsigned v = 0; v < 256; ++v) t[v] = static_cast<std::uint8_t>(std::clamp<unsigned>(v, 1, 15));
  return t;
}();

// The record of `p` at `out` (30 bytes, and the chainage double after them when
// `Chainage`), its coordinates already quantised to x, y, z. The return number and
// the number of returns are stored within 1-15; the stored return number is returned
// (for the header's points by return).
template <bool Chainage>
inline unsigned pack_format6(const LasPoint& p, std::int32_t x, std::int32_t y, std::int32_t z, std::uint8_t* out) {
  using bytes::put;
  const unsigned rn = kStoredReturn[p.return_number];
  const unsigned nr = kStoredReturn[p.number_of_returns];
  // The angle in units as M + k (round_even's first step), clamped to +-30000 units;
  // k is its low 16 bits (two's complement).
  const double angle = std::clamp(static_cast<double>(p.scan_angle_deg) * (1.0 / kScanAngleUnitDeg) + kRoundMagic,
                                  kRoundMagic - 30000.0, kRoundMagic + 30000.0);
  put<std::int32_t>(out + 0, x);
  put<std::int32_t>(out + 4, y);
  put<std::int32_t>(out + 8, z);
  put<std::uint16_t>(out + 12, p.intensity);
  out[14] = static_cast<std::uint8_t>(rn | (nr << 4));
  out[15] = 0;  // classification flags, scanner channel, scan direction, edge
  out[16] = p.classification;
  out[17] = p.user_data;
  put<std::int16_t>(out + 18, static_cast<std::int16_t>(std::bit_cast<std::uint64_t>(angle)));
  put<std::uint16_t>(out + 20, p.point_source_id);
  put<double>(out + 22, p.gps_time);
  if constexpr (Chainage) put<double>(out + kFormat6Length, p.chainage_m);
  return rn;
}

// The same for a record of `record_length` bytes: 30, or 38 with the chainage.
inline unsigned pack_format6(const LasPoint& p, std::int32_t x, std::int32_t y, std::int32_t z,
                             std::size_t record_length, std::uint8_t* out) {
  return record_length > kFormat6Length ? pack_format6<true>(p, x, y, z, out) : pack_format6<false>(p, x, y, z, out);
}

}  // namespace tmls::las_record
