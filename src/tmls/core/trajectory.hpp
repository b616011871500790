#pragma once
// A trajectory of the track centre (b frame, SPEC 1): the data that the estimator
// produces and georeferencing, evaluation and the report consume. Data only; the
// CSV form is in io/trajectory_csv.hpp.
#include <cstddef>
#include <vector>

#include "tmls/core/rotation.hpp"

namespace tmls {

struct Trajectory {
  std::vector<double> time_s;        // survey time, strictly rising
  std::vector<double> chainage_m;    // SPEC 1; may be empty (a reference trajectory)
  std::vector<Vec3> position_nav;    // track centre in n (E, N, U), metres
  std::vector<Attitude> attitude;    // b in n, radians
  std::vector<Vec3> sigma_nav;       // 1-sigma (E, N, U), metres; empty when unknown

  std::size_t size() const { return time_s.size(); }
  bool empty() const { return time_s.empty(); }
  bool has_chainage() const { return !chainage_m.empty(); }
  bool has_sigma() const { return !sigma_nav.empty(); }
  void reserve(std::size_t n);
};

// The pose of b at one instant.
struct Pose {
  double time_s = 0.0;
  double chainage_m = 0.0;       // NaN when the trajectory has none
  Vec3 position_nav = Vec3::Zero();
  Attitude attitude;
  Mat3 R_nav_body = Mat3::Identity();
};

// Index i with time_s[i] <= t < time_s[i+1] (clamped to [0, size-2]); `hint` is the
// index found last time, so that walking through time-ordered queries is O(1) each.
// Times: rising, any column with size(), front(), back() and operator[] (a
// std::vector<double>, the INS's DecimalColumn).
template <class Times>
std::size_t find_interval(const Times& time_s, double t, std::size_t hint = 0) {
  const std::size_t n = time_s.size();
  if (n < 2) return 0;
  std::size_t i = hint < n - 2 ? hint : n - 2;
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
  // The first time after t (as std::upper_bound halves), less one.
  std::size_t first = 0, len = n;
  while (len > 0) {
    const std::size_t half = len / 2;
    if (t < time_s[first + half]) {
      len = half;
    } else {
      first += half + 1;
      len -= half + 1;
    }
  }
  return first - 1;
}

// Attitude a fraction w of the way from a0 to a1, angle by angle (heading across the
// 0/360 wrap, roll across +-180).
Attitude interpolate_attitude(const Attitude& a0, const Attitude& a1, double w);

// Pose at time t, linear between epochs (attitude angle by angle, heading across the
// 0/360 wrap). Outside the span the end epoch is returned. Requires size() >= 1.
Pose interpolate_pose(const Trajectory& trajectory, double t, std::size_t* hint = nullptr);

// The two forms interpolate_pose takes, for the streamed forms (core/pose_cursor.hpp):
// the pose of one epoch at time t, and the pose at t a fraction (t - t0) / (t1 - t0)
// of the way from the epoch at t0 to the one at t1. The chainage is NaN without it.
Pose pose_at_epoch(double t, double chainage_m, const Vec3& position_nav, const Attitude& attitude, bool has_chainage);
Pose pose_between(double t, double t0, double t1, double chainage0_m, double chainage1_m, const Vec3& position0_nav,
                  const Vec3& position1_nav, const Attitude& attitude0, const Attitude& attitude1, bool has_chainage);

}  // namespace tmls
