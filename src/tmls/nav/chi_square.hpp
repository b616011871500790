#pragma once
// Quantiles of the normal and chi-square distributions for the statistical tests of
// the adjustment (docs/estimator.md#gross-errors, #adjustment-statistics).
namespace tmls::nav {

// Standard normal quantile: P(Z <= z) = p, 0 < p < 1 (Acklam's rational approximation
// with one Newton step, relative error below 1e-9).
double normal_quantile(double p);

// Chi-square quantile with dof degrees of freedom: P(X <= x) = p (Wilson-Hilferty;
// within 1% of the exact value for dof >= 2 and p in [0.001, 0.999]).
double chi_square_quantile(int dof, double p);

}  // namespace tmls::nav
