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
  // Its quantile (Wilson-Hilferty) inverts it in the upper tail the tests use.
  for (int dof : {2, 3, 9, 30})
    for (double p : {0.5, 0.975, 0.999}) EXPECT_NEAR(chi_square_cdf(dof, chi_square_quantile(dof, p)), p, 0.01 * (1 - p) + 1e-3);
  EXPECT_NEAR(noncentral_chi_square_cdf(3, 0.0, 7.81), chi_square_cdf(3, 7.81), 1e-14);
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
  // The leave-one-out test's own: three rows, its Wilson-Hilferty bound at 0.999
  // (docs/estimator.md section 10: MDB = 4.68 sigma).
  EXPECT_NEAR(chi_square_noncentrality(3, chi_square_quantile(3, 0.999), 0.8), 21.9, 0.05);
}

}  // namespace
}  // namespace tmls::nav
