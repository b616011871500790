#include "tmls/nav/time_offsets.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "tmls/core/trajectory.hpp"
#include "tmls/nav/dead_reckoning.hpp"

namespace tmls::nav {

bool TimeOffsetOptions::validate(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(smoothing_half_width_s > 0.0)) return fail("smoothing_half_width_s must be > 0");
  if (!(min_acceleration_m_s2 > 0.0)) return fail("min_acceleration_m_s2 must be > 0");
  if (!(window_margin_s >= 0.0)) return fail("window_margin_s must be >= 0");
  if (!(min_speed_change_m_s > 0.0)) return fail("min_speed_change_m_s must be > 0");
  if (!(max_offset_s > 0.0)) return fail("max_offset_s must be > 0");
  if (!(initial_time_constant_s >= 0.0) || !(max_time_constant_s > initial_time_constant_s))
    return fail("the time constants must satisfy 0 <= initial < max");
  if (!(robust_threshold > 1.0)) return fail("robust_threshold must be > 1");
  if (!(max_sigma_s > 0.0)) return fail("max_sigma_s must be > 0");
  if (!(jackknife_block_s > 0.0)) return fail("jackknife_block_s must be > 0");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(scanner_probe_s > 0.0)) return fail("scanner_probe_s must be > 0");
  return true;
}

namespace {

constexpr double kGravityM_s2 = 9.80665;
// Steps of the numerical derivatives of the model in D and T (s).
constexpr double kDerivativeStepS = 5e-3;
// The grid of the odometer's acceleration and of the response (s), and how long it runs
// before a window (the response settles from standing still).
constexpr double kGridIntervalS = 0.005;
constexpr double kGridLeadS = 1.0;
// The jackknife needs at least this many blocks.
constexpr std::size_t kMinJackknifeBlocks = 6;
// Spacing of the coarse search of the total lag D before the Gauss-Newton (s).
constexpr double kSearchStepS = 0.02;
// Gauss-Newton stops when D and T move less than this (s), or after this many halvings
// of a step that does not lower the cost.
constexpr double kConvergedStepS = 1e-6;
constexpr int kMaxHalvings = 12;
// At most this step in D or T per iteration (s): the model is linear over less.
constexpr double kMaxStepS = 0.1;
// Huber's threshold in robust sigmas (95 % efficiency).
constexpr double kHuberThreshold = 1.345;
// The speed at a window's ends is the mean over this span (s).
constexpr double kSpeedSpanS = 1.0;
// The odometer's distance is looked up first within this many samples of the last lookup.
constexpr std::size_t kNearbySamples = 64;

// The triangle-smoothed odometer acceleration at survey time t: (s(t+h) - 2 s(t) + s(t-h)) / h^2.
double smoothed_acceleration(const std::function<double(double)>& distance_m, double t, double h) {
  return (distance_m(t + h) - 2.0 * distance_m(t) + distance_m(t - h)) / (h * h);
}

// A run of force epochs [begin, end) around one start or stop.
struct Window {
  std::size_t begin = 0, end = 0;
};

// Below this time constant (s) the inclinometer follows its input at once: x = u.
constexpr double kInstantResponseS = 1e-9;
// The responses the model keeps, one per time constant (the most recently used).
constexpr std::size_t kCachedResponses = 4;

// LP_T[a_odo](t - D) at the window epochs. The odometer's acceleration is taken once on
// a uniform grid of its own (so that its quantisation noise does not depend on D), the
// response runs on that grid, and D enters only where the smooth response is read.
// The response on the grid depends on T alone: it is kept for the last few T, which
// the coarse search (T held), the derivative in D and the jackknife's restarts share.
class DelayModel {
 public:
  DelayModel(const SpecificForceSeries& force, const std::vector<Window>& windows,
             const std::function<double(double)>& distance_m, double h, double max_offset_s)
      : force_(force), windows_(windows) {
    for (const Window& w : windows_) {
      Grid g;
      g.t0 = force.time_s[w.begin] - max_offset_s - kGridLeadS;
      const double t1 = force.time_s[w.end - 1] + max_offset_s + kGridIntervalS;
      const auto n = static_cast<std::size_t>(std::ceil((t1 - g.t0) / kGridIntervalS)) + 1;
      g.a.reserve(n);
      for (std::size_t i = 0; i < n; ++i)
        g.a.push_back(smoothed_acceleration(distance_m, g.t0 + static_cast<double>(i) * kGridIntervalS, h));
      grids_.push_back(std::move(g));
      rows_ += static_cast<Eigen::Index>(w.end - w.begin);
    }
  }

  // m = LP_T[a_odo](t_k - D) at the window epochs, in row order.
  Eigen::VectorXd response(double D, double T) {
    const std::vector<std::vector<double>>& x = lowpassed(T);
    Eigen::VectorXd m(rows_);
    Eigen::Index r = 0;
    for (std::size_t wi = 0; wi < windows_.size(); ++wi) {
      const Grid& g = grids_[wi];
      const std::vector<double>& xw = x[wi];
      for (std::size_t k = windows_[wi].begin; k < windows_[wi].end; ++k) {
        const double u = std::clamp((force_.time_s[k] - D - g.t0) / kGridIntervalS, 0.0,
                                    static_cast<double>(g.a.size() - 1));
        const auto i = std::min(static_cast<std::size_t>(u), g.a.size() - 2);
        const double f = u - static_cast<double>(i);
        m(r++) = xw[i] + f * (xw[i + 1] - xw[i]);
      }
    }
    return m;
  }
  Eigen::Index rows() const { return rows_; }

 private:
  struct Grid {
    double t0 = 0.0;
    std::vector<double> a;  // smoothed odometer acceleration every kGridIntervalS from t0
  };
  struct Response {
    double T = std::numeric_limits<double>::quiet_NaN();  // NaN: empty (equal to no T)
    std::uint64_t last_used = 0;
    std::vector<std::vector<double>> x;  // LP_T[a] on each window's grid
  };

  // Exact response of x' = (u - x) / T to u linear between grid epochs (first-order hold):
  // x1 = u1 + (x0 - u0) e - (u1 - u0) (T / dt) (1 - e), e = exp(-dt / T), started at rest
  // (x = u) kGridLeadS before the window.
  static void run_lowpass(const std::vector<double>& a, double T, std::vector<double>& x) {
    x.resize(a.size());
    if (T <= kInstantResponseS) {
      std::copy(a.begin(), a.end(), x.begin());
      return;
    }
    const double e = std::exp(-kGridIntervalS / T);
    const double hold = T / kGridIntervalS, one_minus_e = 1.0 - e;
    x[0] = a[0];
    for (std::size_t i = 1; i < a.size(); ++i) x[i] = a[i] + (x[i - 1] - a[i - 1]) * e - (a[i] - a[i - 1]) * hold * one_minus_e;
  }

  const std::vector<std::vector<double>>& lowpassed(double T) {
    ++clock_;
    for (Response& c : cache_)
      if (c.T == T) {
        c.last_used = clock_;
        return c.x;
      }
    Response& c = *std::min_element(cache_.begin(), cache_.end(),
                                    [](const Response& l, const Response& r) { return l.last_used < r.last_used; });
    c.T = T;
    c.last_used = clock_;
    c.x.resize(grids_.size());
    for (std::size_t wi = 0; wi < grids_.size(); ++wi) run_lowpass(grids_[wi].a, T, c.x[wi]);
    return c.x;
  }

  const SpecificForceSeries& force_;
  const std::vector<Window>& windows_;
  std::vector<Grid> grids_;
  Eigen::Index rows_ = 0;
  std::array<Response, kCachedResponses> cache_;
  std::uint64_t clock_ = 0;
};

// The linear parameters (G, b_w) for a response m, weighted: returns them in beta.
Eigen::VectorXd linear_fit(const Eigen::VectorXd& y, const Eigen::VectorXd& m, const Eigen::VectorXd& w,
                           const std::vector<Window>& windows) {
  const Eigen::Index p = 1 + static_cast<Eigen::Index>(windows.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(y.size(), p);
  A.col(0) = m;
  Eigen::Index r = 0;
  for (std::size_t wi = 0; wi < windows.size(); ++wi)
    for (std::size_t k = windows[wi].begin; k < windows[wi].end; ++k) A(r++, 1 + static_cast<Eigen::Index>(wi)) = 1.0;
  const Eigen::MatrixXd N = A.transpose() * w.asDiagonal() * A;
  return N.ldlt().solve(A.transpose() * w.asDiagonal() * y);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// The windows around the starts and stops among the epochs time_s (docs/estimator.md
// section 14): |a_odo| above the threshold, grown by the margin, kept where the speed
// changes (a start or a stop; a wheel slip leaves the speed as it was). Needs the
// epochs' times only, so that the specific force is formed where it is fitted.
std::vector<Window> find_windows(const std::vector<double>& time_s, const std::function<double(double)>& distance_m,
                                 const TimeOffsetOptions& o) {
  const std::size_t n = time_s.size();
  const double h = o.smoothing_half_width_s;
  std::vector<double> dts;
  dts.reserve(n);
  for (std::size_t k = 1; k < n; ++k) dts.push_back(time_s[k] - time_s[k - 1]);
  const double dt = median(std::move(dts));
  const double max_gap = 5.0 * dt;

  std::vector<char> moving(n, 0);
  for (std::size_t k = 0; k < n; ++k)
    moving[k] = std::abs(smoothed_acceleration(distance_m, time_s[k], h)) > o.min_acceleration_m_s2;
  std::vector<char> in(n, 0);
  {
    std::size_t lo = 0, hi = 0;
    for (std::size_t k = 0; k < n; ++k) {
      if (!moving[k]) continue;
      while (time_s[lo] < time_s[k] - o.window_margin_s) ++lo;
      hi = std::max(hi, k);
      while (hi + 1 < n && time_s[hi + 1] <= time_s[k] + o.window_margin_s) ++hi;
      for (std::size_t j = lo; j <= hi; ++j) in[j] = 1;
    }
  }
  auto speed = [&](double t0, double t1) { return (distance_m(t1) - distance_m(t0)) / (t1 - t0); };
  std::vector<Window> windows;
  for (std::size_t k = 0; k < n;) {
    if (!in[k]) {
      ++k;
      continue;
    }
    Window w{k, k + 1};
    while (w.end < n && in[w.end] && time_s[w.end] - time_s[w.end - 1] <= max_gap) ++w.end;
    k = w.end;
    // Keep h of data on each side for the triangle on the inclinometer.
    const double t0 = time_s[w.begin], t1 = time_s[w.end - 1];
    if (t1 - t0 < 2.0 * kSpeedSpanS + 2.0 * h) continue;
    const double dv = speed(t1 - kSpeedSpanS, t1) - speed(t0, t0 + kSpeedSpanS);
    if (std::abs(dv) >= o.min_speed_change_m_s) windows.push_back(w);
  }
  return windows;
}

// The epochs [begin, end) whose specific force the fit reads for the windows: the
// windows' own and those within the triangle's half-width h of them.
std::vector<Window> triangle_reach(const std::vector<double>& time_s, const std::vector<Window>& windows, double h) {
  std::vector<Window> reach;
  reach.reserve(windows.size());
  for (const Window& w : windows) {
    Window r = w;
    while (r.begin > 0 && time_s[w.begin] - time_s[r.begin - 1] < h) --r.begin;
    while (r.end < time_s.size() && time_s[r.end] - time_s[w.end - 1] < h) ++r.end;
    reach.push_back(r);
  }
  return reach;
}

// D, T, G and b_w over the windows (the header's model); force.force_m_s2 is read only
// within triangle_reach of the windows.
OdometerDelayFit fit_in_windows(const SpecificForceSeries& force, const std::vector<Window>& windows,
                                const std::function<double(double)>& distance_m, const TimeOffsetOptions& o) {
  OdometerDelayFit fit;
  const std::size_t n = force.time_s.size();
  const double h = o.smoothing_half_width_s;
  fit.windows = windows.size();
  if (windows.empty()) {
    fit.reason = fmt::format("no start or stop (speed change of {:.2f} m/s) with inclinometer data",
                             o.min_speed_change_m_s);
    return fit;
  }

  // The inclinometer side smoothed by the same triangle as the odometer's second difference.
  DelayModel delay(force, windows, distance_m, h, o.max_offset_s);
  const Eigen::Index rows = delay.rows();
  Eigen::VectorXd y(rows);
  {
    Eigen::Index r = 0;
    for (const Window& w : windows)
      for (std::size_t k = w.begin; k < w.end; ++k) {
        double sw = 0.0, sy = 0.0;
        for (std::size_t j = k; j-- > 0 && force.time_s[k] - force.time_s[j] < h;) {
          const double wt = 1.0 - (force.time_s[k] - force.time_s[j]) / h;
          sw += wt;
          sy += wt * force.force_m_s2[j];
        }
        for (std::size_t j = k + 1; j < n && force.time_s[j] - force.time_s[k] < h; ++j) {
          const double wt = 1.0 - (force.time_s[j] - force.time_s[k]) / h;
          sw += wt;
          sy += wt * force.force_m_s2[j];
        }
        sy += force.force_m_s2[k];
        sw += 1.0;
        y(r++) = sy / sw;
      }
  }
  fit.samples = static_cast<std::size_t>(rows);

  // Coarse search of D (the total lag, T held), then robust Gauss-Newton in D, T, G, b_w.
  double D = 0.0, T = o.initial_time_constant_s;
  Eigen::VectorXd w = Eigen::VectorXd::Ones(rows);
  // The residuals at (D, T) with G and b_w fitted under the weights w.
  auto residuals = [&](double d, double t, Eigen::VectorXd* beta_out = nullptr, Eigen::VectorXd* m_out = nullptr) {
    const Eigen::VectorXd m = delay.response(d, t);
    const Eigen::VectorXd beta = linear_fit(y, m, w, windows);
    Eigen::VectorXd res = y - beta(0) * m;
    Eigen::Index row = 0;
    for (std::size_t wi = 0; wi < windows.size(); ++wi)
      for (std::size_t k = windows[wi].begin; k < windows[wi].end; ++k) res(row++) -= beta(1 + static_cast<Eigen::Index>(wi));
    if (beta_out) *beta_out = beta;
    if (m_out) *m_out = m;
    return res;
  };
  auto abs_values = [](const Eigen::VectorXd& v) {
    std::vector<double> a(v.data(), v.data() + v.size());
    for (double& x : a) x = std::abs(x);
    return a;
  };
  {
    double best = std::numeric_limits<double>::infinity();
    const int steps = static_cast<int>(std::floor(o.max_offset_s / kSearchStepS));
    for (int i = -steps; i <= steps; ++i) {
      const double d = i * kSearchStepS;
      // Robust even here: a wheel slip is a large doublet in the odometer's acceleration.
      const double cost = median(abs_values(residuals(d, T)));
      if (cost < best) {
        best = cost;
        D = d;
      }
    }
  }
  // One Gauss-Newton step in (D, T) under the weights wt (G and b_w projected out),
  // halved until the weighted cost falls; false when no step lowers it.
  auto descend = [&](double& d, double& t, const Eigen::VectorXd& wt, double* moved_by) {
    const Eigen::VectorXd w_saved = w;
    w = wt;
    Eigen::VectorXd beta, m;
    const Eigen::VectorXd res = residuals(d, t, &beta, &m);
    const double cost = (w.array() * res.array().square()).sum();
    const Eigen::Index p = 3 + static_cast<Eigen::Index>(windows.size());
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(rows, p);
    const double t_lo = std::max(0.0, t - kDerivativeStepS);
    J.col(0) = beta(0) * (delay.response(d + kDerivativeStepS, t) - delay.response(d - kDerivativeStepS, t)) /
               (2.0 * kDerivativeStepS);
    J.col(1) = beta(0) * (delay.response(d, t + kDerivativeStepS) - delay.response(d, t_lo)) / (t + kDerivativeStepS - t_lo);
    J.col(2) = m;
    Eigen::Index row = 0;
    for (std::size_t wi = 0; wi < windows.size(); ++wi)
      for (std::size_t k = windows[wi].begin; k < windows[wi].end; ++k) J(row++, 3 + static_cast<Eigen::Index>(wi)) = 1.0;
    const Eigen::VectorXd step = (J.transpose() * w.asDiagonal() * J).ldlt().solve(J.transpose() * w.asDiagonal() * res);
    double sD = std::clamp(step(0), -kMaxStepS, kMaxStepS), sT = std::clamp(step(1), -kMaxStepS, kMaxStepS);
    bool moved = false;
    for (int halving = 0; halving < kMaxHalvings && !moved; ++halving, sD *= 0.5, sT *= 0.5) {
      const double d1 = d + sD, t1 = std::clamp(t + sT, 0.0, o.max_time_constant_s);
      const Eigen::VectorXd r1 = residuals(d1, t1);
      if ((w.array() * r1.array().square()).sum() < cost) {
        *moved_by = std::max(std::abs(sD), std::abs(t1 - t));
        d = d1;
        t = t1;
        moved = true;
      }
    }
    w = w_saved;
    return moved;
  };

  // A wheel slip is a doublet in the odometer's acceleration that the triangle and the
  // response spread over [t - h, t + h + 3T]: rows there go with a rejected one.
  std::vector<double> row_time(static_cast<std::size_t>(rows));
  {
    std::size_t row = 0;
    for (const Window& win : windows)
      for (std::size_t k = win.begin; k < win.end; ++k) row_time[row++] = force.time_s[k];
  }
  auto drop_around_rejected = [&](Eigen::VectorXd& wt, double t_const) {
    std::vector<char> rejected(row_time.size());
    for (std::size_t i = 0; i < row_time.size(); ++i) rejected[i] = wt(static_cast<Eigen::Index>(i)) == 0.0;
    for (std::size_t i = 0; i < row_time.size(); ++i) {
      if (!rejected[i]) continue;
      for (std::size_t j = i; j-- > 0 && row_time[j] >= row_time[i] - h;) wt(static_cast<Eigen::Index>(j)) = 0.0;
      for (std::size_t j = i + 1; j < row_time.size() && row_time[j] <= row_time[i] + h + 3.0 * t_const && row_time[j] > row_time[j - 1]; ++j)
        wt(static_cast<Eigen::Index>(j)) = 0.0;
    }
  };

  // Iteratively reweighted: Huber's weights until converged (convex: the residuals of a
  // wrong T at the ramps' kinks still pull), then Tukey's (a wheel slip's doublet drops out).
  bool converged = false, huber = true;
  for (int it = 0; it < o.max_iterations; ++it) {
    const Eigen::VectorXd r = residuals(D, T);
    const double scale = std::max(1.4826 * median(abs_values(r)), 1e-12);
    for (Eigen::Index i = 0; i < rows; ++i) {
      if (huber) {
        const double k = kHuberThreshold * scale;
        w(i) = std::abs(r(i)) <= k ? 1.0 : k / std::abs(r(i));
      } else {
        const double u = r(i) / (o.robust_threshold * scale);
        w(i) = std::abs(u) < 1.0 ? (1.0 - u * u) * (1.0 - u * u) : 0.0;
      }
    }
    if (!huber) drop_around_rejected(w, T);
    double moved_by = 0.0;
    if (!descend(D, T, w, &moved_by) || moved_by < kConvergedStepS) {
      if (!huber) {
        converged = true;
        break;
      }
      huber = false;
    }
  }
  if (!converged) {
    fit.reason = "the fit did not converge";
    return fit;
  }
  Eigen::VectorXd beta, m;
  const Eigen::VectorXd r = residuals(D, T, &beta, &m);
  const double sum_w = w.sum();
  fit.offset_s = D;
  fit.time_constant_s = T;
  fit.gain = beta(0);
  fit.residual_rms_m_s2 = std::sqrt((w.array() * r.array().square()).sum() / std::max(sum_w, 1.0));

  // Sigma by the delete-a-block jackknife: the residuals are correlated over the
  // triangle and the response (and the odometer's noise sits in the model's side too),
  // so the sigma of the least squares is too small; blocks longer than that are about
  // independent. var = (n-1)/n sum (D_b - mean D_b)^2, each D_b refitted without block b.
  const double block_s = std::max(o.jackknife_block_s, 2.0 * h + 3.0 * T);
  std::vector<std::pair<Eigen::Index, Eigen::Index>> blocks;  // [first, last) rows
  {
    Eigen::Index row = 0;
    for (const Window& win : windows) {
      Eigen::Index first = row;
      double t_first = force.time_s[win.begin];
      for (std::size_t k = win.begin; k < win.end; ++k, ++row)
        if (force.time_s[k] - t_first >= block_s) {
          blocks.emplace_back(first, row);
          first = row;
          t_first = force.time_s[k];
        }
      if (row > first) blocks.emplace_back(first, row);
    }
  }
  std::vector<double> d_b, t_b;
  for (const auto& [first, last] : blocks) {
    Eigen::VectorXd wb = w;
    wb.segment(first, last - first).setZero();
    double d = D, t = T, moved_by = 0.0;
    for (int it = 0; it < o.max_iterations && descend(d, t, wb, &moved_by) && moved_by >= kConvergedStepS; ++it) {
    }
    d_b.push_back(d);
    t_b.push_back(t);
  }
  auto jackknife_sigma = [](const std::vector<double>& v) {
    const double count = static_cast<double>(v.size());
    double mean = 0.0, ss = 0.0;
    for (double x : v) mean += x / count;
    for (double x : v) ss += (x - mean) * (x - mean);
    return std::sqrt((count - 1.0) / count * ss);
  };
  fit.jackknife_blocks = blocks.size();
  fit.sigma_s = jackknife_sigma(d_b);
  fit.time_constant_sigma_s = jackknife_sigma(t_b);
  if (blocks.size() < kMinJackknifeBlocks) {
    fit.reason = fmt::format("too little data around the starts and stops ({} blocks of {:.1f} s)", blocks.size(), block_s);
    return fit;
  }
  if (!(fit.sigma_s <= o.max_sigma_s)) {
    fit.reason = fmt::format("sigma {:.1f} ms above {:.1f} ms", fit.sigma_s * 1e3, o.max_sigma_s * 1e3);
    return fit;
  }
  if (std::abs(D) >= o.max_offset_s || T >= o.max_time_constant_s) {
    fit.reason = "the fit ran to the edge of its search";
    return fit;
  }
  fit.observable = true;
  return fit;
}

}  // namespace

OdometerDelayFit fit_odometer_delay(const SpecificForceSeries& force, const std::function<double(double)>& distance_m,
                                    const TimeOffsetOptions& o) {
  std::string err;
  if (!o.validate(&err)) throw std::invalid_argument("TimeOffsetOptions: " + err);
  if (force.time_s.size() < 3) {
    OdometerDelayFit fit;
    fit.reason = "no inclinometer data";
    return fit;
  }
  return fit_in_windows(force, find_windows(force.time_s, distance_m, o), distance_m, o);
}

namespace {

// The inclinometer's along-track specific force, epoch by epoch (along_track_specific_force).
class SpecificForce {
 public:
  SpecificForce(const SurveyConfig& config, const SurveyData& data)
      : inc_(*data.inclinometer),
        imu_(data.imu),
        R_body_imu_(R_parent_from_mounting(config.calibration.imu_mounting)),
        zero_pitch_rad_(config.calibration.inclinometer_zero_pitch_rad) {}

  // The series' epochs: the inclinometer's within the INS's span (none without two INS epochs).
  SpecificForceSeries epochs() {
    SpecificForceSeries out;
    if (imu_.size() < 2) return out;
    out.time_s.reserve(inc_.size());
    source_.clear();
    source_.reserve(inc_.size());
    for (std::size_t k = 0; k < inc_.size(); ++k) {
      const double t = inc_.time_s[k];
      if (t < imu_.time_s.front() || t > imu_.time_s.back()) continue;
      out.time_s.push_back(t);
      source_.push_back(k);
    }
    return out;
  }

  // y at the series' epoch e (of epochs(), in increasing e for the search's hint).
  double at(std::size_t e) {
    const std::size_t k = source_[e];
    const double t = inc_.time_s[k];
    const std::size_t i = find_interval(imu_.time_s, t, hint_);
    hint_ = i;
    const std::size_t j = std::min(i + 1, imu_.size() - 1);
    const double p0 = body_attitude(imu_.attitude_nav_imu(i), R_body_imu_).pitch;
    const double p1 = body_attitude(imu_.attitude_nav_imu(j), R_body_imu_).pitch;
    const double span = imu_.time_s[j] - imu_.time_s[i];
    const double pitch_ins = span > 0.0 ? p0 + (p1 - p0) * (t - imu_.time_s[i]) / span : p0;
    // f_x = a + g sin p in b (the inclinometer's pitch is atan2(f_x, |f_yz|), |f| = g).
    const double pitch_inc = inc_.pitch_rad[k] - zero_pitch_rad_;
    return kGravityM_s2 * (std::sin(pitch_inc) - std::sin(pitch_ins));
  }

 private:
  const InclinometerSeries& inc_;
  const ImuSeries& imu_;
  const Mat3 R_body_imu_;
  const double zero_pitch_rad_;
  std::vector<std::size_t> source_;  // the inclinometer epoch of each series epoch
  std::size_t hint_ = 0;
};

}  // namespace

SpecificForceSeries along_track_specific_force(const SurveyConfig& config, const SurveyData& data) {
  if (!data.inclinometer) return {};
  SpecificForce force(config, data);
  SpecificForceSeries out = force.epochs();
  out.force_m_s2.reserve(out.time_s.size());
  for (std::size_t e = 0; e < out.time_s.size(); ++e) out.force_m_s2.push_back(force.at(e));
  return out;
}

std::function<double(double)> odometer_distance(const SurveyConfig& config, const SurveyData& data) {
  const OdometerSeries& odo = data.odometer;
  const double offset = config.calibration.odometer_time_offset_s, scale = config.survey.grid_scale_factor;
  // The interval of the previous call is searched around first: the callers ask at
  // nearby times in turn (one caller at a time: the hint is the function's own state).
  return [&odo, offset, scale, hint = std::size_t{0}](double t_survey) mutable {
    const double t = t_survey - offset;
    const auto& ot = odo.time_s;
    if (ot.empty()) return 0.0;
    if (t <= ot.front()) return scale * odo.distance_m.front();
    if (t >= ot.back()) return scale * odo.distance_m.back();
    // The first sample after t, as over the whole series: every sample before lo is at
    // or before t and the one at hi (if any) after it.
    std::size_t lo = 0, hi = ot.size();
    if (ot[hint] <= t) {
      lo = hint;
      if (hint + kNearbySamples < hi && t < ot[hint + kNearbySamples]) hi = hint + kNearbySamples;
    } else {
      hi = hint + 1;
      if (hint >= kNearbySamples && ot[hint - kNearbySamples] <= t) lo = hint - kNearbySamples;
    }
    const auto it = std::upper_bound(ot.begin() + static_cast<std::ptrdiff_t>(lo), ot.begin() + static_cast<std::ptrdiff_t>(hi), t);
    const auto i = static_cast<std::size_t>(it - ot.begin()) - 1;
    hint = i;
    const double w = (t - ot[i]) / (ot[i + 1] - ot[i]);
    return scale * (odo.distance_m[i] + w * (odo.distance_m[i + 1] - odo.distance_m[i]));
  };
}

EstimatedQuantity estimate_odometer_time_offset(const SurveyConfig& config, const SurveyData& data,
                                                const TimeOffsetOptions& options, OdometerDelayFit* fit_out) {
  EstimatedQuantity q;
  q.declared = config.calibration.odometer_time_offset_s;
  q.value = q.declared;
  OdometerDelayFit fit;
  const OdometerSeries& odo = data.odometer;
  if (!data.inclinometer) {
    fit.reason = "no inclinometer";
  } else if (odo.size() >= 2) {
    // The windows from the epochs' times first, then the specific force only where the
    // fit reads it: the same fit as fit_odometer_delay(along_track_specific_force(...)),
    // without forming y over the cruise (docs/estimator.md section 14).
    std::string err;
    if (!options.validate(&err)) throw std::invalid_argument("TimeOffsetOptions: " + err);
    SpecificForce specific_force(config, data);
    SpecificForceSeries force = specific_force.epochs();
    if (force.time_s.size() < 3) {
      fit.reason = "no inclinometer data";
    } else {
      const std::function<double(double)> distance = odometer_distance(config, data);
      const std::vector<Window> windows = find_windows(force.time_s, distance, options);
      // Never read outside the reach: NaN there would show in the fit.
      force.force_m_s2.assign(force.time_s.size(), std::numeric_limits<double>::quiet_NaN());
      for (const Window& r : triangle_reach(force.time_s, windows, options.smoothing_half_width_s))
        for (std::size_t e = r.begin; e < r.end; ++e) force.force_m_s2[e] = specific_force.at(e);
      fit = fit_in_windows(force, windows, distance, options);
    }
  }
  if (fit.observable) {
    q.estimated = true;
    q.value = q.declared + fit.offset_s;
    q.sigma = fit.sigma_s;
  }
  if (fit_out) *fit_out = fit;
  return q;
}

void report_time_offsets(const SurveyConfig& config, const SurveyData& data, const TimeOffsetOptions& options,
                         AdjustmentStatistics& statistics, const std::function<void(const std::string&)>& warn) {
  EstimatedQuantity& odo = statistics.odometer_time_offset_s;
  odo = estimate_odometer_time_offset(config, data, options);
  if (odo.significant())
    warn(fmt::format("odometer time offset: {:.1f} ms +- {:.1f} ms from the starts and stops against the "
                     "inclinometer, {:.1f} ms declared in [calibration] odometer_time_offset_s (not applied: set it "
                     "there)",
                     odo.value * 1e3, odo.sigma * 1e3, odo.declared * 1e3));
  EstimatedQuantity& scan = statistics.scanner_time_offset_s;
  if (!scan.estimated) {
    scan = EstimatedQuantity{};
    scan.declared = config.calibration.scanner_time_offset_s;
    scan.value = scan.declared;
  }
  if (scan.significant())
    warn(fmt::format("scanner time offset: {:.1f} ms +- {:.1f} ms from the controls against speed (relative to the "
                     "odometer's declared offset), {:.1f} ms declared in [calibration] scanner_time_offset_s (not "
                     "applied: set it there)",
                     scan.value * 1e3, scan.sigma * 1e3, scan.declared * 1e3));
}

}  // namespace tmls::nav
