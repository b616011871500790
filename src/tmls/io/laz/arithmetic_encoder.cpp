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

}  // namespace tmls::laz
