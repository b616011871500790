#pragma once
// LASzip "BYTE14" item, version 3: the extra bytes of a point record (formats 6 to 10),
// one layer per byte, each byte coded as its difference (mod 256) from the same byte
// of the last point, with a model per byte and scanner-channel context
// (docs/formats.md#laz). A layer whose byte never changed in the chunk is left out.
// Extra bytes are mostly the same from one point to the next (a chainage changes once
// a profile), so the encoder keeps the zero differences of each layer as a count and
// codes them as one run (ArithmeticEncoder::encode_repeated) when the byte changes,
// the channel changes or the chunk ends: the same bytes as coding each at its point.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "tmls/io/laz/arithmetic_decoder.hpp"
#include "tmls/io/laz/arithmetic_encoder.hpp"
#include "tmls/io/laz/deferred_symbols.hpp"

namespace tmls::laz {

class Byte14Encoder {
 public:
  explicit Byte14Encoder(std::size_t count);
  void init(const std::uint8_t* bytes, unsigned context);
  void encode(const std::uint8_t* bytes, unsigned context);
  // The bytes of `n` points, `stride` bytes apart, each with context 0 (as the layered
  // chunk passes them for a chunk of one scanner channel): the same as encode() on
  // each; a point whose bytes equal the last point's costs one compare.
  void encode_points(const std::uint8_t* bytes, std::size_t n, std::size_t stride);
  void done();
  std::uint32_t layer_size(std::size_t k) const;
  std::span<const std::uint8_t> layer(std::size_t k) const;
  std::size_t count() const { return count_; }

 private:
  std::size_t count_;
  std::vector<ArithmeticEncoder> enc_;
  std::vector<std::uint8_t> changed_;      // per byte: it changed in the chunk
  std::vector<DeferredSymbols> deferred_;  // per byte, until it changes (deferred_symbols.hpp)
  std::array<std::vector<SymbolModel>, 4> models_;   // empty = context unused
  std::array<std::vector<std::uint8_t>, 4> last_;
  unsigned last_context_ = 0;
  // Zero differences not coded yet, with the models of last_context_: `same_` points
  // whose bytes all equal the last ones, then zeros_[k] more of byte k.
  std::uint32_t same_ = 0;
  std::vector<std::uint32_t> zeros_;
  // Zero runs of the layers, queued by flush_zeros() and coded together (in their
  // own encoders) by code_runs().
  std::vector<ArithmeticEncoder::ZeroRun> runs_;
  void count_same();
  void flush_zeros(std::size_t k);
  void code_runs();
  void encode_changed(const std::uint8_t* bytes, unsigned context);
};

class Byte14Decoder {
 public:
  Byte14Decoder(std::size_t count, unsigned version = 3);
  void init(const std::uint8_t* bytes, unsigned context);
  void start_layers(const std::vector<std::span<const std::uint8_t>>& layers);
  void decode(std::uint8_t* bytes, unsigned context);
  std::size_t overrun() const;
  std::size_t count() const { return count_; }

 private:
  std::size_t count_;
  unsigned version_;
  std::vector<ArithmeticDecoder> dec_;
  std::vector<bool> present_;
  std::array<std::vector<SymbolModel>, 4> models_;
  std::array<std::vector<std::uint8_t>, 4> last_;
  unsigned last_context_ = 0;
};

}  // namespace tmls::laz
