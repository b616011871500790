#include "tmls/nav/odometer_slips.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include <Eigen/Dense>

namespace tmls::nav {

bool OdometerSlipOptions::validate(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(min_step_m >= 0.0)) return fail("odometer slip: min_step_m must be >= 0");
  if (!(gap_half_width_s > 0.0)) return fail("odometer slip: gap_half_width_s must be > 0");
  if (!(window_s > 0.0)) return fail("odometer slip: window_s must be > 0");
  if (!(model_sigma_m >= 0.0)) return fail("odometer slip: model_sigma_m must be >= 0");
  if (!(min_significance > 0.0)) return fail("odometer slip: min_significance must be > 0");
  if (!(stride_s > 0.0 && stride_s <= 0.5 * gap_half_width_s))
    return fail("odometer slip: stride_s must be in (0, gap_half_width_s / 2]");
  return true;
}

namespace {

// Columns of eq. 15.1: the cubic (in tau / L) and the step.
constexpr int kSlipFitColumns = 5;
using SlipRow = Eigen::Matrix<double, kSlipFitColumns, 1>;
using SlipNormal = Eigen::Matrix<double, kSlipFitColumns, kSlipFitColumns>;
// Candidates whose screened step is below this fraction of min_step are not fitted.
constexpr double kScreenFraction = 0.25;
// The fewest samples on either side of the gap (a cubic has four coefficients).
constexpr std::size_t kMinSideSamples = 4;

// Eq. 15.1 around one centre.
struct SlipFit {
  bool ok = false;
  double centre_s = 0.0;
  double reference_m = 0.0;   // d of the first sample read (the fit is of d - reference)
  double length_s = 1.0;      // L = g + W, tau is scaled by it
  SlipRow beta = SlipRow::Zero();
  double step_m = 0.0;        // A
  double sigma_m = 0.0;       // eq. 15.2
  double scatter_m2 = 0.0;    // s^2
  std::size_t first = 0, last = 0;  // samples [first, last) within g + W of the centre
  double smooth(double t) const {  // the body's motion c0 + c1 tau + ... (reference added)
    const double u = (t - centre_s) / length_s;
    return reference_m + beta(0) + u * (beta(1) + u * (beta(2) + u * beta(3)));
  }
};

SlipRow slip_row(double u, bool after) {
  SlipRow x;
  x << 1.0, u, u * u, u * u * u, after ? 1.0 : 0.0;
  return x;
}

// first: a hint, the first sample at or after centre - L (advanced, never moved back).
SlipFit fit_slip(const OdometerSeries& odo, double centre_s, const OdometerSlipOptions& o, std::size_t& first) {
  SlipFit f;
  f.centre_s = centre_s;
  const double g = o.gap_half_width_s;
  f.length_s = g + o.window_s;
  const auto& t = odo.time_s;
  const auto& d = odo.distance_m;
  const std::size_t n = t.size();
  while (first < n && t[first] < centre_s - f.length_s) ++first;
  std::size_t last = first;
  while (last < n && t[last] <= centre_s + f.length_s) ++last;
  f.first = first;
  f.last = last;
  if (last - first < 2 * kMinSideSamples) return f;
  f.reference_m = d[first];
  SlipNormal N = SlipNormal::Zero();
  SlipRow b = SlipRow::Zero();
  std::size_t left = 0, right = 0;
  for (std::size_t i = first; i < last; ++i) {
    const double tau = t[i] - centre_s;
    if (std::abs(tau) < g) continue;
    const SlipRow x = slip_row(tau / f.length_s, tau > 0.0);
    N.selfadjointView<Eigen::Lower>().rankUpdate(x);
    b += x * (d[i] - f.reference_m);
    ++(tau > 0.0 ? right : left);
  }
  if (left < kMinSideSamples || right < kMinSideSamples) return f;
  const SlipNormal Nf = N.selfadjointView<Eigen::Lower>();
  const Eigen::LDLT<SlipNormal> ldlt(Nf);
  if (ldlt.info() != Eigen::Success) return f;
  f.beta = ldlt.solve(b);
  double rss = 0.0;
  for (std::size_t i = first; i < last; ++i) {
    const double tau = t[i] - centre_s;
    if (std::abs(tau) < g) continue;
    const double r = d[i] - f.reference_m - slip_row(tau / f.length_s, tau > 0.0).dot(f.beta);
    rss += r * r;
  }
  const std::size_t used = left + right;
  f.scatter_m2 = rss / static_cast<double>(used - kSlipFitColumns);
  SlipRow e = SlipRow::Zero();
  e(kSlipFitColumns - 1) = 1.0;
  const double n_aa = ldlt.solve(e)(kSlipFitColumns - 1);
  f.step_m = f.beta(kSlipFitColumns - 1);
  f.sigma_m = std::sqrt(std::max(f.scatter_m2 * n_aa, 0.0) + o.model_sigma_m * o.model_sigma_m);
  f.ok = std::isfinite(f.step_m) && std::isfinite(f.sigma_m);
  return f;
}

bool significant(const SlipFit& f, const OdometerSlipOptions& o) {
  return f.ok && std::abs(f.step_m) >= o.min_step_m && std::abs(f.step_m) >= o.min_significance * f.sigma_m;
}

// The time in the gap at which the odometer has counted half the step beyond the
// smooth motion (linear between samples); the centre where it never does.
double half_step_time(const OdometerSeries& odo, const SlipFit& f, double g) {
  const auto& t = odo.time_s;
  const auto& d = odo.distance_m;
  const double half = 0.5 * f.step_m;
  double t_prev = 0.0, r_prev = 0.0;
  bool have_prev = false;
  for (std::size_t i = f.first; i < f.last; ++i) {
    if (t[i] < f.centre_s - g) continue;
    if (t[i] > f.centre_s + g) break;
    const double r = d[i] - f.smooth(t[i]);  // the counted excess so far
    if (have_prev && (r - half) * (r_prev - half) <= 0.0 && r != r_prev)
      return t_prev + (t[i] - t_prev) * (half - r_prev) / (r - r_prev);
    t_prev = t[i];
    r_prev = r;
    have_prev = true;
  }
  return f.centre_s;
}

// A screen of eq. 15.1 for uniformly sampled stretches: A is linear in the distances,
// A = sum_k w_k d(c + k) over the samples c - K .. c + K of a centre sample c, with
// weights that depend only on the sample interval (the last row of (X'X)^-1 X').
// Candidates whose screened |A| is well below min_step need no fit of their own.
struct SlipScreen {
  double interval_s = 0.0;
  std::ptrdiff_t half = 0;      // K
  std::vector<double> weight;   // w_k, k = -K .. K
};

SlipScreen slip_screen(double interval_s, const OdometerSlipOptions& o) {
  SlipScreen s;
  s.interval_s = interval_s;
  const double g = o.gap_half_width_s, L = g + o.window_s;
  s.half = static_cast<std::ptrdiff_t>(std::floor(L / interval_s));
  SlipNormal N = SlipNormal::Zero();
  std::vector<SlipRow> rows;
  for (std::ptrdiff_t k = -s.half; k <= s.half; ++k) {
    const double tau = static_cast<double>(k) * interval_s;
    const SlipRow x = std::abs(tau) < g ? SlipRow::Zero() : slip_row(tau / L, tau > 0.0);
    rows.push_back(x);
    N += x * x.transpose();
  }
  const Eigen::LDLT<SlipNormal> ldlt(N);
  SlipRow e = SlipRow::Zero();
  e(kSlipFitColumns - 1) = 1.0;
  const SlipRow r = ldlt.solve(e);
  for (const SlipRow& x : rows) s.weight.push_back(r.dot(x));
  return s;
}

}  // namespace

std::vector<OdometerSlip> find_odometer_slips(const OdometerSeries& odo, const OdometerSlipOptions& o) {
  std::vector<OdometerSlip> out;
  if (o.min_step_m <= 0.0 || odo.size() < 2 * kMinSideSamples) return out;
  const double L = o.gap_half_width_s + o.window_s;
  const double t0 = odo.time_s.front() + L, t1 = odo.time_s.back() - L;
  if (!(t1 > t0)) return out;
  const auto& t = odo.time_s;
  const auto& d = odo.distance_m;
  const std::size_t n = odo.size();
  const double interval = (t.back() - t.front()) / static_cast<double>(n - 1);
  const SlipScreen screen = slip_screen(interval, o);
  const auto K = static_cast<std::size_t>(screen.half);
  const std::size_t stride = std::max<std::size_t>(1, static_cast<std::size_t>(std::floor(o.stride_s / interval)));
  std::size_t hint = 0;
  // Candidates whose screened step reaches a quarter of min_step are fitted; fitted
  // candidates less than L apart form one group. Of a group only the best fit (the
  // smallest scatter: the slip wholly in the gap, clean windows) is tested: a slip in
  // one of the windows makes a worse fit with a spurious step of its own.
  SlipFit best;
  bool in_group = false;
  double last_fitted_s = 0.0;
  auto close_group = [&] {
    if (!in_group) return;
    in_group = false;
    if (!significant(best, o)) return;
    std::size_t h = 0;
    SlipFit f = fit_slip(odo, half_step_time(odo, best, o.gap_half_width_s), o, h);
    if (!significant(f, o)) f = best;
    OdometerSlip slip;
    slip.time_s = half_step_time(odo, f, o.gap_half_width_s);
    slip.size_m = f.step_m;
    slip.sigma_m = f.sigma_m;
    slip.begin_s = f.centre_s - o.gap_half_width_s;
    slip.end_s = f.centre_s + o.gap_half_width_s;
    out.push_back(slip);
  };
  for (std::size_t c = 0; c < n; c += stride) {
    const double tc = t[c];
    if (tc < t0 || tc > t1) continue;
    // Uniform samples around c (to a tenth of the interval): the screen first.
    if (c >= K && c + K < n &&
        std::abs(t[c + K] - t[c - K] - 2.0 * static_cast<double>(K) * interval) < 0.1 * interval) {
      double a = 0.0;
      for (std::size_t k = 0; k <= 2 * K; ++k) a += screen.weight[k] * (d[c - K + k] - d[c]);
      if (std::abs(a) < kScreenFraction * o.min_step_m) continue;
    }
    if (in_group && tc - last_fitted_s > L) close_group();
    const SlipFit f = fit_slip(odo, tc, o, hint);
    if (!f.ok) continue;
    last_fitted_s = tc;
    if (!in_group || f.scatter_m2 < best.scatter_m2) best = f;
    in_group = true;
  }
  close_group();
  return out;
}

OdometerSeries remove_odometer_slips(const OdometerSeries& odo, const std::vector<OdometerSlip>& slips,
                                     const OdometerSlipOptions& o) {
  OdometerSeries out = odo;
  double removed = 0.0;  // the steps before the current sample
  std::size_t i = 0, hint = 0;
  const std::size_t n = odo.size();
  for (const OdometerSlip& s : slips) {
    for (; i < n && odo.time_s[i] < s.begin_s; ++i) out.distance_m[i] = odo.distance_m[i] - removed;
    const SlipFit f = fit_slip(odo, 0.5 * (s.begin_s + s.end_s), o, hint);
    for (; i < n && odo.time_s[i] <= s.end_s; ++i)
      out.distance_m[i] = (f.ok ? f.smooth(odo.time_s[i]) : odo.distance_m[i]) - removed;
    removed += s.size_m;
  }
  for (; i < n; ++i) out.distance_m[i] = odo.distance_m[i] - removed;
  return out;
}

}  // namespace tmls::nav
