#pragma once
// The LASzip range coder, encoding side (docs/formats.md#laz): a 32-bit base and
// length; a symbol narrows [base, base + length) to its share of the model's
// distribution, a carry runs back over the bytes already out, and whole bytes leave
// from the top whenever the length drops under 2^24. done() closes the stream so that
// a decoder which reads 4 bytes ahead never runs past its end.
#include <cstdint>
#include <vector>

#include "tmls/io/laz/arithmetic_model.hpp"

namespace tmls::laz {

class ArithmeticEncoder {
 public:
  static constexpr std::uint32_t kMinLength = 0x01000000u;
  static constexpr std::uint32_t kMaxLength = 0xFFFFFFFFu;

  ArithmeticEncoder() { bytes_.reserve(1 << 12); }

  void encode_bit(BitModel& m, std::uint32_t bit) {
    const std::uint32_t x = m.bit_0_prob * (length_ >> BitModel::kLengthShift);
    if (bit == 0) {
      length_ = x;
    } else {
      add_to_base(x);
      length_ -= x;
    }
    if (length_ < kMinLength) renormalize();
    m.count(bit);
  }

  void encode_symbol(SymbolModel& m, std::uint32_t s) {
    std::uint32_t x;
    if (s == m.symbols() - 1) {
      x = m.distribution[s] * (length_ >> SymbolModel::kLengthShift);
      add_to_base(x);
      length_ -= x;
    } else {
      length_ >>= SymbolModel::kLengthShift;
      x = m.distribution[s] * length_;
      add_to_base(x);
      length_ = m.distribution[s + 1] * length_ - x;
    }
    if (length_ < kMinLength) renormalize();
    m.count(s);
  }

  // Raw bits without a model: `bits` in [1, 32], value < 2^bits.
  void write_bits(std::uint32_t bits, std::uint32_t value) {
    if (bits > 19) {
      write_short(static_cast<std::uint16_t>(value & 0xFFFFu));
      value >>= 16;
      bits -= 16;
    }
    length_ >>= bits;
    add_to_base(value * length_);
    if (length_ < kMinLength) renormalize();
  }
  void write_short(std::uint16_t value) {
    length_ >>= 16;
    add_to_base(static_cast<std::uint32_t>(value) * length_);
    if (length_ < kMinLength) renormalize();
  }
  void write_int(std::uint32_t value) {
    write_short(static_cast<std::uint16_t>(value & 0xFFFFu));
    write_short(static_cast<std::uint16_t>(value >> 16));
  }

  // Flushes the interval; the bytes are then complete.
  void done();
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }
  // Back to an empty stream (the buffer's capacity is kept).
  void reset() {
    bytes_.clear();
    base_ = 0;
    length_ = kMaxLength;
  }

 private:
  void add_to_base(std::uint32_t x) {
    const std::uint32_t before = base_;
    base_ += x;
    if (base_ < before) propagate_carry();
  }
  void propagate_carry() {
    for (std::size_t k = bytes_.size(); k-- > 0;) {
      if (bytes_[k] != 0xFF) {
        ++bytes_[k];
        return;
      }
      bytes_[k] = 0;
    }
  }
  void renormalize() {
    do {
      bytes_.push_back(static_cast<std::uint8_t>(base_ >> 24));
      base_ <<= 8;
      length_ <<= 8;
    } while (length_ < kMinLength);
  }

  std::vector<std::uint8_t> bytes_;
  std::uint32_t base_ = 0;
  std::uint32_t length_ = kMaxLength;
};

}  // namespace tmls::laz
