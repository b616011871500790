#include "tmls/nav/synthetic.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <fmt/format.h>

#include "tmls/core/angles.hpp"
#include "tmls/nav/inclinometer_motion.hpp"

namespace tmls::nav {
namespace {

// Distance along the path against time: static, accelerate, cruise, decelerate, static.
struct Motion {
  double L, v, a, t0;
  double ta() const { return v / a; }
  double da() const { return 0.5 * v * v / a; }
  double tc() const { return (L - 2.0 * da()) / v; }
  double moving() const { return 2.0 * ta() + tc(); }
  double s(double t) const {
    const double u = t - t0;
    if (u <= 0.0) return 0.0;
    if (u < ta()) return 0.5 * a * u * u;
    if (u < ta() + tc()) return da() + v * (u - ta());
    if (u < moving()) {
      const double w = moving() - u;
      return L - 0.5 * a * w * w;
    }
    return L;
  }
};

struct PathPoint {
  Vec3 position;
  Attitude attitude;
};

// The track at arc length s (3D): horizontal heading piecewise (straight, arc,
// straight), constant grade, cant ramped over 10 m at the arc ends.
PathPoint path_at(const SyntheticOptions& o, double s) {
  const double pitch = std::atan(o.grade);
  const double c = std::cos(pitch);
  const double h0 = deg_to_rad(o.heading0_deg);
  const double k = o.arc_curvature_per_m;
  const double sig = s * c;  // horizontal arc length
  const double sig1 = o.arc_start_m * c, sig2 = (o.arc_start_m + o.arc_length_m) * c;
  double E = 0.0, N = 0.0, h = h0;
  auto straight = [&](double e0, double n0, double hh, double d) {
    E = e0 + d * std::sin(hh);
    N = n0 + d * std::cos(hh);
  };
  if (k == 0.0 || sig <= sig1) {
    straight(0.0, 0.0, h0, sig);
  } else {
    const double E1 = sig1 * std::sin(h0), N1 = sig1 * std::cos(h0);
    const double u = std::min(sig, sig2) - sig1;
    h = h0 + k * u;
    E = E1 + (std::cos(h0) - std::cos(h)) / k;
    N = N1 + (std::sin(h) - std::sin(h0)) / k;
    if (sig > sig2) straight(E, N, h, sig - sig2);
  }
  PathPoint p;
  p.position = Vec3(E, N, s * std::sin(pitch));
  p.attitude.heading = wrap_two_pi(h);
  p.attitude.pitch = pitch;
  double ramp = 0.0;
  if (k != 0.0) {
    const double a0 = o.arc_start_m, a1 = o.arc_start_m + o.arc_length_m;
    ramp = std::clamp(std::min(s - a0 + 5.0, a1 + 5.0 - s) / 10.0, 0.0, 1.0);
  }
  // SPEC 1: a curve to the right rolls positive.
  p.attitude.roll = (k > 0 ? 1.0 : -1.0) * std::asin(ramp * o.cant_m / 1.5);
  return p;
}

}  // namespace

SyntheticSurvey make_synthetic_survey(const SyntheticOptions& o) {
  SyntheticSurvey out;
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  Motion m{o.length_m, o.speed_m_s, o.accel_m_s2, o.static_s};
  const double duration = 2.0 * o.static_s + m.moving() + (o.reverse_segment ? 8.0 : 0.0);

  // Arc length against time, with an optional back-up of 2 m after half the path.
  const double t_rev = o.static_s + m.moving() / 2.0;
  auto s_at = [&](double t) {
    if (!o.reverse_segment || t < t_rev) return m.s(t);
    const double u = t - t_rev;
    const double s_rev = m.s(t_rev);
    if (u < 4.0) return s_rev - (1.0 - std::cos(kPi * u / 4.0));          // back 2 m
    if (u < 8.0) return s_rev - 2.0 + (1.0 - std::cos(kPi * (u - 4.0) / 4.0));  // and forward again
    return m.s(t - 8.0);
  };

  SurveyConfig& cfg = out.config;
  cfg.survey.name = "synthetic";
  cfg.calibration.imu_mounting = o.imu_mounting;
  cfg.calibration.inclinometer_zero_roll_rad = o.inclinometer_zero_roll_rad;
  cfg.calibration.inclinometer_zero_pitch_rad = o.inclinometer_zero_pitch_rad;
  cfg.calibration.scanner_lever_arm_body = Vec3(0.0, 0.0, 0.9);
  cfg.calibration.odometer_lever_arm_body =
      Vec3(0.0, std::isnan(o.declared_lever_arm_y_m) ? o.odometer_lever_arm_y_m : o.declared_lever_arm_y_m, 0.0);
  cfg.sensors.gyro_bias_rad_per_s = deg_to_rad(0.01) / 3600.0;
  cfg.sensors.angle_random_walk_rad_per_sqrt_s = deg_to_rad(0.02) / 60.0;
  cfg.sensors.heading_alignment_rad = deg_to_rad(0.06);
  cfg.sensors.level_alignment_rad = deg_to_rad(0.02);
  cfg.sensors.odometer_scale = 4.5e-4;
  cfg.sensors.inclinometer_static_rad = deg_to_rad(0.01);
  cfg.sensors.inclinometer_time_constant_s = 0.0;  // the synthetic inclinometer reads without delay
  cfg.sensors.control_point_m = 0.002;
  cfg.sensors.attitude_wander_rad = 0.0;  // the synthetic survey has no wander
  cfg.sensors.crab_wander_rad = 0.0;

  const Mat3 R_body_imu = R_parent_from_mounting(o.imu_mounting);
  const auto n_imu = static_cast<std::size_t>(std::floor(duration * o.imu_rate_hz)) + 1;
  out.data.imu.reserve(n_imu);
  if (o.keep_truth) out.truth.reserve(n_imu);
  double arw_h = 0.0, arw_p = 0.0;
  const double dt = 1.0 / o.imu_rate_hz;
  for (std::size_t j = 0; j < n_imu; ++j) {
    const double t = 100.0 + static_cast<double>(j) * dt;  // survey time does not start at 0
    const double s = s_at(t - 100.0);
    const PathPoint p = path_at(o, s);
    if (o.keep_truth) {
      out.truth.time_s.push_back(t);
      out.truth.chainage_m.push_back(s);
      out.truth.position_nav.push_back(p.position);
      out.truth.attitude.push_back(p.attitude);
    }
    if (j > 0 && o.arw_rad_sqrt_s > 0.0) {
      arw_h += o.arw_rad_sqrt_s * std::sqrt(dt) * gauss(rng);
      arw_p += o.arw_rad_sqrt_s * std::sqrt(dt) * gauss(rng);
    }
    const double u = t - 100.0;
    Attitude meas = p.attitude;
    meas.heading += o.heading_error_rad - o.gyro_z_bias_rad_s * u + arw_h + o.attitude_noise_rad * gauss(rng);
    meas.pitch += o.pitch_error_rad - o.gyro_y_bias_rad_s * u + arw_p + o.attitude_noise_rad * gauss(rng);
    meas.roll += o.roll_error_rad + o.roll_drift_rad_s * u + o.attitude_noise_rad * gauss(rng);
    meas.heading = wrap_two_pi(meas.heading);
    // The INS reports C_i^n = C_b^n C_i^b (SPEC 1).
    out.data.imu.push_back(t, attitude_from_R_nav(R_nav_from_attitude(meas) * R_body_imu));
  }
  // The wheel touches its rail at l = (0, y, 0) in b: its distance grows by the track
  // centre's step plus (omega x l)_x dt (SPEC 2), the body rotation taken exactly
  // between odometer epochs from the true attitude.
  const auto n_odo = static_cast<std::size_t>(std::floor(duration * o.odometer_rate_hz)) + 1;
  const Vec3 wheel(0.0, o.odometer_lever_arm_y_m, 0.0);
  double wheel_s = 0.0, s_prev = 0.0;
  Mat3 R_prev = R_nav_from_attitude(path_at(o, 0.0).attitude);
  for (std::size_t j = 0; j < n_odo; ++j) {
    const double t = 100.0 + static_cast<double>(j) / o.odometer_rate_hz;
    const double s_now = s_at(t - 100.0);
    const Mat3 R_now = R_nav_from_attitude(path_at(o, s_now).attitude);
    if (j > 0) {
      const Eigen::AngleAxisd aa(R_prev.transpose() * R_now);
      wheel_s += (s_now - s_prev) + (aa.angle() * aa.axis()).cross(wheel).x();
    }
    s_prev = s_now;
    R_prev = R_now;
    out.data.odometer.time_s.push_back(t);
    out.data.odometer.distance_m.push_back(wheel_s / (1.0 + o.odometer_scale) + o.odometer_noise_m * gauss(rng));
  }
  InclinometerSeries inc;
  const auto n_inc = static_cast<std::size_t>(std::floor(duration * o.inclinometer_rate_hz)) + 1;
  for (std::size_t j = 0; j < n_inc; ++j) {
    const double t = 100.0 + static_cast<double>(j) / o.inclinometer_rate_hz;
    const PathPoint p = path_at(o, s_at(t - 100.0));
    // The tilt of the specific force: the along-track acceleration a adds a / g to the
    // pitch's tangent (docs/estimator.md eq. 16.2); a by a central second difference.
    constexpr double h = 0.01;
    const double u = t - 100.0;
    const double a = (s_at(u + h) - 2.0 * s_at(u) + s_at(u - h)) / (h * h);
    const double tilt_pitch = std::atan(std::tan(p.attitude.pitch) + a / (kStandardGravity_m_s2 * std::cos(p.attitude.pitch)));
    inc.time_s.push_back(t);
    inc.roll_rad.push_back(p.attitude.roll + o.inclinometer_zero_roll_rad + o.inclinometer_noise_rad * gauss(rng));
    inc.pitch_rad.push_back(tilt_pitch + o.inclinometer_zero_pitch_rad + o.inclinometer_noise_rad * gauss(rng));
  }
  out.data.inclinometer = inc;

  // Targets: seen in the profile plane (x_s = 0) at the moment the trolley passes.
  const Vec3 lever = cfg.calibration.scanner_lever_arm_body;
  const Mat3 R_body_scanner = R_parent_from_mounting(cfg.calibration.scanner_boresight);
  auto add_target = [&](const std::string& id, double s, double side, TargetRole role) {
    // First time the path reaches s (moving forward).
    double lo = 0.0, hi = duration;
    for (int it = 0; it < 80; ++it) {
      const double mid = 0.5 * (lo + hi);
      (s_at(mid) < s ? lo : hi) = mid;
    }
    const double t = 100.0 + hi;
    const PathPoint p = path_at(o, s_at(hi));
    const Vec3 p_scanner(0.0, side * o.target_offset_m, o.target_height_m);
    const Vec3 target = p.position + R_nav_from_attitude(p.attitude) * (lever + R_body_scanner * p_scanner);
    Target tg;
    tg.id = id;
    tg.role = role;
    tg.position_nav = target + o.control_noise_m * Vec3(gauss(rng), gauss(rng), gauss(rng));
    out.data.targets.push_back(tg);
    TargetObservation ob;
    ob.id = id;
    ob.time_s = t - cfg.calibration.scanner_time_offset_s;
    ob.position_scanner = p_scanner + o.target_pick_noise_m * Vec3(gauss(rng), gauss(rng), gauss(rng));
    out.observations.push_back(ob);
  };
  int n = 0;
  for (double s : o.control_at_m) {
    ++n;
    if (o.control_pairs) {
      add_target(fmt::format("C{}L", n), s, 1.0, TargetRole::Control);
      add_target(fmt::format("C{}R", n), s, -1.0, TargetRole::Control);
    } else {
      add_target(fmt::format("C{}", n), s, n % 2 ? 1.0 : -1.0, TargetRole::Control);
    }
  }
  n = 0;
  for (double s : o.check_at_m) {
    ++n;
    add_target(fmt::format("K{}", n), s, n % 2 ? 1.0 : -1.0, TargetRole::Check);
  }
  std::sort(out.observations.begin(), out.observations.end(),
            [](const TargetObservation& a, const TargetObservation& b) { return a.time_s < b.time_s; });
  out.data.target_observations = out.observations;
  return out;
}

}  // namespace tmls::nav
