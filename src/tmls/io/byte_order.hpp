#pragma once
// Little-endian field access in file records (LAS, LAZ): ASPRS LAS 1.4 R15 stores
// every number little-endian, which is the host order on every platform TMLS builds
// for (checked below), so a field is a memcpy at its offset.
#include <bit>
#include <cstdint>
#include <cstring>
#include <vector>

static_assert(std::endian::native == std::endian::little, "LAS I/O assumes a little-endian host");

namespace tmls::bytes {

// The T stored at p.
template <typename T>
T get(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

// v stored at p.
template <typename T>
void put(std::uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof(T));
}

// v appended to out.
template <typename T>
void append(std::vector<std::uint8_t>& out, T v) {
  const std::size_t at = out.size();
  out.resize(at + sizeof(T));
  std::memcpy(out.data() + at, &v, sizeof(T));
}

}  // namespace tmls::bytes
