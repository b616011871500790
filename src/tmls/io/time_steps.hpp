#pragma once
// The steps t[k] - t[k-1] of a time column (a std::vector<double> or the INS's
// DecimalColumn: anything with size() and operator[]): their median and the gaps, for
// the readers' checks (io/survey_csv.cpp) and `tmls info` (io/survey_summary.hpp).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "tmls/io/static_spans.hpp"

namespace tmls {

// The median of the steps: the one nth_element puts in the middle (rank (n-1)/2 of the
// size - 1 steps, from 0); 0 for fewer than two times.
template <class Times>
double median_step_sorting(const Times& t) {
  if (t.size() < 2) return 0.0;
  std::vector<double> dt(t.size() - 1);
  for (std::size_t k = 1; k < t.size(); ++k) dt[k - 1] = t[k] - t[k - 1];
  auto mid = dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2);
  std::nth_element(dt.begin(), mid, dt.end());
  return *mid;
}

// The same median without holding the steps (20 M of them at 2000 Hz over 10 km):
// non-negative doubles order as their bit patterns do, so the median's pattern is
// found 16 bits a pass, from the top, counting the steps that share the bits found.
// Times that do not rise are left to median_step_sorting.
template <class Times>
double median_step(const Times& t) {
  if (t.size() < 2) return 0.0;
  std::size_t rank = (t.size() - 1) / 2;  // of the median among the steps, from 0
  std::uint64_t found = 0;
  std::vector<std::size_t> count(std::size_t{1} << 16);
  for (int shift = 48; shift >= 0; shift -= 16) {
    std::fill(count.begin(), count.end(), 0);
    const std::uint64_t above = shift == 48 ? 0 : ~std::uint64_t{0} << (shift + 16);
    for (std::size_t k = 1; k < t.size(); ++k) {
      const double d = t[k] - t[k - 1];
      if (!(d >= 0.0) || std::signbit(d)) return median_step_sorting(t);  // not rising
      const auto bits = std::bit_cast<std::uint64_t>(d);
      if ((bits & above) == found) ++count[(bits >> shift) & 0xffff];
    }
    std::size_t digit = 0;
    while (rank >= count[digit]) rank -= count[digit++];
    found |= static_cast<std::uint64_t>(digit) << shift;
  }
  return std::bit_cast<double>(found);
}

// The median interval of a series for a summary: median_step, NaN for fewer than two times.
template <class Times>
double median_interval(const Times& t) {
  return t.size() < 2 ? std::numeric_limits<double>::quiet_NaN() : median_step(t);
}

// Steps longer than max_interval_s, from the time before each to the time after it.
template <class Times>
std::vector<TimeSpan> find_gaps(const Times& t, double max_interval_s) {
  std::vector<TimeSpan> gaps;
  for (std::size_t i = 0; i + 1 < t.size(); ++i)
    if (t[i + 1] - t[i] > max_interval_s) gaps.push_back({t[i], t[i + 1]});
  return gaps;
}

}  // namespace tmls
