#include "tmls/scan/georeference.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tmls::scan {

std::vector<double> path_chainage(const Trajectory& trajectory, double start_chainage_m, int chainage_direction) {
  std::vector<double> chainage(trajectory.size());
  double s = 0.0;
  for (std::size_t k = 0; k < trajectory.size(); ++k) {
    if (k > 0) {
      const Vec3 step = trajectory.position_nav[k] - trajectory.position_nav[k - 1];
      const Vec3 forward = forward_axis(R_nav_from_attitude(trajectory.attitude[k]));
      // SPEC 1: signed, falls while backing up.
      s += step.dot(forward) >= 0.0 ? step.norm() : -step.norm();
    }
    chainage[k] = start_chainage_m + chainage_direction * s;
  }
  return chainage;
}

Georeferencer::Georeferencer(const Trajectory& trajectory, const Calibration& calibration,
                             double start_chainage_m, int chainage_direction)
    : trajectory_(trajectory),
      R_body_scanner_(R_parent_from_mounting(calibration.scanner_boresight)),
      lever_arm_body_(calibration.scanner_lever_arm_body),
      time_offset_s_(calibration.scanner_time_offset_s),
      direction_(chainage_direction >= 0 ? 1 : -1) {
  if (trajectory.empty()) throw std::invalid_argument("georeferencing needs a trajectory with at least one epoch");
  if (trajectory.has_chainage()) {
    chainage_m_ = &trajectory.chainage_m;
  } else {
    own_chainage_m_ = path_chainage(trajectory, start_chainage_m, direction_);
    chainage_m_ = &own_chainage_m_;
  }
}

double Georeferencer::start_time_scanner_s() const { return trajectory_.time_s.front() - time_offset_s_; }
double Georeferencer::end_time_scanner_s() const { return trajectory_.time_s.back() - time_offset_s_; }

ScannerPose Georeferencer::epoch_pose(std::size_t k) const {
  const Attitude& att = trajectory_.attitude[k];
  const Mat3 R_nav_body = R_nav_from_attitude(att);
  // Level track frame: b with the roll taken out (C_L^n = R_z(-h) R_z(90) R_y(-p)),
  // so p_level = R_x(roll) p_body: a cross-section that does not turn with cant.
  const Mat3 R_level_body = rot_x(att.roll);
  ScannerPose pose;
  pose.R_nav_scanner = R_nav_body * R_body_scanner_;
  pose.origin_nav = trajectory_.position_nav[k] + R_nav_body * lever_arm_body_;
  pose.R_level_scanner = R_level_body * R_body_scanner_;
  pose.origin_level = R_level_body * lever_arm_body_;
  pose.chainage_m = (*chainage_m_)[k];
  return pose;
}

namespace {

// Makes `c` hold the interval around survey time t; returns the weight of p1.
inline double locate(const Trajectory& tr, double t, Georeferencer::Cursor& c,
                     const auto& epoch_pose) {
  // Still inside the interval: find_interval would return it from this hint.
  if (t >= c.t0 && t < c.t1) return std::clamp((t - c.t0) * c.inv_dt, 0.0, 1.0);
  const std::size_t n = tr.size();
  if (n == 1) {
    if (c.interval != 0) {
      c.interval = 0;
      c.p0 = c.p1 = epoch_pose(0);
      c.t0 = tr.time_s[0];
      c.inv_dt = 0.0;
    }
    return 0.0;
  }
  const std::size_t hint = c.interval == static_cast<std::size_t>(-1) ? 0 : c.interval;
  const std::size_t i = find_interval(tr.time_s, t, hint);
  if (i != c.interval) {
    if (c.interval != static_cast<std::size_t>(-1) && i == c.interval + 1) {
      c.p0 = c.p1;  // the usual step forward: one new epoch pose
    } else {
      c.p0 = epoch_pose(i);
    }
    c.p1 = epoch_pose(i + 1);
    c.interval = i;
    c.t0 = tr.time_s[i];
    c.t1 = tr.time_s[i + 1];
    c.inv_dt = 1.0 / (tr.time_s[i + 1] - tr.time_s[i]);
  }
  // Clamped: outside the span the end epoch, as interpolate_pose.
  return std::clamp((t - c.t0) * c.inv_dt, 0.0, 1.0);
}

// out = (o_a + w (o_b - o_a)) + (R_a + w (R_b - R_a)) (x, y, z): the operations of the
// Mat3/Vec3 expression in to_nav(), in Eigen's order, so the same doubles
// (georeference_test pins it): each element of R on its own; rows 0 and 1 of the
// product as Eigen's packets sum them, (r0 x + r1 y) + r2 z; row 2, outside the packet,
// as its unrolled sum, r0 x + (r1 y + r2 z).
inline void interpolated_map(const Mat3& R_a, const Mat3& R_b, const Vec3& o_a, const Vec3& o_b, double w, double x,
                             double y, double z, double out[3]) {
  auto element = [&](int i, int k) { return R_a(i, k) + w * (R_b(i, k) - R_a(i, k)); };
  for (int i = 0; i < 2; ++i) {
    out[i] = (o_a[i] + w * (o_b[i] - o_a[i])) + ((element(i, 0) * x + element(i, 1) * y) + element(i, 2) * z);
  }
  out[2] = (o_a[2] + w * (o_b[2] - o_a[2])) + (element(2, 0) * x + (element(2, 1) * y + element(2, 2) * z));
}

}  // namespace

ScannerPose Georeferencer::pose_at(double t_scanner, Cursor& cursor) const {
  const double t = t_scanner + time_offset_s_;
  const double w = locate(trajectory_, t, cursor, [this](std::size_t k) { return epoch_pose(k); });
  const ScannerPose& a = cursor.p0;
  const ScannerPose& b = cursor.p1;
  ScannerPose p;
  p.R_nav_scanner = a.R_nav_scanner + w * (b.R_nav_scanner - a.R_nav_scanner);
  p.origin_nav = a.origin_nav + w * (b.origin_nav - a.origin_nav);
  p.R_level_scanner = a.R_level_scanner + w * (b.R_level_scanner - a.R_level_scanner);
  p.origin_level = a.origin_level + w * (b.origin_level - a.origin_level);
  p.chainage_m = a.chainage_m + w * (b.chainage_m - a.chainage_m);
  return p;
}

Vec3 Georeferencer::to_nav(double t_scanner, const Vec3& p_scanner, Cursor& cursor, double* chainage_m) const {
  const double t = t_scanner + time_offset_s_;
  const double w = locate(trajectory_, t, cursor, [this](std::size_t k) { return epoch_pose(k); });
  const ScannerPose& a = cursor.p0;
  const ScannerPose& b = cursor.p1;
  if (chainage_m) *chainage_m = a.chainage_m + w * (b.chainage_m - a.chainage_m);
  const Mat3 R = a.R_nav_scanner + w * (b.R_nav_scanner - a.R_nav_scanner);
  return a.origin_nav + w * (b.origin_nav - a.origin_nav) + R * p_scanner;
}

std::size_t Georeferencer::transform(std::span<LasPoint> points, Cursor& cursor, std::span<Vec3> unrolled) const {
  const bool want_unrolled = !unrolled.empty();
  if (want_unrolled && unrolled.size() != points.size()) {
    throw std::invalid_argument("Georeferencer::transform: unrolled span of the wrong size");
  }
  const double t_first = trajectory_.time_s.front();
  const double t_last = trajectory_.time_s.back();
  std::size_t outside = 0;
  auto pose_of = [this](std::size_t k) { return epoch_pose(k); };
  for (std::size_t j = 0; j < points.size(); ++j) {
    LasPoint& pt = points[j];
    const double t = pt.gps_time + time_offset_s_;
    outside += (t < t_first || t > t_last) ? 1 : 0;
    const double w = locate(trajectory_, t, cursor, pose_of);
    const ScannerPose& a = cursor.p0;
    const ScannerPose& b = cursor.p1;
    // SPEC 1 / Han 2022 eq. 33: p_n = o_n(t) + R_nav_scanner(t) p_s, element by element
    // in registers (interpolated_map) rather than through a 3x3 temporary, whose
    // stores and overlapping reload stalled the loop (store forwarding).
    double p_nav[3];
    interpolated_map(a.R_nav_scanner, b.R_nav_scanner, a.origin_nav, b.origin_nav, w, pt.x, pt.y, pt.z, p_nav);
    const double chainage = a.chainage_m + w * (b.chainage_m - a.chainage_m);
    if (want_unrolled) {
      double p_level[3];
      interpolated_map(a.R_level_scanner, b.R_level_scanner, a.origin_level, b.origin_level, w, pt.x, pt.y, pt.z,
                       p_level);
      unrolled[j] = Vec3(chainage + direction_ * p_level[0], p_level[1], p_level[2]);
    }
    pt.x = p_nav[0];
    pt.y = p_nav[1];
    pt.z = p_nav[2];
    pt.gps_time = t;  // SPEC 3: GPS time in survey time
    pt.chainage_m = chainage;
  }
  return outside;
}

}  // namespace tmls::scan
