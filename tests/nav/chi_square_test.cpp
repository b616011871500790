// The distributions behind the adjustment's tests (docs/estimator.md sections 9-10).
#include "tmls/nav/chi_square.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace tmls::nav {
namespace {

// Two degrees of freedom have the closed form 1 - exp(-x/2); one is the two-sided normal.
TEST(ChiSquare, DistributionFunctionMatchesClosedForms) {
  for (double x : {0.01, 0.5, 2.0, 5.99, 13.8, 40.0}) {
    EXPECT_NEAR(chi_square_cdf(2, x), 1.0 - std::exp(-0.5 * x), 1e-12) << x;
    EXPECT_NEAR(chi_square_cdf(1, x), std::erf(std::sqrt(0.5 * x)), 1e-12) << x;
  }
  EXPECT_EQ(chi_square_cdf(3, 0.0), 0.0);
  EXPECT_NEAR(noncentral_chi_square_cdf(3, 0.0, 7.81), chi_square_cdf(3, 7.81), 1e-14);
}

// The quantile inverts the distribution function in both tails: the lower one bounds
// the variance factor from below (docs/estimator.md section 9), where Wilson-Hilferty
// is poor at few degrees of freedom (at 2: P(X <= its 0.025 point) = 0.013).
TEST(ChiSquare, QuantileInvertsTheDistributionFunctionInBothTails) {
  for (double p : {0.0005, 0.025, 0.5, 0.975, 0.999}) {
    // One degree of freedom: the square of the normal's (1 + p) / 2 point.
    const double z = normal_quantile(0.5 * (1.0 + p));
    EXPECT_NEAR(chi_square_quantile(1, p) / (z * z), 1.0, 1e-8) << p;
    // Two: -2 ln(1 - p).
    EXPECT_NEAR(chi_square_quantile(2, p) / (-2.0 * std::log1p(-p)), 1.0, 1e-11) << p;
    for (int dof : {1, 2, 3, 9, 30, 200, 1000})
      EXPECT_NEAR(chi_square_cdf(dof, chi_square_quantile(dof, p)), p, 1e-12 + 1e-10 * p) << dof << " " << p;
    // Beyond 1000 degrees of freedom Wilson-Hilferty, which is close there.
    EXPECT_NEAR(chi_square_cdf(5000, chi_square_quantile(5000, p)) / p, 1.0, 0.01) << p;
  }
  // Tabulated values.
  EXPECT_NEAR(chi_square_quantile(3, 0.999), 16.2662, 1e-4);
  EXPECT_NEAR(chi_square_quantile(1, 0.999), 10.8276, 1e-4);
  EXPECT_NEAR(chi_square_quantile(10, 0.025), 3.24697, 1e-5);
  EXPECT_EQ(chi_square_quantile(3, 0.0), 0.0);
  EXPECT_TRUE(std::isinf(chi_square_quantile(3, 1.0)));
}

// Baarda's lambda0 of the one-dimensional test, alpha = 0.001, power 0.8: the normal
// shift (3.2905 + 0.8416)^2 = 17.07; more degrees of freedom need a larger one.
TEST(ChiSquare, NoncentralityIsBaardasLambda0) {
  const double critical_1 = 10.8276;  // chi-square(1) 0.999 quantile, 3.2905^2
  const double lambda1 = chi_square_noncentrality(1, critical_1, 0.8);
  EXPECT_NEAR(lambda1, 17.07, 0.01);
  EXPECT_NEAR(1.0 - noncentral_chi_square_cdf(1, lambda1, critical_1), 0.8, 1e-6);
  // One dimension by the normal directly: P(|Z + sqrt(lambda)| > 3.2905).
  const double d = std::sqrt(lambda1), c = std::sqrt(critical_1);
  EXPECT_NEAR(0.5 * std::erfc((c - d) / std::sqrt(2.0)) + 0.5 * std::erfc((c + d) / std::sqrt(2.0)), 0.8, 1e-6);
  const double critical_3 = 16.2662;  // chi-square(3) 0.999 quantile
  const double lambda3 = chi_square_noncentrality(3, critical_3, 0.8);
  EXPECT_GT(lambda3, lambda1 + 3.0);
  EXPECT_NEAR(1.0 - noncentral_chi_square_cdf(3, lambda3, critical_3), 0.8, 1e-6);
  // The leave-one-out test's own: three rows, its bound at 0.999 (docs/estimator.md
  // section 10: MDB = 4.64 sigma).
  EXPECT_NEAR(chi_square_noncentrality(3, chi_square_quantile(3, 0.999), 0.8), lambda3, 1e-3 * lambda3);
}

}  // namespace
}  // namespace tmls::nav
