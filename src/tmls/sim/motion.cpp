#include "tmls/sim/motion.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"

namespace tmls::sim {

MotionProfile::MotionProfile(const MotionConfig& config, double cruise_speed_m_s)
    : config_(config), cruise_(cruise_speed_m_s) {
  if (!(cruise_ > 0.0 && cruise_ <= 3.0)) {
    throw InputError(fmt::format("motion: cruise speed {} m/s is outside (0, 3]", cruise_));
  }
  if (!(config.acceleration_m_s2 > 0.0) || !(config.deceleration_m_s2 > 0.0)) {
    throw InputError("motion: acceleration_m_s2 and deceleration_m_s2 must be > 0");
  }
  if (std::abs(config.speed_variation) >= 0.3) throw InputError("motion: speed_variation must be below 0.3");
  if (!(config.speed_variation_period_s > 0.0)) throw InputError("motion: speed_variation_period_s must be > 0");
  w1_ = kTwoPi / config.speed_variation_period_s;
  w2_ = kTwoPi / (0.41 * config.speed_variation_period_s);
  // Cosine ramp v = V/2 (1 - cos(pi u / Ta)): mean acceleration V / Ta.
  accel_time_ = cruise_ / config.acceleration_m_s2;
  accel_distance_ = 0.5 * cruise_ * accel_time_;
  cruise_begin_ = config.static_start_s + accel_time_;
  const double L = config.travel_length_m;
  // Stop ramp from v0 over v0 / d covers v0^2 / (2 d). Find the cruise time u with
  // accel + cruise(u) + stop(v(u)) = L (monotone in u because v > 0).
  auto remaining = [&](double u) {
    const double v = cruise_speed(u);
    return accel_distance_ + cruise_distance(u) + v * v / (2.0 * config.deceleration_m_s2) - L;
  };
  if (remaining(0.0) > 0.0) {
    throw InputError(fmt::format("motion: travel_length_m {} m is too short to reach {} m/s and stop", L, cruise_));
  }
  double lo = 0.0, hi = 1.0;
  while (remaining(hi) < 0.0) hi *= 2.0;
  for (int it = 0; it < 200 && hi - lo > 1e-12; ++it) {
    const double mid = 0.5 * (lo + hi);
    (remaining(mid) < 0.0 ? lo : hi) = mid;
  }
  const double u_end = 0.5 * (lo + hi);
  cruise_end_ = cruise_begin_ + u_end;
  cruise_end_distance_ = accel_distance_ + cruise_distance(u_end);
  decel_v0_ = cruise_speed(u_end);
  decel_time_ = decel_v0_ / config.deceleration_m_s2;
  motion_end_ = cruise_end_ + decel_time_;
  duration_ = motion_end_ + config.static_end_s;
}

double MotionProfile::cruise_distance(double u) const {
  const double a = config_.speed_variation;
  return cruise_ * (u + a * (1.0 - std::cos(w1_ * u)) / w1_ + 0.5 * a * (1.0 - std::cos(w2_ * u)) / w2_);
}
double MotionProfile::cruise_speed(double u) const {
  const double a = config_.speed_variation;
  return cruise_ * (1.0 + a * std::sin(w1_ * u) + 0.5 * a * std::sin(w2_ * u));
}
double MotionProfile::cruise_acceleration(double u) const {
  const double a = config_.speed_variation;
  return cruise_ * (a * w1_ * std::cos(w1_ * u) + 0.5 * a * w2_ * std::cos(w2_ * u));
}

double MotionProfile::distance(double t) const {
  const double t0 = config_.static_start_s;
  if (t <= t0) return 0.0;
  if (t < cruise_begin_) {
    const double u = t - t0;
    return 0.5 * cruise_ * (u - accel_time_ / kPi * std::sin(kPi * u / accel_time_));
  }
  if (t < cruise_end_) return accel_distance_ + cruise_distance(t - cruise_begin_);
  if (t < motion_end_) {
    const double u = t - cruise_end_;
    return cruise_end_distance_ + 0.5 * decel_v0_ * (u + decel_time_ / kPi * std::sin(kPi * u / decel_time_));
  }
  return config_.travel_length_m;
}

double MotionProfile::speed(double t) const {
  const double t0 = config_.static_start_s;
  if (t <= t0 || t >= motion_end_) return 0.0;
  if (t < cruise_begin_) return 0.5 * cruise_ * (1.0 - std::cos(kPi * (t - t0) / accel_time_));
  if (t < cruise_end_) return cruise_speed(t - cruise_begin_);
  return 0.5 * decel_v0_ * (1.0 + std::cos(kPi * (t - cruise_end_) / decel_time_));
}

double MotionProfile::acceleration(double t) const {
  const double t0 = config_.static_start_s;
  if (t <= t0 || t >= motion_end_) return 0.0;
  if (t < cruise_begin_) return 0.5 * cruise_ * kPi / accel_time_ * std::sin(kPi * (t - t0) / accel_time_);
  if (t < cruise_end_) return cruise_acceleration(t - cruise_begin_);
  return -0.5 * decel_v0_ * kPi / decel_time_ * std::sin(kPi * (t - cruise_end_) / decel_time_);
}

TruthModel::TruthModel(const ScenarioConfig& config)
    : alignment_(config.alignment),
      motion_(config.motion, config.cruise_speed_m_s),
      crab_(config.trolley, config.seed, config.motion.start_distance_m,
            config.motion.start_distance_m + config.motion.travel_length_m),
      motion_config_(config.motion),
      meta_(config.survey),
      start_s_(config.motion.start_distance_m),
      seed_(config.seed) {
  // Vibration phases from the seed (their own stream, so other draws do not shift them).
  std::mt19937_64 rng(config.seed ^ 0x7669627261746fULL);
  std::uniform_real_distribution<double> phase(0.0, kTwoPi);
  for (double& p : phase_) p = phase(rng);
}

double TruthModel::chainage_of_s(double s) const {
  return meta_.start_chainage_m + meta_.chainage_direction * (s - start_s_);
}
double TruthModel::s_of_chainage(double chainage_m) const {
  return start_s_ + (chainage_m - meta_.start_chainage_m) * meta_.chainage_direction;
}

Pose TruthModel::pose(double t) const {
  const double s = alignment_s(t);
  const AlignmentPoint a = alignment_.at(s);
  // Vibration while moving: sums of sines at f, 1.7 f and 2.9 f, scaled by speed, with
  // a base frequency of its own per axis so that the axes are not correlated.
  constexpr double kAxisFrequency[4] = {1.0, 1.13, 0.91, 1.27};
  const double scale = motion_.speed(t) / motion_.cruise_speed_m_s();
  auto wave = [&](int k) {
    const double f = motion_config_.vibration_frequency_hz * kAxisFrequency[k];
    return std::sin(kTwoPi * f * t + phase_[k]) + 0.5 * std::sin(kTwoPi * 1.7 * f * t + phase_[(k + 1) % 6]) +
           0.25 * std::sin(kTwoPi * 2.9 * f * t + phase_[(k + 2) % 6]);
  };
  Pose pose;
  pose.time_s = t;
  pose.chainage_m = chainage_of_s(s);
  pose.attitude.heading =
      wrap_two_pi(a.heading + crab_.crab_rad(s, a.curvature) + scale * motion_config_.vibration_heading_rad * wave(0));
  pose.attitude.pitch = a.pitch + scale * motion_config_.vibration_pitch_rad * wave(1);
  pose.attitude.roll = a.roll + scale * motion_config_.vibration_roll_rad * wave(2);
  pose.position_nav = a.position_nav;
  pose.position_nav.z() += scale * motion_config_.vibration_vertical_m * wave(3);
  pose.R_nav_body = R_nav_from_attitude(pose.attitude);
  return pose;
}

double TruthModel::crab_rad(double t) const {
  const double s = alignment_s(t);
  return crab_.crab_rad(s, alignment_.at(s).curvature);
}

Vec3 TruthModel::acceleration_nav(double t, const Vec3& lever_arm_body) const {
  constexpr double h = 1e-3;
  auto point = [&](double tt) {
    const Pose p = pose(tt);
    return Vec3(p.position_nav + p.R_nav_body * lever_arm_body);
  };
  return (point(t + h) - 2.0 * point(t) + point(t - h)) / (h * h);
}

}  // namespace tmls::sim
