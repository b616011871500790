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

void ArithmeticEncoder::encode_zero_runs(ZeroRun* runs, std::size_t count) {
  constexpr std::size_t kLanes = 4;
  for (std::size_t first = 0; first < count; first += kLanes) {
    ZeroRun* const r = runs + first;
    const std::size_t w = count - first < kLanes ? count - first : kLanes;
    if (w == 1) {
      r[0].encoder->encode_repeated(*r[0].model, 0, r[0].n);
      continue;
    }
    // Per lane: the length, the upper bound of symbol 0 (d[1]) and the symbols left.
    // A lane with nothing left steps a length that stays put (2^15 (l >> 15) with the
    // low 15 bits of l clear), so that every step is the same for all lanes.
    constexpr std::uint32_t kIdleLength = 0xFFFF8000u, kIdleUpper = 1u << SymbolModel::kLengthShift;
    std::uint32_t length[kLanes], upper[kLanes], left[kLanes];
    for (std::size_t j = 0; j < kLanes; ++j) {
      left[j] = j < w ? r[j].n : 0;
      length[j] = left[j] > 0 ? r[j].encoder->length_ : kIdleLength;
    }
    for (;;) {
      // Steps within which no model changes its distribution and no run ends.
      std::uint32_t steps = 0xFFFFFFFFu;
      for (std::size_t j = 0; j < w; ++j) {
        if (left[j] == 0) continue;
        const std::uint32_t until = r[j].model->symbols_until_update();
        const std::uint32_t s = left[j] < until ? left[j] : until;
        steps = s < steps ? s : steps;
      }
      if (steps == 0xFFFFFFFFu) break;
      for (std::size_t j = 0; j < kLanes; ++j) upper[j] = left[j] > 0 ? r[j].model->distribution()[1] : kIdleUpper;
      for (std::uint32_t i = 0; i < steps; ++i) {
#pragma GCC unroll 4
        for (std::size_t j = 0; j < kLanes; ++j) {
          length[j] = upper[j] * (length[j] >> SymbolModel::kLengthShift);
          if (length[j] < kMinLength) [[unlikely]] {
            ArithmeticEncoder& e = *r[j].encoder;
            e.length_ = length[j];
            e.renormalize();
            length[j] = e.length_;
          }
        }
      }
      for (std::size_t j = 0; j < w; ++j) {
        if (left[j] == 0) continue;
        r[j].model->count(0, steps);
        left[j] -= steps;
        if (left[j] == 0) {
          r[j].encoder->length_ = length[j];
          length[j] = kIdleLength;
        }
      }
    }
  }
}

}  // namespace tmls::laz
