#pragma once
// Residual rows shared by the calibrations: value, predicted 1 sigma, and the flag
// "over 3 sigma" the reports print by id.
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "tmls/core/rotation.hpp"

namespace tmls::calib {

constexpr double kFlagSigmas = 3.0;

struct PointResidual {
  std::string id;
  Vec3 residual = Vec3::Zero();  // metres (points) or radians (angles)
  Vec3 sigma = Vec3::Zero();     // predicted 1 sigma of each component
  double max_normalised = 0.0;   // max |residual_k / sigma_k|
  bool flagged = false;          // max_normalised > kFlagSigmas
};

inline PointResidual make_residual(std::string id, const Vec3& r, const Vec3& sigma) {
  PointResidual p{std::move(id), r, sigma, 0.0, false};
  for (int k = 0; k < 3; ++k)
    if (sigma[k] > 0.0) p.max_normalised = std::max(p.max_normalised, std::abs(r[k]) / sigma[k]);
  p.flagged = p.max_normalised > kFlagSigmas;
  return p;
}

// Upper 99 % point of chi-square with `dof` degrees of freedom (Wilson-Hilferty),
// for "the residuals are larger than the a-priori noise" warnings.
inline double chi2_upper_99(int dof) {
  if (dof <= 0) return 0.0;
  const double k = dof, z = 2.3263;
  const double a = 2.0 / (9.0 * k);
  const double c = 1.0 - a + z * std::sqrt(a);
  return k * c * c * c;
}

}  // namespace tmls::calib
