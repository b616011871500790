#include "tmls/nav/chi_square.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

namespace tmls::nav {

double normal_quantile(double p) {
  p = std::clamp(p, 1e-300, 1.0 - 1e-16);
  // Acklam's coefficients.
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01,  -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  const double p_low = 0.02425;
  double z;
  if (p < p_low) {
    const double q = std::sqrt(-2.0 * std::log(p));
    z = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else if (p <= 1.0 - p_low) {
    const double q = p - 0.5, r = q * q;
    z = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  } else {
    const double q = std::sqrt(-2.0 * std::log1p(-p));
    z = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  // One Newton (Halley) refinement against erfc.
  const double e = 0.5 * std::erfc(-z / std::sqrt(2.0)) - p;
  const double u = e * std::sqrt(2.0 * 3.14159265358979323846) * std::exp(0.5 * z * z);
  return z - u / (1.0 + 0.5 * z * u);
}

namespace {

// Wilson-Hilferty's cube-root normal approximation of the quantile.
double wilson_hilferty(double k, double p) {
  const double a = 2.0 / (9.0 * k);
  const double w = std::max(0.0, 1.0 - a + normal_quantile(p) * std::sqrt(a));
  return k * w * w * w;
}

// Above this many degrees of freedom Wilson-Hilferty is taken as it is: its relative
// error there is below 1e-4 at p in [1e-4, 1 - 1e-4].
constexpr int kExactQuantileMaxDof = 1000;

// The quantile by Newton's method on y = ln x, F(e^y) = p, with dF/dy = x f(x) =
// x^(k/2) e^(-x/2) / (2^(k/2) Gamma(k/2)), kept inside a bracket [lo, hi] of y that
// every step narrows (a step leaving it is replaced by the bracket's midpoint).
double exact_quantile(int dof, double p, double start) {
  const double k = static_cast<double>(dof);
  const double log_norm = 0.5 * k * std::log(2.0) + std::lgamma(0.5 * k);
  double lo = -700.0, hi = std::log(std::max(start, k) + 10.0);
  while (chi_square_cdf(dof, std::exp(hi)) < p) hi += 1.0;
  if (!(start > 0.0)) {
    // Below the mode F(x) ~ (x/2)^(k/2) / Gamma(k/2 + 1): its inverse is the start.
    start = 2.0 * std::exp((std::log(p) + std::lgamma(0.5 * k + 1.0)) / (0.5 * k));
  }
  double y = std::clamp(std::log(start), lo, hi);
  for (int i = 0; i < 200; ++i) {
    const double x = std::exp(y);
    const double F = chi_square_cdf(dof, x);
    (F < p ? lo : hi) = y;
    const double dF_dy = std::exp(0.5 * k * std::log(x) - 0.5 * x - log_norm);
    double next = dF_dy > 0.0 ? y - (F - p) / dF_dy : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - y) < 1e-13) return std::exp(next);
    y = next;
  }
  return std::exp(y);
}

}  // namespace

double chi_square_quantile(int dof, double p) {
  const int k = std::max(dof, 1);
  if (!(p > 0.0)) return 0.0;
  if (!(p < 1.0)) return std::numeric_limits<double>::infinity();
  const double start = wilson_hilferty(static_cast<double>(k), p);
  if (k > kExactQuantileMaxDof) return start;
  // The tests ask for a few (dof, p) pairs many times: each is solved once per thread.
  thread_local std::map<std::pair<int, double>, double> solved;
  const auto [it, fresh] = solved.try_emplace({k, p}, 0.0);
  if (fresh) it->second = exact_quantile(k, p, start);
  return it->second;
}

namespace {

// Regularised lower incomplete gamma P(a, x), a > 0, x >= 0.
double lower_gamma_regularised(double a, double x) {
  if (x <= 0.0) return 0.0;
  const double log_front = a * std::log(x) - x - std::lgamma(a);
  if (x < a + 1.0) {
    // Series: P = x^a e^-x / Gamma(a + 1) * sum_n x^n / ((a + 1) ... (a + n)).
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 1000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < std::abs(sum) * 1e-15) break;
    }
    return std::min(1.0, sum * std::exp(log_front));
  }
  // Continued fraction for Q = 1 - P (modified Lentz).
  const double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int n = 1; n < 1000; ++n) {
    const double an = -n * (n - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < 1e-15) break;
  }
  return std::max(0.0, 1.0 - std::exp(log_front) * h);
}

}  // namespace

double chi_square_cdf(int dof, double x) { return lower_gamma_regularised(0.5 * std::max(dof, 1), 0.5 * x); }

double noncentral_chi_square_cdf(int dof, double lambda, double x) {
  if (lambda <= 0.0) return chi_square_cdf(dof, x);
  const double mu = 0.5 * lambda;  // Poisson mean
  const int last = static_cast<int>(mu + 12.0 * std::sqrt(mu + 1.0) + 30.0);
  double sum = 0.0;
  for (int j = 0; j <= last; ++j) {
    const double weight = std::exp(-mu + j * std::log(mu) - std::lgamma(j + 1.0));
    sum += weight * lower_gamma_regularised(0.5 * std::max(dof, 1) + j, 0.5 * x);
  }
  return std::clamp(sum, 0.0, 1.0);
}

double chi_square_noncentrality(int dof, double critical, double power) {
  // The power 1 - F(critical; dof, lambda) grows with lambda: bisection.
  double lo = 0.0, hi = 1.0;
  while (1.0 - noncentral_chi_square_cdf(dof, hi, critical) < power && hi < 1e4) hi *= 2.0;
  for (int i = 0; i < 60 && hi - lo > 1e-7 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (1.0 - noncentral_chi_square_cdf(dof, mid, critical) < power ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace tmls::nav
