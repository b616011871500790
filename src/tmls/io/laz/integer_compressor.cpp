// LASzip's integer compressor (integer_compressor.hpp). Arithmetic on correctors is
// done in uint32_t where it may wrap, as the format defines it modulo 2^32.
#include "tmls/io/laz/integer_compressor.hpp"

#include <limits>

namespace tmls::laz {

IntegerCoderModels::IntegerCoderModels(std::uint32_t bits, std::uint32_t contexts, bool decoder,
                                       std::uint32_t bits_high)
    : decoder_(decoder), bits_high_(bits_high) {
  if (bits >= 1 && bits < 32) {
    corr_bits_ = bits;
    corr_range_ = 1u << bits;
    corr_min_ = -static_cast<std::int32_t>(corr_range_ / 2);
    corr_max_ = static_cast<std::int32_t>(corr_min_ + static_cast<std::int32_t>(corr_range_ - 1));
  } else {
    corr_bits_ = 32;
    corr_range_ = 0;
    corr_min_ = std::numeric_limits<std::int32_t>::min();
    corr_max_ = std::numeric_limits<std::int32_t>::max();
  }
  k_models_.resize(contexts);
  corrector_.resize(corr_bits_);
}

std::int32_t IntegerDecompressor::decompress(ArithmeticDecoder& dec, std::int32_t pred, std::uint32_t context) {
  k_ = dec.decode_symbol(k_model(context));
  std::uint32_t c;
  if (k_ == 0) {
    c = dec.decode_bit(corrector_0_);
  } else if (k_ < 32) {
    std::uint32_t u;
    if (k_ <= bits_high_) {
      u = dec.decode_symbol(corrector(k_));
    } else {
      const std::uint32_t k1 = k_ - bits_high_;
      u = dec.decode_symbol(corrector(k_));
      u = (u << k1) | dec.read_bits(k1);
    }
    c = u >= (1u << (k_ - 1)) ? u + 1u : u - ((1u << k_) - 1u);
  } else {
    c = static_cast<std::uint32_t>(corr_min_);
  }
  std::int32_t real = static_cast<std::int32_t>(static_cast<std::uint32_t>(pred) + c);
  if (real < 0) real = static_cast<std::int32_t>(static_cast<std::uint32_t>(real) + corr_range_);
  else if (corr_range_ != 0 && static_cast<std::uint32_t>(real) >= corr_range_) {
    real = static_cast<std::int32_t>(static_cast<std::uint32_t>(real) - corr_range_);
  }
  return real;
}

}  // namespace tmls::laz
