// LASzip BYTE14 v3 layered coder (byte14.hpp).
#include "tmls/io/laz/byte14.hpp"

#include <algorithm>
#include <cstring>

namespace tmls::laz {
namespace {

std::vector<SymbolModel> fresh_models(std::size_t count, bool decoder) {
  std::vector<SymbolModel> m;
  m.reserve(count);
  for (std::size_t k = 0; k < count; ++k) m.emplace_back(256, decoder);
  return m;
}

// The context logic of both directions: a new scanner channel starts from the bytes
// of the channel used last, with fresh models; version 3 then compares with the new
// channel's bytes only when the channel was new (the format's quirk), version 4
// always. Returns the context whose last bytes the point is coded against.
template <typename Models, typename Last>
unsigned select_context(unsigned context, unsigned version, bool decoder, std::size_t count, unsigned& last_context,
                        Models& models, Last& last) {
  unsigned from = last_context;
  if (context != last_context) {
    last_context = context;
    if (models[context].empty()) {
      models[context] = fresh_models(count, decoder);
      last[context] = last[from];
      if (version == 3) from = context;
    }
    if (version != 3) from = context;
  }
  return from;
}

}  // namespace

Byte14Encoder::Byte14Encoder(std::size_t count)
    : count_(count), enc_(count), changed_(count, 0), deferred_(count), zeros_(count, 0) {}

void Byte14Encoder::init(const std::uint8_t* bytes, unsigned context) {
  for (auto& e : enc_) e.reset();
  std::fill(changed_.begin(), changed_.end(), 0);
  for (auto& d : deferred_) d.clear();
  for (auto& m : models_) m.clear();
  models_[context] = fresh_models(count_, false);
  last_[context].assign(bytes, bytes + count_);
  last_context_ = context;
  same_ = 0;
  std::fill(zeros_.begin(), zeros_.end(), 0u);
}

// The points whose bytes were all the same become zeros of every byte.
void Byte14Encoder::count_same() {
  if (same_ == 0) return;
  for (auto& z : zeros_) z += same_;
  same_ = 0;
}

// Byte k's zero differences: queued for coding if its layer is, else kept with the
// deferred ones.
void Byte14Encoder::flush_zeros(std::size_t k) {
  const std::uint32_t n = zeros_[k];
  if (n == 0) return;
  zeros_[k] = 0;
  SymbolModel& model = models_[last_context_][k];
  if (changed_[k] != 0) {
    runs_.push_back({&enc_[k], &model, n});
  } else {
    deferred_[k].add(model, 0, n);
  }
}

// The queued runs, each layer's in its own encoder, stepped together.
void Byte14Encoder::code_runs() {
  if (runs_.empty()) return;
  ArithmeticEncoder::encode_zero_runs(runs_.data(), runs_.size());
  runs_.clear();
}

namespace {

bool same_bytes(const std::uint8_t* a, const std::uint8_t* b, std::size_t n) {
  if (n == 8) {  // a double, as the chainage
    std::uint64_t u, v;
    std::memcpy(&u, a, 8);
    std::memcpy(&v, b, 8);
    return u == v;
  }
  return std::memcmp(a, b, n) == 0;
}

}  // namespace

void Byte14Encoder::encode(const std::uint8_t* bytes, unsigned context) {
  if (context == last_context_ && same_bytes(bytes, last_[context].data(), count_)) {
    ++same_;
    return;
  }
  encode_changed(bytes, context);
}

void Byte14Encoder::encode_points(const std::uint8_t* bytes, std::size_t n, std::size_t stride) {
  if (n == 0) return;
  encode(bytes, 0);
  // The context is now 0, and the last bytes are the last point's.
  for (std::size_t i = 1; i < n; ++i) {
    const std::uint8_t* const b = bytes + i * stride;
    if (same_bytes(b, b - stride, count_)) {
      ++same_;
    } else {
      encode_changed(b, 0);
    }
  }
}

void Byte14Encoder::encode_changed(const std::uint8_t* bytes, unsigned context) {
  count_same();
  if (context != last_context_) {
    // The zeros so far belong to the models of the context used last.
    for (std::size_t k = 0; k < count_; ++k) flush_zeros(k);
    code_runs();
  }
  const unsigned from = select_context(context, 3, false, count_, last_context_, models_, last_);
  // Locals, not the members: a store through a byte pointer could alias them.
  std::uint8_t* const last = last_[from].data();
  SymbolModel* const models = models_[context].data();
  ArithmeticEncoder* const enc = enc_.data();
  std::uint8_t* const changed = changed_.data();
  std::uint32_t* const zeros = zeros_.data();
  // Each changed byte's zeros before it, coded together; then its difference.
  for (std::size_t k = 0, n = count_; k < n; ++k) {
    if (bytes[k] == last[k]) {
      ++zeros[k];
    } else {
      flush_zeros(k);
    }
  }
  code_runs();
  for (std::size_t k = 0, n = count_; k < n; ++k) {
    const auto diff = static_cast<std::uint8_t>(bytes[k] - last[k]);
    if (diff == 0) continue;
    if (changed[k] == 0) {
      changed[k] = 1;
      deferred_[k].flush(enc[k]);
    }
    enc[k].encode_symbol(models[k], diff);
    last[k] = bytes[k];
  }
}

void Byte14Encoder::done() {
  count_same();
  for (std::size_t k = 0; k < count_; ++k) {
    if (changed_[k] != 0) flush_zeros(k);
  }
  code_runs();
  for (auto& e : enc_) e.done();
}
std::uint32_t Byte14Encoder::layer_size(std::size_t k) const {
  return changed_[k] ? static_cast<std::uint32_t>(enc_[k].bytes().size()) : 0;
}
std::span<const std::uint8_t> Byte14Encoder::layer(std::size_t k) const {
  if (!changed_[k]) return {};
  return enc_[k].bytes();
}

Byte14Decoder::Byte14Decoder(std::size_t count, unsigned version)
    : count_(count), version_(version), dec_(count), present_(count, false) {}

void Byte14Decoder::init(const std::uint8_t* bytes, unsigned context) {
  for (auto& m : models_) m.clear();
  models_[context] = fresh_models(count_, true);
  last_[context].assign(bytes, bytes + count_);
  last_context_ = context;
}

void Byte14Decoder::start_layers(const std::vector<std::span<const std::uint8_t>>& layers) {
  for (std::size_t k = 0; k < count_; ++k) {
    present_[k] = !layers[k].empty();
    if (present_[k]) dec_[k].start(layers[k]);
  }
}

std::size_t Byte14Decoder::overrun() const {
  std::size_t total = 0;
  for (std::size_t k = 0; k < count_; ++k) {
    if (present_[k]) total += dec_[k].overrun();
  }
  return total;
}


void Byte14Decoder::decode(std::uint8_t* bytes, unsigned context) {
  const unsigned from = select_context(context, version_, true, count_, last_context_, models_, last_);
  std::vector<std::uint8_t>& last = last_[from];
  std::vector<SymbolModel>& models = models_[context];
  for (std::size_t k = 0; k < count_; ++k) {
    if (present_[k]) last[k] = static_cast<std::uint8_t>(last[k] + dec_[k].decode_symbol(models[k]));
    bytes[k] = last[k];
  }
}

}  // namespace tmls::laz
