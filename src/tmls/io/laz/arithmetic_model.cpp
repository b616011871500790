// Model updates of the LASzip arithmetic coder (arithmetic_model.hpp).
#include "tmls/io/laz/arithmetic_model.hpp"

#include <algorithm>
#include <stdexcept>

namespace tmls::laz {

SymbolModel::SymbolModel(std::uint32_t symbols, bool decoder_table)
    : symbols_(symbols), update_cycle_(symbols), symbols_until_update_(0) {
  if (symbols < 2 || symbols > 2048) throw std::invalid_argument("SymbolModel: 2 to 2048 symbols");
  if (decoder_table && symbols > 16) {
    std::uint32_t table_bits = 3;
    while (symbols > (1u << (table_bits + 2))) ++table_bits;
    table_size = 1u << table_bits;
    table_shift = kLengthShift - table_bits;
  }
  // The distribution has one entry more than symbols: the encoder reads
  // distribution[s + 1] for every s and uses it for all but the last symbol
  // (arithmetic_encoder.hpp). The counts start at 1.
  const std::uint32_t table_entries = table_size == 0 ? 0 : table_size + 2;
  counts_at_ = symbols + 1 + table_entries;
  buffer_.assign(counts_at_ + symbols, 0);
  buffer_[symbols] = kMaxCount;
  std::fill(buffer_.begin() + counts_at_, buffer_.end(), 1u);
  update();
  update_cycle_ = symbols_until_update_ = (symbols + 6) >> 1;
}

void SymbolModel::update() {
  std::uint32_t* const distribution = buffer_.data();
  std::uint32_t* const table = distribution + symbols_ + 1;
  std::uint32_t* const counts = distribution + counts_at_;
  total_count_ += update_cycle_;
  if (total_count_ > kMaxCount) {
    total_count_ = 0;
    for (std::uint32_t k = 0; k < symbols_; ++k) {
      counts[k] = (counts[k] + 1) >> 1;
      total_count_ += counts[k];
    }
  }
  const std::uint32_t scale = 0x80000000u / total_count_;
  std::uint32_t sum = 0;
  if (table_size == 0) {
    for (std::uint32_t k = 0; k < symbols_; ++k) {
      distribution[k] = (scale * sum) >> (31 - kLengthShift);
      sum += counts[k];
    }
  } else {
    std::uint32_t s = 0;
    for (std::uint32_t k = 0; k < symbols_; ++k) {
      distribution[k] = (scale * sum) >> (31 - kLengthShift);
      sum += counts[k];
      const std::uint32_t w = distribution[k] >> table_shift;
      while (s < w) table[++s] = k - 1;
    }
    table[0] = 0;
    while (s <= table_size) table[++s] = symbols_ - 1;
  }
  update_cycle_ = std::min((5 * update_cycle_) >> 2, (symbols_ + 6) << 3);
  symbols_until_update_ = update_cycle_;
}

void BitModel::update() {
  bit_count_ += update_cycle_;
  if (bit_count_ > kMaxCount) {
    bit_count_ = (bit_count_ + 1) >> 1;
    bit_0_count_ = (bit_0_count_ + 1) >> 1;
    if (bit_0_count_ == bit_count_) ++bit_count_;
  }
  const std::uint32_t scale = 0x80000000u / bit_count_;
  bit_0_prob = (bit_0_count_ * scale) >> (31 - kLengthShift);
  update_cycle_ = std::min((5 * update_cycle_) >> 2, 64u);
  bits_until_update_ = update_cycle_;
}

}  // namespace tmls::laz
