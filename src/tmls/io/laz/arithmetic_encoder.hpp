#pragma once
// The LASzip range coder, encoding side (docs/formats.md#laz): a 32-bit base and
// length; a symbol narrows [base, base + length) to its share of the model's
// distribution, a carry runs back over the bytes already out, and whole bytes leave
// from the top whenever the length drops under 2^24. done() closes the stream so that
// a decoder which reads 4 bytes ahead never runs past its end.
#include <cstdint>
#include <span>
#include <vector>

#include "tmls/io/laz/arithmetic_model.hpp"

namespace tmls::laz {

class ArithmeticEncoder {
 public:
  static constexpr std::uint32_t kMinLength = 0x01000000u;
  static constexpr std::uint32_t kMaxLength = 0xFFFFFFFFu;

  ArithmeticEncoder() : buffer_(std::size_t{1} << 12) {}

  // Bits and symbols are often unpredictable (a corrector's low bit), so both are
  // coded without a branch on their value: the interval's lower end x and upper end
  // are chosen by conditional moves.
  [[gnu::always_inline]] void encode_bit(BitModel& m, std::uint32_t bit) {
    const std::uint32_t x = m.bit_0_prob * (length_ >> BitModel::kLengthShift);
    // 0: [base, base + x); 1: [base + x, base + length).
    add_to_base(bit != 0 ? x : 0u);
    length_ = bit != 0 ? length_ - x : x;
    if (length_ < kMinLength) renormalize();
    m.count(bit);
  }

  [[gnu::always_inline]] void encode_symbol(SymbolModel& m, std::uint32_t s) {
    // [base + d[s] l, base + d[s + 1] l) with l = length / 2^15, but the last symbol
    // takes the interval up to base + length (no rounding loss at the top).
    const std::uint32_t l = length_ >> SymbolModel::kLengthShift;
    const std::uint32_t* d = m.distribution();
    const std::uint32_t x = d[s] * l;
    const std::uint32_t upper = s == m.symbols() - 1 ? length_ : d[s + 1] * l;
    add_to_base(x);
    length_ = upper - x;
    if (length_ < kMinLength) renormalize();
    m.count(s);
  }

  // encode_symbol() for a symbol known not to be the model's last (s < symbols() - 1):
  // its interval's upper end is always d[s + 1] l.
  [[gnu::always_inline]] void encode_symbol_not_last(SymbolModel& m, std::uint32_t s) {
    const std::uint32_t l = length_ >> SymbolModel::kLengthShift;
    const std::uint32_t* d = m.distribution();
    const std::uint32_t x = d[s] * l;
    const std::uint32_t upper = d[s + 1] * l;
    add_to_base(x);
    length_ = upper - x;
    if (length_ < kMinLength) renormalize();
    m.count(s);
  }

  // `n` times encode_symbol(m, s). The distribution stays the same between two
  // updates of the model, so the interval's bounds come from the same two entries
  // for each symbol of such a stretch; for symbol 0 (the lower bound is 0) only the
  // length changes.
  void encode_repeated(SymbolModel& m, std::uint32_t s, std::uint32_t n) {
    const bool last = s == m.symbols() - 1;
    while (n > 0) {
      const std::uint32_t steps = n < m.symbols_until_update() ? n : m.symbols_until_update();
      const std::uint32_t* d = m.distribution();
      const std::uint32_t lower = d[s], upper = last ? 0u : d[s + 1];
      if (lower == 0 && !last) {
        for (std::uint32_t i = 0; i < steps; ++i) {
          length_ = upper * (length_ >> SymbolModel::kLengthShift);
          if (length_ < kMinLength) renormalize();
        }
      } else {
        for (std::uint32_t i = 0; i < steps; ++i) {
          const std::uint32_t l = length_ >> SymbolModel::kLengthShift;
          const std::uint32_t x = lower * l;
          add_to_base(x);
          length_ = (last ? length_ : upper * l) - x;
          if (length_ < kMinLength) renormalize();
        }
      }
      m.count(s, steps);
      n -= steps;
    }
  }

  // Runs of symbol 0, each with its own model and encoder (all different):
  // encode_repeated(*model, 0, n) into each `encoder`, the same bytes. The runs are
  // stepped together, up to four at a time: a symbol's length depends on the last
  // one's through a shift and a multiply, so one run alone keeps the processor
  // waiting on that chain, and independent runs fill the wait.
  struct ZeroRun {
    ArithmeticEncoder* encoder;
    SymbolModel* model;
    std::uint32_t n;
  };
  static void encode_zero_runs(ZeroRun* runs, std::size_t count);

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
  std::span<const std::uint8_t> bytes() const { return {buffer_.data(), size_}; }
  // Back to an empty stream (the buffer is kept).
  void reset() {
    size_ = 0;
    base_ = 0;
    length_ = kMaxLength;
  }

 private:
  template <std::size_t W>
  static void encode_zero_lanes(ZeroRun* runs);
  void add_to_base(std::uint32_t x) {
    const std::uint32_t before = base_;
    base_ += x;
    if (base_ < before) propagate_carry();
  }
  void propagate_carry() {
    std::uint8_t* const begin = buffer_.data();
    for (std::uint8_t* p = begin + size_; p-- != begin;) {
      if (*p != 0xFF) {
        ++*p;
        return;
      }
      *p = 0;
    }
  }
  // A renormalisation writes at most 4 bytes (length_ > 0), so one check of the room
  // serves the loop; base and length are kept in locals, as stores through a byte
  // pointer could alias the members.
  void renormalize() {
    if (buffer_.size() - size_ < 4) grow();
    std::uint8_t* p = buffer_.data() + size_;
    std::uint32_t base = base_, length = length_;
    do {
      *p++ = static_cast<std::uint8_t>(base >> 24);
      base <<= 8;
      length <<= 8;
    } while (length < kMinLength);
    size_ = static_cast<std::size_t>(p - buffer_.data());
    base_ = base;
    length_ = length;
  }
  void grow() { buffer_.resize(2 * buffer_.size()); }

  std::vector<std::uint8_t> buffer_;  // [0, size_) are out
  std::size_t size_ = 0;
  std::uint32_t base_ = 0;
  std::uint32_t length_ = kMaxLength;
};

}  // namespace tmls::laz
