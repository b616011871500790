#pragma once
// A sensor's resolution: a reading rounded to its step (no rounding when step <= 0).
#include <cmath>

namespace tmls::sim {

inline double quantise(double value, double step) { return step > 0.0 ? std::round(value / step) * step : value; }

}  // namespace tmls::sim
