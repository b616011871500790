#pragma once
// Numeric constants every layer shares.
#include <limits>

namespace tmls {

// A missing value: a gap in a plotted series, a statistic with too few samples.
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace tmls
