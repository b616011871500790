#include "tmls/nav/inclinometer_motion.hpp"

#include <algorithm>
#include <cmath>

#include "tmls/core/trajectory.hpp"

namespace tmls::nav {

bool InclinometerMotionOptions::validate(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(window_s > 0.0)) return fail("inclinometer_motion.window_s must be > 0");
  if (!(min_speed_m_s > 0.0)) return fail("inclinometer_motion.min_speed_m_s must be > 0");
  if (!(max_acceleration_m_s2 > 0.0)) return fail("inclinometer_motion.max_acceleration_m_s2 must be > 0");
  if (!(speed_half_window_s > 0.0)) return fail("inclinometer_motion.speed_half_window_s must be > 0");
  if (!(model_sigma_rad > 0.0)) return fail("inclinometer_motion.model_sigma_rad must be > 0");
  if (!(sigma_rescaling_probability > 0.5 && sigma_rescaling_probability < 1.0))
    return fail("inclinometer_motion.sigma_rescaling_probability must be in (0.5, 1)");
  if (sigma_rescaling_group < 1) return fail("inclinometer_motion.sigma_rescaling_group must be >= 1");
  if (max_sigma_rescaling < 0) return fail("inclinometer_motion.max_sigma_rescaling must be >= 0");
  return true;
}

double compensated_pitch(double mean_tan_tilt, double acceleration_m_s2) {
  // tan(theta) = tan(p) + a / (g cos p): one fixed-point step from cos p = 1 (eq. 16.2).
  const double a_g = acceleration_m_s2 / kStandardGravity_m_s2;
  const double p1 = std::atan(mean_tan_tilt - a_g);
  return std::atan(mean_tan_tilt - a_g / std::cos(p1));
}

namespace {

// Odometer distance at odometer time u (linear between samples, held beyond the ends).
double odometer_distance_at(const OdometerSeries& odo, double u, std::size_t& hint) {
  if (u <= odo.time_s.front()) return odo.distance_m.front();
  if (u >= odo.time_s.back()) return odo.distance_m.back();
  const std::size_t i = find_interval(odo.time_s, u, hint);
  hint = i;
  const double w = (u - odo.time_s[i]) / (odo.time_s[i + 1] - odo.time_s[i]);
  return odo.distance_m[i] + w * (odo.distance_m[i + 1] - odo.distance_m[i]);
}

}  // namespace

std::vector<MovingTilt> find_moving_tilts(const OdometerSeries& odo, double odometer_offset_s,
                                          const InclinometerSeries& inc, double zero_pitch_rad,
                                          double time_constant_s, double t_first, double t_last,
                                          const InclinometerMotionOptions& o) {
  std::vector<MovingTilt> out;
  if (!o.enabled || odo.size() < 2 || inc.size() < 2) return out;
  const double h = o.speed_half_window_s;
  std::size_t hint = 0;
  // Speed at survey time t (eq. 16.1): a central difference of the odometer distance.
  auto speed = [&](double t) {
    const double u = t - odometer_offset_s;
    const double d1 = odometer_distance_at(odo, u + h, hint);
    const double d0 = odometer_distance_at(odo, u - h, hint);
    return (d1 - d0) / (2.0 * h);
  };
  const double T = o.window_s;
  const double begin = std::max(t_first, odo.time_s.front() + odometer_offset_s) + h;
  const double end = std::min(t_last, odo.time_s.back() + odometer_offset_s) - h;
  for (double t0 = begin; t0 + T <= end; t0 += T) {
    const double t1 = t0 + T, tm = t0 + 0.5 * T;
    const double v0 = speed(t0), vm = speed(tm), v1 = speed(t1);
    if (std::min({std::abs(v0), std::abs(vm), std::abs(v1)}) < o.min_speed_m_s) continue;
    if (std::abs(vm - v0) > o.max_acceleration_m_s2 * 0.5 * T || std::abs(v1 - vm) > o.max_acceleration_m_s2 * 0.5 * T)
      continue;
    // The inclinometer's window, time_constant_s later: a first-order element's output
    // averaged over a window is its input's over the window that much earlier, to first
    // order in the input's curvature.
    const double i0 = t0 + time_constant_s, i1 = t1 + time_constant_s;
    auto it = std::lower_bound(inc.time_s.begin(), inc.time_s.end(), i0);
    double s1 = 0.0, s2 = 0.0;
    std::size_t n = 0;
    for (auto i = static_cast<std::size_t>(it - inc.time_s.begin()); i < inc.size() && inc.time_s[i] <= i1; ++i) {
      const double tan_theta = std::tan(inc.pitch_rad[i] - zero_pitch_rad);
      s1 += tan_theta;
      s2 += tan_theta * tan_theta;
      ++n;
    }
    if (n < 3) continue;
    MovingTilt m;
    m.window = TimeSpan{t0, t1};
    // Along-track acceleration, mean over the window: the speed's change (forward
    // travel; backwards the odometer's distance falls and so does the speed, a's sign
    // is that of the body's x axis either way).
    m.acceleration_m_s2 = (v1 - v0) / T;
    const double mean = s1 / static_cast<double>(n);
    const double var = std::max(s2 / static_cast<double>(n) - mean * mean, 0.0);
    m.incl_pitch_rad = compensated_pitch(mean, m.acceleration_m_s2);
    m.incl_sigma_rad = std::hypot(o.model_sigma_rad, std::sqrt(var / static_cast<double>(n)));
    m.incl_samples = n;
    out.push_back(m);
  }
  return out;
}

}  // namespace tmls::nav
