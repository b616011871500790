#pragma once
// LASzip's integer compressor (docs/formats.md#laz): codes `real` against a
// prediction `pred` as the corrector c = real - pred, wrapped into the range of
// `bits`-bit integers. c is sent as k, the number of bits of |c| (a symbol, one model
// per context), then c itself within the 2^k possible values (a model per k for the
// high `bits_high` bits, raw bits for the rest); k = 0 means c is 0 or 1 (a bit
// model). IntegerDecompressor undoes it with the same models.
#include <cstdint>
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
  std::uint32_t k_ = 0;
  std::uint32_t bits_high_;
  std::uint32_t corr_bits_;
  std::uint32_t corr_range_;  // 0 for 32 bits (the whole int32 range)
  std::int32_t corr_min_, corr_max_;
  std::vector<SymbolModel> k_models_;          // one per context
  BitModel corrector_0_;
  std::vector<SymbolModel> corrector_;         // [k - 1]
};

class IntegerCompressor : public IntegerCoderModels {
 public:
  IntegerCompressor(std::uint32_t bits, std::uint32_t contexts = 1)
      : IntegerCoderModels(bits, contexts, false) {}
  void compress(ArithmeticEncoder& enc, std::int32_t pred, std::int32_t real, std::uint32_t context = 0);
};

class IntegerDecompressor : public IntegerCoderModels {
 public:
  IntegerDecompressor(std::uint32_t bits, std::uint32_t contexts = 1)
      : IntegerCoderModels(bits, contexts, true) {}
  std::int32_t decompress(ArithmeticDecoder& dec, std::int32_t pred, std::uint32_t context = 0);
};

}  // namespace tmls::laz
