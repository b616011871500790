#pragma once
// Statistics of a sample of numbers, for the patterns of residuals along a survey.
#include <vector>

namespace tmls {

// Pearson correlation coefficient of y against x; 0 for fewer than 3 pairs or when
// either does not vary.
double correlation(const std::vector<double>& x, const std::vector<double>& y);

// Root mean square (0 for none).
double rms(const std::vector<double>& v);

// max - min (0 for none).
double spread(const std::vector<double>& v);

}  // namespace tmls
