// Symbol decoding of the LASzip range coder (arithmetic_decoder.hpp).
#include "tmls/io/laz/arithmetic_decoder.hpp"

#include <algorithm>

namespace tmls::laz {

std::uint32_t ArithmeticDecoder::decode_symbol(SymbolModel& m) {
  std::uint32_t s, x, y = length_;
  length_ >>= SymbolModel::kLengthShift;
  const std::uint32_t* dist = m.distribution();
  const std::uint32_t* table = m.table();
  const std::uint32_t last = m.symbols() - 1;
  if (m.table_size != 0) {
    // The table narrows the search to a few symbols; a damaged stream can give a
    // quotient past the table, which is clamped (the result is then garbage, not UB).
    const std::uint32_t dv = value_ / length_;
    const std::uint32_t t = std::min(dv >> m.table_shift, m.table_size);
    s = table[t];
    std::uint32_t n = table[t + 1] + 1;
    while (n > s + 1) {
      const std::uint32_t k = (s + n) >> 1;
      if (dist[k] > dv) n = k;
      else s = k;
    }
    x = dist[s] * length_;
    if (s != last) y = dist[s + 1] * length_;
  } else {
    // Bisection on the scaled distribution.
    x = s = 0;
    std::uint32_t n = m.symbols();
    std::uint32_t k = n >> 1;
    do {
      const std::uint32_t z = length_ * dist[k];
      if (z > value_) {
        n = k;
        y = z;
      } else {
        s = k;
        x = z;
      }
    } while ((k = (s + n) >> 1) != s);
  }
  value_ -= x;
  length_ = y - x;
  if (length_ < kMinLength) renormalize();
  m.count(s);
  return s;
}

}  // namespace tmls::laz
