// Closing the LASzip range coder's stream (arithmetic_encoder.hpp).
#include "tmls/io/laz/arithmetic_encoder.hpp"

namespace tmls::laz {

void ArithmeticEncoder::done() {
  // Choose a final value inside the interval with as few bytes as possible, then pad
  // with zeros: the decoder reads 4 bytes at the start, so it is always ahead.
  bool another_byte = true;
  if (length_ > 2 * kMinLength) {
    add_to_base(kMinLength);
    length_ = kMinLength >> 1;
  } else {
    add_to_base(kMinLength >> 1);
    length_ = kMinLength >> 9;
    another_byte = false;
  }
  renormalize();
  if (buffer_.size() - size_ < 3) grow();
  for (int k = another_byte ? 3 : 2; k > 0; --k) buffer_[size_++] = 0;
}

// W runs (2 to 4) stepped together. The lanes' lengths and bounds are scalars (not
// arrays) so that they stay in registers; a lane whose run has ended steps a length
// that stays put (2^15 (l >> 15) with the low 15 bits of l clear), so that every step
// is the same for all lanes.
template <std::size_t W>
void ArithmeticEncoder::encode_zero_lanes(ZeroRun* r) {
  constexpr std::uint32_t kIdleLength = 0xFFFF8000u, kIdleUpper = 1u << SymbolModel::kLengthShift;
  std::uint32_t left[4] = {0, 0, 0, 0};
  for (std::size_t j = 0; j < W; ++j) left[j] = r[j].n;
  auto start = [&](std::size_t j) { return j < W && left[j] > 0 ? r[j].encoder->length_ : kIdleLength; };
  std::uint32_t l0 = start(0), l1 = start(1), l2 = start(2), l3 = start(3);
  // A lane's renormalisation goes through its encoder (rare: the length drops below
  // 2^24 every few hundred zeros).
  auto renormalized = [r](std::size_t j, std::uint32_t l) {
    ArithmeticEncoder& e = *r[j].encoder;
    e.length_ = l;
    e.renormalize();
    return e.length_;
  };
  for (;;) {
    // Steps within which no model changes its distribution and no run ends.
    std::uint32_t steps = 0xFFFFFFFFu;
    for (std::size_t j = 0; j < W; ++j) {
      if (left[j] == 0) continue;
      const std::uint32_t until = r[j].model->symbols_until_update();
      const std::uint32_t s = left[j] < until ? left[j] : until;
      steps = s < steps ? s : steps;
    }
    if (steps == 0xFFFFFFFFu) break;
    auto upper = [&](std::size_t j) { return j < W && left[j] > 0 ? r[j].model->distribution()[1] : kIdleUpper; };
    const std::uint32_t u0 = upper(0), u1 = upper(1), u2 = upper(2), u3 = upper(3);
    for (std::uint32_t i = 0; i < steps; ++i) {
      l0 = u0 * (l0 >> SymbolModel::kLengthShift);
      if (l0 < kMinLength) [[unlikely]] l0 = renormalized(0, l0);
      l1 = u1 * (l1 >> SymbolModel::kLengthShift);
      if (l1 < kMinLength) [[unlikely]] l1 = renormalized(1, l1);
      if constexpr (W > 2) {
        l2 = u2 * (l2 >> SymbolModel::kLengthShift);
        if (l2 < kMinLength) [[unlikely]] l2 = renormalized(2, l2);
      }
      if constexpr (W > 3) {
        l3 = u3 * (l3 >> SymbolModel::kLengthShift);
        if (l3 < kMinLength) [[unlikely]] l3 = renormalized(3, l3);
      }
    }
    std::uint32_t* const lengths[4] = {&l0, &l1, &l2, &l3};
    for (std::size_t j = 0; j < W; ++j) {
      if (left[j] == 0) continue;
      r[j].model->count(0, steps);
      left[j] -= steps;
      if (left[j] == 0) {
        r[j].encoder->length_ = *lengths[j];
        *lengths[j] = kIdleLength;
      }
    }
  }
}

void ArithmeticEncoder::encode_zero_runs(ZeroRun* runs, std::size_t count) {
  for (std::size_t first = 0; first < count; first += 4) {
    ZeroRun* const r = runs + first;
    switch (count - first) {
      case 1: r[0].encoder->encode_repeated(*r[0].model, 0, r[0].n); break;
      case 2: encode_zero_lanes<2>(r); break;
      case 3: encode_zero_lanes<3>(r); break;
      default: encode_zero_lanes<4>(r); break;
    }
  }
}

}  // namespace tmls::laz
