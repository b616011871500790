#pragma once
// LASzip's integer compressor (docs/formats.md#laz): codes `real` against a
// prediction `pred` as the corrector c = real - pred, wrapped into the range of
// `bits`-bit integers. c is sent as k, the number of bits of |c| (a symbol, one model
// per context), then c itself within the 2^k possible values (a model per k for the
// high `bits_high` bits, raw bits for the rest); k = 0 means c is 0 or 1 (a bit
// model). IntegerDecompressor undoes it with the same models. A model is built the
// first time it is used: a fresh model is what the format starts every chunk with,
// and most contexts and values of k never occur in a chunk.
#include <bit>
#include <cassert>
#include <cstdint>
#include <optional>
#include <vector>

#include "tmls/io/laz/arithmetic_decoder.hpp"
#include "tmls/io/laz/arithmetic_encoder.hpp"

namespace tmls::laz {

// The ranges and models both directions share.
class IntegerCoderModels {
 public:
  IntegerCoderModels(std::uint32_t bits, std::uint32_t contexts, bool decoder, std::uint32_t bits_high = 8);
  // k of the last value coded: the number of bits of its corrector.
  std::uint32_t k() const { return k_; }

 protected:
  SymbolModel& k_model(std::uint32_t context) {
    std::optional<SymbolModel>& m = k_models_[context];
    if (!m) m.emplace(corr_bits_ + 1, decoder_);
    return *m;
  }
  SymbolModel& corrector(std::uint32_t k) {
    std::optional<SymbolModel>& m = corrector_[k - 1];
    if (!m) m.emplace(k <= bits_high_ ? 1u << k : 1u << bits_high_, decoder_);
    return *m;
  }

  std::uint32_t k_ = 0;
  bool decoder_;
  std::uint32_t bits_high_;
  std::uint32_t corr_bits_;
  std::uint32_t corr_range_;  // 0 for 32 bits (the whole int32 range)
  std::int32_t corr_min_, corr_max_;
  std::vector<std::optional<SymbolModel>> k_models_;  // one per context
  BitModel corrector_0_;
  std::vector<std::optional<SymbolModel>> corrector_;  // [k - 1]
};

class IntegerCompressor : public IntegerCoderModels {
 public:
  IntegerCompressor(std::uint32_t bits, std::uint32_t contexts = 1)
      : IntegerCoderModels(bits, contexts, false) {}
  // Inline: it runs several times a point, and the call's cost is a fair part of it.
  [[gnu::always_inline]] void compress(ArithmeticEncoder& enc, std::int32_t pred, std::int32_t real, std::uint32_t context = 0) {
    compress_as<false>(enc, pred, real, context);
  }
  // The same for a compressor of 32 bits, whose corrector never needs wrapping into
  // the range (the hot coordinates and times skip the test).
  [[gnu::always_inline]] void compress32(ArithmeticEncoder& enc, std::int32_t pred, std::int32_t real, std::uint32_t context = 0) {
    compress_as<true>(enc, pred, real, context);
  }

 private:
  template <bool k32>
  [[gnu::always_inline]] inline void compress_as(ArithmeticEncoder& enc, std::int32_t pred, std::int32_t real, std::uint32_t context);
};

class IntegerDecompressor : public IntegerCoderModels {
 public:
  IntegerDecompressor(std::uint32_t bits, std::uint32_t contexts = 1)
      : IntegerCoderModels(bits, contexts, true) {}
  std::int32_t decompress(ArithmeticDecoder& dec, std::int32_t pred, std::uint32_t context = 0);
};

// Arithmetic on correctors is done in uint32_t where it may wrap, as the format
// defines it modulo 2^32.
template <bool k32>
[[gnu::always_inline]] inline void IntegerCompressor::compress_as(ArithmeticEncoder& enc, std::int32_t pred, std::int32_t real,
                                                            std::uint32_t context) {
  std::int32_t c = static_cast<std::int32_t>(static_cast<std::uint32_t>(real) - static_cast<std::uint32_t>(pred));
  if constexpr (k32) {
    assert(corr_range_ == 0);
  } else if (c < corr_min_) {
    c = static_cast<std::int32_t>(static_cast<std::uint32_t>(c) + corr_range_);
  } else if (c > corr_max_) {
    c = static_cast<std::int32_t>(static_cast<std::uint32_t>(c) - corr_range_);
  }

  // k: bits needed for c in (-2^k, 2^k]: |c| for c <= 0, c - 1 for c > 0.
  // No branches on c's sign or size: both are coin tosses for a noisy coordinate.
  std::uint32_t c1 = c <= 0 ? 0u - static_cast<std::uint32_t>(c) : static_cast<std::uint32_t>(c) - 1u;
  k_ = static_cast<std::uint32_t>(std::bit_width(c1));
  if constexpr (k32) {
    // k = 32, the model's last symbol, only for c = corr_min.
    if (k_ < 32) [[likely]] enc.encode_symbol_not_last(k_model(context), k_);
    else enc.encode_symbol(k_model(context), k_);
  } else {
    enc.encode_symbol(k_model(context), k_);
  }
  if (k_ == 0) {
    enc.encode_bit(corrector_0_, static_cast<std::uint32_t>(c));
    return;
  }
  if (k_ >= 32) return;  // c is corr_min: k alone says it
  // Map c into [0, 2^k): the positive half above, the negative half below.
  // (c - 1 for c > 0, c + 2^k - 1 for c < 0.)
  const std::uint32_t u = static_cast<std::uint32_t>(c) - 1u + ((1u << k_) & (0u - (static_cast<std::uint32_t>(c) >> 31)));
  if (k_ <= bits_high_) {
    enc.encode_symbol(corrector(k_), u);
  } else {
    const std::uint32_t k1 = k_ - bits_high_;
    const std::uint32_t low = u & ((1u << k1) - 1u);
    enc.encode_symbol(corrector(k_), u >> k1);
    enc.write_bits(k1, low);
  }
}

}  // namespace tmls::laz
