#pragma once
// Two's-complement arithmetic that wraps instead of overflowing, as the LASzip items
// compute their differences and predictions (signed overflow is undefined in C++,
// unsigned arithmetic wraps), and the range test of a 64-bit difference that is
// coded as a 32-bit one.
#include <cstdint>

namespace tmls::laz {

inline std::int32_t wrap_add(std::int32_t a, std::int32_t b) {
  return static_cast<std::int32_t>(static_cast<std::uint32_t>(a) + static_cast<std::uint32_t>(b));
}
inline std::int32_t wrap_sub(std::int32_t a, std::int32_t b) {
  return static_cast<std::int32_t>(static_cast<std::uint32_t>(a) - static_cast<std::uint32_t>(b));
}
inline std::int32_t wrap_mul(std::int32_t a, std::int32_t b) {
  return static_cast<std::int32_t>(static_cast<std::uint32_t>(a) * static_cast<std::uint32_t>(b));
}
inline std::int64_t wrap_add64(std::int64_t a, std::int64_t b) {
  return static_cast<std::int64_t>(static_cast<std::uint64_t>(a) + static_cast<std::uint64_t>(b));
}
inline std::int64_t wrap_sub64(std::int64_t a, std::int64_t b) {
  return static_cast<std::int64_t>(static_cast<std::uint64_t>(a) - static_cast<std::uint64_t>(b));
}
// Whether v is representable as an int32.
inline bool fits_i32(std::int64_t v) { return v == static_cast<std::int64_t>(static_cast<std::int32_t>(v)); }

}  // namespace tmls::laz
