#pragma once
// Quantiles of the normal and chi-square distributions for the statistical tests of
// the adjustment (docs/estimator.md#gross-errors, #adjustment-statistics).
namespace tmls::nav {

// Standard normal quantile: P(Z <= z) = p, 0 < p < 1 (Acklam's rational approximation
// with one Newton step, relative error below 1e-9).
double normal_quantile(double p);

// Chi-square quantile with dof degrees of freedom: P(X <= x) = p, in both tails. Up to
// 1000 degrees of freedom it inverts chi_square_cdf (Newton's method from the
// Wilson-Hilferty value; relative error below 1e-12); above, Wilson-Hilferty itself
// (below 1e-4 there). 0 for p <= 0, infinity for p >= 1.
double chi_square_quantile(int dof, double p);

// Chi-square distribution function with dof degrees of freedom, P(X <= x): the
// regularised lower incomplete gamma function P(dof/2, x/2) (its series below a + 1,
// its continued fraction above; relative error below 1e-12).
double chi_square_cdf(int dof, double x);

// Non-central chi-square distribution function, dof degrees of freedom and
// non-centrality lambda: the Poisson(lambda/2) mixture of central ones,
// sum_j e^(-lambda/2) (lambda/2)^j / j! P(dof/2 + j, x/2).
double noncentral_chi_square_cdf(int dof, double lambda, double x);

// Baarda's non-centrality lambda0 of a test with dof degrees of freedom that rejects
// beyond `critical`: the lambda whose non-central chi-square exceeds `critical` with
// probability `power` (docs/estimator.md section 10, "Minimal detectable bias"). With
// dof 1, the critical value of alpha = 0.001 (10.83) and power 0.8 it is 17.07.
double chi_square_noncentrality(int dof, double critical, double power);

}  // namespace tmls::nav
