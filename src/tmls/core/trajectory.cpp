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

Attitude interpolate_attitude(const Attitude& a0, const Attitude& a1, double w) {
  Attitude a;
  a.heading = wrap_two_pi(a0.heading + w * wrap_pi(a1.heading - a0.heading));
  a.pitch = a0.pitch + w * (a1.pitch - a0.pitch);
  a.roll = a0.roll + w * wrap_pi(a1.roll - a0.roll);
  return a;
}

Pose pose_at_epoch(double t, double chainage_m, const Vec3& position_nav, const Attitude& attitude, bool has_chainage) {
  Pose pose;
  pose.time_s = t;
  pose.chainage_m = has_chainage ? chainage_m : std::numeric_limits<double>::quiet_NaN();
  pose.position_nav = position_nav;
  pose.attitude = attitude;
  pose.R_nav_body = R_nav_from_attitude(pose.attitude);
  return pose;
}

Pose pose_between(double t, double t0, double t1, double chainage0_m, double chainage1_m, const Vec3& position0_nav,
                  const Vec3& position1_nav, const Attitude& attitude0, const Attitude& attitude1, bool has_chainage) {
  Pose pose;
  pose.time_s = t;
  const double w = (t - t0) / (t1 - t0);
  pose.chainage_m = has_chainage ? chainage0_m + w * (chainage1_m - chainage0_m)
                                 : std::numeric_limits<double>::quiet_NaN();
  pose.position_nav = position0_nav + w * (position1_nav - position0_nav);
  pose.attitude = interpolate_attitude(attitude0, attitude1, w);
  pose.R_nav_body = R_nav_from_attitude(pose.attitude);
  return pose;
}

Pose interpolate_pose(const Trajectory& tr, double t, std::size_t* hint) {
  const std::size_t n = tr.size();
  const bool has_ch = tr.has_chainage();
  if (n == 1 || t <= tr.time_s.front() || t >= tr.time_s.back()) {
    const std::size_t k = (n == 1 || t <= tr.time_s.front()) ? 0 : n - 1;
    if (hint) *hint = k == 0 ? 0 : n - 2;
    return pose_at_epoch(t, has_ch ? tr.chainage_m[k] : 0.0, tr.position_nav[k], tr.attitude[k], has_ch);
  }
  const std::size_t i = find_interval(tr.time_s, t, hint ? *hint : 0);
  if (hint) *hint = i;
  return pose_between(t, tr.time_s[i], tr.time_s[i + 1], has_ch ? tr.chainage_m[i] : 0.0,
                      has_ch ? tr.chainage_m[i + 1] : 0.0, tr.position_nav[i], tr.position_nav[i + 1], tr.attitude[i],
                      tr.attitude[i + 1], has_ch);
}

}  // namespace tmls
