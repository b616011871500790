#include "tmls/core/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "tmls/core/angles.hpp"

namespace tmls {

void Trajectory::reserve(std::size_t n) {
  time_s.reserve(n);
  chainage_m.reserve(n);
  position_nav.reserve(n);
  attitude.reserve(n);
}

std::size_t find_interval(const std::vector<double>& time_s, double t, std::size_t hint) {
  const std::size_t n = time_s.size();
  if (n < 2) return 0;
  std::size_t i = std::min(hint, n - 2);
  // Short forward walk first: queries come in time order.
  for (int step = 0; step < 8; ++step) {
    if (time_s[i] <= t && t < time_s[i + 1]) return i;
    if (t >= time_s[i + 1] && i + 2 < n) {
      ++i;
    } else {
      break;
    }
  }
  if (t <= time_s.front()) return 0;
  if (t >= time_s.back()) return n - 2;
  auto it = std::upper_bound(time_s.begin(), time_s.end(), t);
  return static_cast<std::size_t>(it - time_s.begin()) - 1;
}

Attitude interpolate_attitude(const Attitude& a0, const Attitude& a1, double w) {
  Attitude a;
  a.heading = wrap_two_pi(a0.heading + w * wrap_pi(a1.heading - a0.heading));
  a.pitch = a0.pitch + w * (a1.pitch - a0.pitch);
  a.roll = a0.roll + w * wrap_pi(a1.roll - a0.roll);
  return a;
}

Pose interpolate_pose(const Trajectory& tr, double t, std::size_t* hint) {
  Pose pose;
  pose.time_s = t;
  const std::size_t n = tr.size();
  const bool has_ch = tr.has_chainage();
  if (n == 1 || t <= tr.time_s.front() || t >= tr.time_s.back()) {
    const std::size_t k = (n == 1 || t <= tr.time_s.front()) ? 0 : n - 1;
    pose.chainage_m = has_ch ? tr.chainage_m[k] : std::numeric_limits<double>::quiet_NaN();
    pose.position_nav = tr.position_nav[k];
    pose.attitude = tr.attitude[k];
    pose.R_nav_body = R_nav_from_attitude(pose.attitude);
    if (hint) *hint = k == 0 ? 0 : n - 2;
    return pose;
  }
  const std::size_t i = find_interval(tr.time_s, t, hint ? *hint : 0);
  if (hint) *hint = i;
  const double t0 = tr.time_s[i], t1 = tr.time_s[i + 1];
  const double w = (t - t0) / (t1 - t0);
  pose.chainage_m = has_ch ? tr.chainage_m[i] + w * (tr.chainage_m[i + 1] - tr.chainage_m[i])
                           : std::numeric_limits<double>::quiet_NaN();
  pose.position_nav = tr.position_nav[i] + w * (tr.position_nav[i + 1] - tr.position_nav[i]);
  pose.attitude = interpolate_attitude(tr.attitude[i], tr.attitude[i + 1], w);
  pose.R_nav_body = R_nav_from_attitude(pose.attitude);
  return pose;
}

}  // namespace tmls
