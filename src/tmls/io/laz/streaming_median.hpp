#pragma once
// LASzip's running median of five: the prediction of X and Y differences in the
// POINT14 item. The five values are kept sorted; a new value replaces the largest or
// the smallest one, alternately when it lands on the far side of the median, which is
// the format's definition (a decoder must repeat it exactly).
#include <algorithm>
#include <cstdint>

namespace tmls::laz {

class StreamingMedian5 {
 public:
  std::int32_t get() const { return v_[2]; }
  // Dropping the largest value (or the smallest) and inserting v into the four left
  // keeps them sorted: with u the four, new[0] = min(v, u0), new[i] = max(u[i-1],
  // min(v, u[i])), new[4] = max(u3, v). Minima and maxima, no branches: the side of
  // the median a difference falls on is a coin toss for the branch predictor. After
  // dropping the largest, the largest goes next again if v was below the median, else
  // the smallest; after dropping the smallest, the smallest goes next again if v was
  // above the median, else the largest.
  void add(std::int32_t v) {
    const std::int32_t* u = v_ + (high_ ? 0 : 1);
    const std::int32_t u0 = u[0], u1 = u[1], u2 = u[2], u3 = u[3];
    // high_: v < median; else v <= median (bit operations, no branch).
    const bool below = (v < v_[2]) | (!high_ & (v == v_[2]));
    v_[0] = std::min(v, u0);
    v_[1] = std::max(u0, std::min(v, u1));
    v_[2] = std::max(u1, std::min(v, u2));
    v_[3] = std::max(u2, std::min(v, u3));
    v_[4] = std::max(u3, v);
    high_ = below;
  }

 private:
  std::int32_t v_[5] = {0, 0, 0, 0, 0};
  bool high_ = true;
};

}  // namespace tmls::laz
