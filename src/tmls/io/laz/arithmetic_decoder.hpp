#pragma once
// The LASzip range coder, decoding side (arithmetic_encoder.hpp). It reads from a
// byte span; reading past its end gives zeros and is counted, so a damaged stream
// never reads outside its buffer and the caller can tell (overrun()).
#include <cstddef>
#include <cstdint>
#include <span>

#include "tmls/io/laz/arithmetic_model.hpp"

namespace tmls::laz {

class ArithmeticDecoder {
 public:
  static constexpr std::uint32_t kMinLength = 0x01000000u;
  static constexpr std::uint32_t kMaxLength = 0xFFFFFFFFu;

  ArithmeticDecoder() = default;
  // Starts decoding `bytes` (reads the first 4).
  void start(std::span<const std::uint8_t> bytes) {
    bytes_ = bytes;
    at_ = 0;
    overrun_ = 0;
    length_ = kMaxLength;
    value_ = 0;
    for (int k = 0; k < 4; ++k) value_ = (value_ << 8) | next_byte();
  }

  std::uint32_t decode_bit(BitModel& m) {
    const std::uint32_t x = m.bit_0_prob * (length_ >> BitModel::kLengthShift);
    const std::uint32_t bit = value_ >= x;
    if (bit == 0) {
      length_ = x;
    } else {
      value_ -= x;
      length_ -= x;
    }
    if (length_ < kMinLength) renormalize();
    m.count(bit);
    return bit;
  }

  std::uint32_t decode_symbol(SymbolModel& m);

  std::uint32_t read_bits(std::uint32_t bits) {
    if (bits > 19) {
      const std::uint32_t low = read_short();
      return (read_bits(bits - 16) << 16) | low;
    }
    length_ >>= bits;
    const std::uint32_t s = value_ / length_;
    value_ -= length_ * s;
    if (length_ < kMinLength) renormalize();
    return s;
  }
  std::uint16_t read_short() {
    length_ >>= 16;
    const std::uint32_t s = value_ / length_;
    value_ -= length_ * s;
    if (length_ < kMinLength) renormalize();
    return static_cast<std::uint16_t>(s);
  }
  std::uint32_t read_int() {
    const std::uint32_t low = read_short();
    return (static_cast<std::uint32_t>(read_short()) << 16) | low;
  }

  // Bytes asked for past the end of the span (0 for an intact stream).
  std::size_t overrun() const { return overrun_; }
  // Bytes of the span not read yet. After the last symbol of an intact stream, 0: the
  // decoder reads 4 bytes ahead and then one byte per byte the encoder shifted out,
  // and the encoder's done() writes exactly those 4 bytes more.
  std::size_t unread() const { return bytes_.size() - at_; }

 private:
  std::uint32_t next_byte() {
    if (at_ < bytes_.size()) return bytes_[at_++];
    ++overrun_;
    return 0;
  }
  void renormalize() {
    do {
      value_ = (value_ << 8) | next_byte();
      length_ <<= 8;
    } while (length_ < kMinLength);
  }

  std::span<const std::uint8_t> bytes_;
  std::size_t at_ = 0;
  std::size_t overrun_ = 0;
  std::uint32_t value_ = 0;
  std::uint32_t length_ = kMaxLength;
};

}  // namespace tmls::laz
