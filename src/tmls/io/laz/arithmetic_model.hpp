#pragma once
// Adaptive probability models of the LASzip arithmetic coder (docs/formats.md#laz).
//
// A symbol model holds a count per symbol and, from it, a cumulative distribution
// scaled to 2^15 (kLengthShift); it is rebuilt after an update cycle that grows by
// 5/4 from (symbols + 6) / 2 up to 8 (symbols + 6) coded symbols, and the counts are
// halved when their total passes 2^15. A bit model does the same for two symbols with
// a 2^13 scale and a cycle that grows from 4 to 64. The encoder and the decoder build
// exactly the same distributions, which is what makes the coded bytes portable; the
// decoder alone keeps a look-up table to find a symbol faster.
#include <cstdint>
#include <vector>

namespace tmls::laz {

class SymbolModel {
 public:
  static constexpr std::uint32_t kLengthShift = 15;
  static constexpr std::uint32_t kMaxCount = 1u << kLengthShift;

  // `symbols` in [2, 2048]; `decoder_table` speeds up decoding models of more than 16.
  explicit SymbolModel(std::uint32_t symbols, bool decoder_table = false);

  std::uint32_t symbols() const { return symbols_; }
  // Counts symbol `s` and rebuilds the distribution when the cycle ends.
  void count(std::uint32_t s) {
    ++buffer_[counts_at_ + s];
    if (--symbols_until_update_ == 0) update();
  }
  // Symbols that may still be counted before the distribution is rebuilt (>= 1).
  std::uint32_t symbols_until_update() const { return symbols_until_update_; }
  // Counts `n` times symbol `s`, n <= symbols_until_update(): the same as n count(s).
  void count(std::uint32_t s, std::uint32_t n) {
    buffer_[counts_at_ + s] += n;
    symbols_until_update_ -= n;
    if (symbols_until_update_ == 0) update();
  }

  // Cumulative, scaled to 2^15: symbols() + 1 entries, the last 2^15.
  const std::uint32_t* distribution() const { return buffer_.data(); }
  // Decoder: distribution >> table_shift -> first symbol (table_size + 2 entries).
  const std::uint32_t* table() const { return buffer_.data() + symbols_ + 1; }
  std::uint32_t table_size = 0, table_shift = 0;

 private:
  void update();

  std::uint32_t symbols_;
  // One allocation for the distribution, the table and the counts (in this order): a
  // model is built per chunk and context, often for a few symbols only.
  std::vector<std::uint32_t> buffer_;
  std::uint32_t counts_at_ = 0;
  std::uint32_t total_count_ = 0;
  std::uint32_t update_cycle_;
  std::uint32_t symbols_until_update_;
};

class BitModel {
 public:
  static constexpr std::uint32_t kLengthShift = 13;
  static constexpr std::uint32_t kMaxCount = 1u << kLengthShift;

  std::uint32_t bit_0_prob = 1u << (kLengthShift - 1);
  void count(std::uint32_t bit) {
    if (bit == 0) ++bit_0_count_;
    if (--bits_until_update_ == 0) update();
  }

 private:
  void update();

  std::uint32_t bit_0_count_ = 1, bit_count_ = 2;
  std::uint32_t update_cycle_ = 4, bits_until_update_ = 4;
};

}  // namespace tmls::laz
