#pragma once
// Fixed-point decimal text of a double for the CSV writers (trajectory.csv and the
// diagnostics, docs/formats.md): the same characters as fmt's "{:.Nf}" / printf's
// "%.Nf" (correctly rounded, "-" kept on a negative value that rounds to zero, "nan",
// "inf"), at a few nanoseconds a number instead of the general formatter's tens.
//
// The value is scaled by 10^N and rounded to an integer; the product's own rounding
// error is at most half an ulp, so the result can differ from the correctly rounded
// one only when the scaled value lies within a few ulps of a half: those rare cases,
// and values too large for an exact integer, go to fmt.
#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <string>

namespace tmls {

namespace detail {

inline constexpr double kPow10[] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9};

// "00" to "99": two digits per division.
inline constexpr char kDigitPairs[201] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

inline constexpr std::uint64_t kPow10Int[] = {1ull,
                                              10ull,
                                              100ull,
                                              1000ull,
                                              10000ull,
                                              100000ull,
                                              1000000ull,
                                              10000000ull,
                                              100000000ull,
                                              1000000000ull,
                                              10000000000ull,
                                              100000000000ull,
                                              1000000000000ull,
                                              10000000000000ull,
                                              100000000000000ull,
                                              1000000000000000ull,
                                              10000000000000000ull,
                                              100000000000000000ull,
                                              1000000000000000000ull,
                                              10000000000000000000ull};

// How many decimal digits v has (1 for 0): log10 from the bit length (1233 / 4096 is
// just above log10(2)), corrected by one comparison (v | 1 makes 0 count as 1; the
// powers of ten above 1 are even, so it changes no other count).
inline int decimal_digits(std::uint64_t v) {
  const std::uint64_t odd = v | 1;
  const int guess = static_cast<int>((std::bit_width(odd) * 1233) >> 12);
  return guess + (odd >= kPow10Int[guess] ? 1 : 0);
}

// The digits of v (below 100 * 2^32 when T is 32 bits) back from end, two at a time.
template <typename T>
inline void write_digits_back(char* end, T v) {
  char* p = end;
  while (v >= 100) {
    const std::size_t pair = static_cast<std::size_t>(v % 100) * 2;
    v /= 100;
    p -= 2;
    std::memcpy(p, kDigitPairs + pair, 2);
  }
  if (v >= 10) {
    std::memcpy(p - 2, kDigitPairs + static_cast<std::size_t>(v) * 2, 2);
  } else {
    p[-1] = static_cast<char>('0' + v);
  }
}

// Decimal digits of v at out (no sign), written from the last digit back straight
// into place; in 32-bit arithmetic (cheaper products) when v fits.
inline char* write_uint(char* out, std::uint64_t v) {
  char* const end = out + decimal_digits(v);
  if (v <= 0xffffffffu) {
    write_digits_back(end, static_cast<std::uint32_t>(v));
  } else {
    write_digits_back(end, v);
  }
  return end;
}

// Exactly D digits of f (< 10^D, D <= 9, so 32 bits hold it) at out, leading zeros kept.
template <int D>
inline void write_fraction(char* out, std::uint32_t f) {
  int k = D;
  while (k >= 2) {
    k -= 2;
    std::memcpy(out + k, kDigitPairs + static_cast<std::size_t>(f % 100) * 2, 2);
    f /= 100;
  }
  if (k == 1) out[0] = static_cast<char>('0' + f);
}

}  // namespace detail

// Writes `value` with D (0..9) digits after the point at `out` (room for at least 32
// characters) and returns the end; nullptr (nothing written) when the fast path
// cannot decide and fmt must. D is a constant so that the divisions become products.
template <int D>
char* write_fixed(char* out, double value) {
  static_assert(D >= 0 && D <= 9);
  const double scaled = std::fabs(value) * detail::kPow10[D];
  constexpr double kExact = 4503599627370496.0;  // 2^52: integers and halves exact below
  if (!(scaled < kExact)) return nullptr;         // NaN, inf, huge
  // The integer part by truncation, which is the floor of a non-negative value below
  // 2^52 (std::floor is a library call on the baseline x86-64 target).
  const std::uint64_t whole = static_cast<std::uint64_t>(scaled);
  const double frac = scaled - static_cast<double>(whole);
  // 4 ulps of margin around the half (the product is within half an ulp of exact).
  if (std::fabs(frac - 0.5) <= 4.0 * 2.220446049250313e-16 * scaled) return nullptr;
  const std::uint64_t r = whole + (frac > 0.5 ? 1 : 0);
  *out = '-';
  out += std::signbit(value) ? 1 : 0;
  constexpr std::uint64_t kUnit = [] {
    std::uint64_t u = 1;
    for (int k = 0; k < D; ++k) u *= 10;
    return u;
  }();
  out = detail::write_uint(out, r / kUnit);
  if constexpr (D > 0) {
    *out++ = '.';
    detail::write_fraction<D>(out, static_cast<std::uint32_t>(r % kUnit));
    out += D;
  }
  return out;
}

inline char* write_fixed(char* out, double value, int decimals) {
  switch (decimals) {
    case 0: return write_fixed<0>(out, value);
    case 1: return write_fixed<1>(out, value);
    case 2: return write_fixed<2>(out, value);
    case 3: return write_fixed<3>(out, value);
    case 4: return write_fixed<4>(out, value);
    case 5: return write_fixed<5>(out, value);
    case 6: return write_fixed<6>(out, value);
    case 7: return write_fixed<7>(out, value);
    case 8: return write_fixed<8>(out, value);
    case 9: return write_fixed<9>(out, value);
    default: return nullptr;
  }
}

// The most characters put_fixed writes: "{:.9f}" of the largest double.
inline constexpr std::size_t kMaxFixedChars = 330;

// Writes `value` as "{:.D}f" at `out` (room for kMaxFixedChars) and returns the end.
template <int D>
char* put_fixed(char* out, double value) {
  if (char* end = write_fixed<D>(out, value)) return end;
  return fmt::format_to(out, "{:.{}f}", value, D);
}

// Appends `value` as "{:.<decimals>f}" to a text buffer (fmt::memory_buffer or
// std::string).
template <typename Buffer>
void append_fixed(Buffer& buffer, double value, int decimals) {
  char tmp[48];
  if (char* end = write_fixed(tmp, value, decimals)) {
    buffer.append(tmp, end);
  } else {
    fmt::format_to(std::back_inserter(buffer), "{:.{}f}", value, decimals);
  }
}

}  // namespace tmls
