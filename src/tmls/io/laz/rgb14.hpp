#pragma once
// LASzip "RGB14" and "RGBNIR14" items, versions 3 and 4 (formats 7, 8 and 10): the
// colour coded as in RGB12 (rgb_coder.hpp) in one layer, the near-infrared value in a
// second layer (a symbol for which of its bytes changed, then each changed byte's
// difference). One context per scanner channel, chosen as for BYTE14.
#include <array>
#include <cstdint>
#include <memory>
#include <span>

#include "tmls/io/laz/arithmetic_decoder.hpp"
#include "tmls/io/laz/arithmetic_encoder.hpp"
#include "tmls/io/laz/rgb_coder.hpp"

namespace tmls::laz {

struct NirModels {
  explicit NirModels(bool decoder) : bytes_used(4, decoder), low(256, decoder), high(256, decoder) {}
  SymbolModel bytes_used, low, high;
};

class Rgb14Encoder {
 public:
  explicit Rgb14Encoder(bool nir);
  void init(const std::uint8_t* field, unsigned context);
  void encode(const std::uint8_t* field, unsigned context);
  void done();
  // Layer 0 colour, layer 1 near infrared (RGBNIR14 only); empty when never changed.
  std::span<const std::uint8_t> layer(std::size_t k) const;

 private:
  bool nir_;
  std::array<ArithmeticEncoder, 2> enc_;
  std::array<bool, 2> changed_{};
  std::array<std::unique_ptr<RgbModels>, 4> rgb_models_;
  std::array<std::unique_ptr<NirModels>, 4> nir_models_;
  std::array<Rgb, 4> last_rgb_{};
  std::array<std::uint16_t, 4> last_nir_{};
  unsigned last_context_ = 0;
};

class Rgb14Decoder {
 public:
  Rgb14Decoder(bool nir, unsigned version);
  void init(const std::uint8_t* field, unsigned context);
  void start_layers(const std::array<std::span<const std::uint8_t>, 2>& layers);
  void decode(std::uint8_t* field, unsigned context);
  std::size_t overrun() const;

 private:
  bool nir_;
  unsigned version_;
  std::array<ArithmeticDecoder, 2> dec_;
  std::array<bool, 2> present_{};
  std::array<std::unique_ptr<RgbModels>, 4> rgb_models_;
  std::array<std::unique_ptr<NirModels>, 4> nir_models_;
  std::array<Rgb, 4> last_rgb_{};
  std::array<std::uint16_t, 4> last_nir_{};
  unsigned last_context_ = 0;
};

}  // namespace tmls::laz
