#pragma once
// LASzip's running median of five: the prediction of X and Y differences in the
// POINT14 item. The five values are kept sorted; a new value replaces the largest or
// the smallest one, alternately when it lands on the far side of the median, which is
// the format's definition (a decoder must repeat it exactly).
#include <cstdint>

namespace tmls::laz {

class StreamingMedian5 {
 public:
  std::int32_t get() const { return v_[2]; }
  void add(std::int32_t v) {
    if (high_) {
      // Drop the largest.
      if (v < v_[2]) {
        v_[4] = v_[3];
        v_[3] = v_[2];
        if (v < v_[0]) {
          v_[2] = v_[1];
          v_[1] = v_[0];
          v_[0] = v;
        } else if (v < v_[1]) {
          v_[2] = v_[1];
          v_[1] = v;
        } else {
          v_[2] = v;
        }
      } else {
        if (v < v_[3]) {
          v_[4] = v_[3];
          v_[3] = v;
        } else {
          v_[4] = v;
        }
        high_ = false;
      }
    } else {
      // Drop the smallest.
      if (v_[2] < v) {
        v_[0] = v_[1];
        v_[1] = v_[2];
        if (v_[4] < v) {
          v_[2] = v_[3];
          v_[3] = v_[4];
          v_[4] = v;
        } else if (v_[3] < v) {
          v_[2] = v_[3];
          v_[3] = v;
        } else {
          v_[2] = v;
        }
      } else {
        if (v_[1] < v) {
          v_[0] = v_[1];
          v_[1] = v;
        } else {
          v_[0] = v;
        }
        high_ = true;
      }
    }
  }

 private:
  std::int32_t v_[5] = {0, 0, 0, 0, 0};
  bool high_ = true;
};

}  // namespace tmls::laz
