// LASzip RGB14 / RGBNIR14 layered coder (rgb14.hpp).
#include "tmls/io/laz/rgb14.hpp"

#include <cstring>

namespace tmls::laz {
namespace {

// Same context rule as BYTE14 (byte14.cpp): returns the context coded against.
template <typename Self>
unsigned switch_context(Self& s, unsigned context, unsigned version, bool decoder) {
  unsigned from = s.last_context;
  if (context != s.last_context) {
    s.last_context = context;
    if (!s.rgb_models[context]) {
      s.rgb_models[context] = std::make_unique<RgbModels>(decoder);
      s.nir_models[context] = std::make_unique<NirModels>(decoder);
      s.last_rgb[context] = s.last_rgb[from];
      s.last_nir[context] = s.last_nir[from];
      if (version == 3) from = context;
    }
    if (version != 3) from = context;
  }
  return from;
}

template <typename A, typename B, typename C, typename D>
struct StateRef {
  A& rgb_models;
  B& nir_models;
  C& last_rgb;
  D& last_nir;
  unsigned& last_context;
};
template <typename A, typename B, typename C, typename D>
StateRef(A&, B&, C&, D&, unsigned&) -> StateRef<A, B, C, D>;

std::uint16_t get_u16(const std::uint8_t* p) {
  std::uint16_t v;
  std::memcpy(&v, p, 2);
  return v;
}

}  // namespace

Rgb14Encoder::Rgb14Encoder(bool nir) : nir_(nir) {}

void Rgb14Encoder::init(const std::uint8_t* field, unsigned context) {
  for (auto& e : enc_) e.reset();
  changed_.fill(false);
  for (auto& m : rgb_models_) m.reset();
  for (auto& m : nir_models_) m.reset();
  rgb_models_[context] = std::make_unique<RgbModels>(false);
  nir_models_[context] = std::make_unique<NirModels>(false);
  last_rgb_[context] = unpack_rgb(field);
  last_nir_[context] = nir_ ? get_u16(field + 6) : 0;
  last_context_ = context;
}

void Rgb14Encoder::encode(const std::uint8_t* field, unsigned context) {
  StateRef s{rgb_models_, nir_models_, last_rgb_, last_nir_, last_context_};
  const unsigned from = switch_context(s, context, 3, false);
  const Rgb rgb = unpack_rgb(field);
  if (rgb != last_rgb_[from]) changed_[0] = true;
  encode_rgb(enc_[0], *rgb_models_[last_context_], last_rgb_[from], rgb);
  last_rgb_[from] = rgb;
  if (nir_) {
    const std::uint16_t nir = get_u16(field + 6), last = last_nir_[from];
    NirModels& m = *nir_models_[last_context_];
    const unsigned sym = ((nir & 0xFF) != (last & 0xFF) ? 1u : 0u) | ((nir >> 8) != (last >> 8) ? 2u : 0u);
    if (sym) changed_[1] = true;
    enc_[1].encode_symbol(m.bytes_used, sym);
    if (sym & 1) enc_[1].encode_symbol(m.low, static_cast<std::uint8_t>((nir & 0xFF) - (last & 0xFF)));
    if (sym & 2) enc_[1].encode_symbol(m.high, static_cast<std::uint8_t>((nir >> 8) - (last >> 8)));
    last_nir_[from] = nir;
  }
}

void Rgb14Encoder::done() {
  for (std::size_t k = 0; k < 2; ++k) {
    if (changed_[k]) enc_[k].done();
  }
}

std::span<const std::uint8_t> Rgb14Encoder::layer(std::size_t k) const {
  if (!changed_[k]) return {};
  return enc_[k].bytes();
}

Rgb14Decoder::Rgb14Decoder(bool nir, unsigned version) : nir_(nir), version_(version) {}

void Rgb14Decoder::init(const std::uint8_t* field, unsigned context) {
  for (auto& m : rgb_models_) m.reset();
  for (auto& m : nir_models_) m.reset();
  rgb_models_[context] = std::make_unique<RgbModels>(true);
  nir_models_[context] = std::make_unique<NirModels>(true);
  last_rgb_[context] = unpack_rgb(field);
  last_nir_[context] = nir_ ? get_u16(field + 6) : 0;
  last_context_ = context;
}

void Rgb14Decoder::start_layers(const std::array<std::span<const std::uint8_t>, 2>& layers) {
  for (std::size_t k = 0; k < 2; ++k) {
    present_[k] = !layers[k].empty();
    if (present_[k]) dec_[k].start(layers[k]);
  }
}

std::size_t Rgb14Decoder::overrun() const {
  return (present_[0] ? dec_[0].overrun() : 0) + (present_[1] ? dec_[1].overrun() : 0);
}

void Rgb14Decoder::decode(std::uint8_t* field, unsigned context) {
  StateRef s{rgb_models_, nir_models_, last_rgb_, last_nir_, last_context_};
  const unsigned from = switch_context(s, context, version_, true);
  if (present_[0]) last_rgb_[from] = decode_rgb(dec_[0], *rgb_models_[last_context_], last_rgb_[from]);
  pack_rgb(last_rgb_[from], field);
  if (nir_) {
    if (present_[1]) {
      NirModels& m = *nir_models_[last_context_];
      const std::uint16_t last = last_nir_[from];
      const unsigned sym = dec_[1].decode_symbol(m.bytes_used);
      std::uint16_t v = (sym & 1) ? static_cast<std::uint8_t>(dec_[1].decode_symbol(m.low) + (last & 0xFF)) : (last & 0xFF);
      v |= (sym & 2) ? static_cast<std::uint16_t>(static_cast<std::uint8_t>(dec_[1].decode_symbol(m.high) + (last >> 8)) << 8)
                     : static_cast<std::uint16_t>(last & 0xFF00);
      last_nir_[from] = v;
    }
    std::memcpy(field + 6, &last_nir_[from], 2);
  }
}

}  // namespace tmls::laz
