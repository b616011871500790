#include "tmls/nav/dead_reckoning.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/format.h>

#include "tmls/core/angles.hpp"

namespace tmls::nav {

Attitude body_attitude(const Attitude& attitude_nav_imu, const Mat3& R_body_imu) {
  // SPEC 1: C_b^n = C_i^n C_b^i with C_b^i = (C_i^b)'.
  return attitude_from_R_nav(R_nav_from_attitude(attitude_nav_imu) * R_body_imu.transpose());
}

DeadReckoningStream::DeadReckoningStream(const ImuSeries& imu, const OdometerSeries& odometer,
                                         const Mat3& R_body_imu, double grid_scale_factor,
                                         const Vec3& odometer_lever_arm_body, double odometer_time_offset_s)
    : imu_(imu),
      odometer_(odometer),
      R_imu_body_(R_body_imu.transpose()),
      scale_(grid_scale_factor),
      lever_(odometer_lever_arm_body),
      odometer_offset_s_(odometer_time_offset_s) {
  if (!imu_.time_s.empty() && odometer_.size() > 0) distance0_ = odometer_at(imu_.time_s.front());
  odo_hint_ = 0;
}

double DeadReckoningStream::odometer_at(double t_survey) {
  const double t = t_survey - odometer_offset_s_;  // odometer time
  const auto& ot = odometer_.time_s;
  const auto& od = odometer_.distance_m;
  if (ot.empty()) return 0.0;
  if (ot.size() == 1 || t <= ot.front()) return od.front();
  if (t >= ot.back()) return od.back();
  const std::size_t i = find_interval(ot, t, odo_hint_);
  odo_hint_ = i;
  const double w = (t - ot[i]) / (ot[i + 1] - ot[i]);
  return od[i] + w * (od[i + 1] - od[i]);
}

void DeadReckoningStream::set_heading_corrections(std::vector<HeadingCorrection> corrections) {
  corrections_ = std::move(corrections);
  std::stable_sort(corrections_.begin(), corrections_.end(),
                   [](const HeadingCorrection& a, const HeadingCorrection& b) { return a.epoch < b.epoch; });
  next_correction_ = 0;
  heading_correction_rad_ = 0.0;
}

bool DeadReckoningStream::next() {
  if (next_index_ >= imu_.size()) return false;
  const std::size_t j = next_index_++;
  previous_ = current_;
  DeadReckoningEpoch& e = current_;
  e.index = j;
  if (j >= buffer_first_ + buffer_size_) {
    buffer_first_ = j;
    buffer_size_ = std::min(kBuffer, imu_.size() - j);
    imu_.read(buffer_first_, buffer_size_, buffer_time_s_, buffer_attitude_);
  }
  e.time_s = buffer_time_s_[j - buffer_first_];
  while (next_correction_ < corrections_.size() && corrections_[next_correction_].epoch <= j)
    heading_correction_rad_ += corrections_[next_correction_++].size_rad;
  e.R_nav_body = R_nav_from_attitude(buffer_attitude_[j - buffer_first_]) * R_imu_body_;
  if (heading_correction_rad_ != 0.0) e.R_nav_body = rot_z(heading_correction_rad_) * e.R_nav_body;
  e.attitude = attitude_from_R_nav(e.R_nav_body);
  {
    // f = R_nav_body [1,0,0]' = (sin h cos p, cos h cos p, sin p) is R's first column; its
    // derivatives follow from f itself (cos p = |f_EN|), without another sin and cos.
    const Vec3 f = e.R_nav_body.col(0);
    const double cp = std::sqrt(f.x() * f.x() + f.y() * f.y());
    e.forward_nav = f;
    e.J_forward_heading = Vec3(f.y(), -f.x(), 0.0);
    if (cp > 1e-12) {
      e.J_forward_pitch = Vec3(-f.x() * f.z() / cp, -f.y() * f.z() / cp, cp);
    } else {  // pointing straight up or down: the heading is the attitude's
      const double sh = std::sin(e.attitude.heading), ch = std::cos(e.attitude.heading), sp = f.z();
      e.J_forward_pitch = Vec3(-sh * sp, -ch * sp, 0.0);
    }
  }
  const double wheel_distance = scale_ * (odometer_at(e.time_s) - distance0_);
  if (j == 0) {
    e.distance_m = 0.0;
    e.step_m = 0.0;
    e.wheel_step_m = 0.0;
    e.step_per_lever_arm_y = 0.0;
    e.position_nav = Vec3::Zero();
    e.heading_unwrapped = e.attitude.heading;
  } else {
    // Body rotation over the step (small angle: the skew part of R(j-1)' R(j)).
    const Mat3 dR = previous_.R_nav_body.transpose() * e.R_nav_body;
    const double theta_y = 0.5 * (dR(0, 2) - dR(2, 0)), theta_z = 0.5 * (dR(1, 0) - dR(0, 1));
    e.wheel_step_m = wheel_distance - wheel_distance_;
    e.step_per_lever_arm_y = scale_ * theta_z;
    e.step_m = e.wheel_step_m - scale_ * (theta_y * lever_.z() - theta_z * lever_.y());
    e.distance_m = previous_.distance_m + e.step_m;
    // Trapezoid on the forward axis (Han 2022 eq. 5, 22, second order).
    e.position_nav = previous_.position_nav + 0.5 * e.step_m * (previous_.forward_nav + e.forward_nav);
    e.heading_unwrapped = previous_.heading_unwrapped + wrap_pi(e.attitude.heading - previous_.attitude.heading);
  }
  wheel_distance_ = wheel_distance;
  return true;
}

std::vector<SensorGap> find_sensor_gaps(const ImuSeries& imu, const OdometerSeries& odometer, double max_gap_s) {
  std::vector<SensorGap> gaps;
  DecimalColumn::Reader imu_time(imu.time_s);
  for (std::size_t i = 1; i < imu.size(); ++i) {
    const double t0 = imu_time[i - 1], t1 = imu_time[i];
    if (t1 - t0 > max_gap_s) gaps.push_back({"imu", t0, t1});
  }
  for (std::size_t i = 1; i < odometer.size(); ++i)
    if (odometer.time_s[i] - odometer.time_s[i - 1] > max_gap_s)
      gaps.push_back({"odometer", odometer.time_s[i - 1], odometer.time_s[i]});
  if (imu.size() > 0 && odometer.size() > 0) {
    if (odometer.time_s.front() - imu.time_s.front() > max_gap_s)
      gaps.push_back({"odometer", imu.time_s.front(), odometer.time_s.front()});
    if (imu.time_s.back() - odometer.time_s.back() > max_gap_s)
      gaps.push_back({"odometer", odometer.time_s.back(), imu.time_s.back()});
  }
  return gaps;
}

Trajectory dead_reckon(const SurveyConfig& config, const SurveyData& data, Feedback& feedback, const Vec3& start_nav,
                       std::size_t decimation, double max_gap_s) {
  for (const SensorGap& g : find_sensor_gaps(data.imu, data.odometer, max_gap_s))
    feedback.warn(fmt::format("{} gap of {:.3f} s at t = {:.3f} s: dead reckoning interpolates across it", g.sensor,
                              g.end_s - g.begin_s, g.begin_s));
  decimation = std::max<std::size_t>(decimation, 1);
  Trajectory tr;
  const std::size_t n = data.imu.size();
  tr.reserve(n / decimation + 2);
  DeadReckoningStream dr(data.imu, data.odometer, R_parent_from_mounting(config.calibration.imu_mounting),
                         config.survey.grid_scale_factor, config.calibration.odometer_lever_arm_body,
                         config.calibration.odometer_time_offset_s);
  const double dir = config.survey.chainage_direction < 0 ? -1.0 : 1.0;
  while (dr.next()) {
    const DeadReckoningEpoch& e = dr.current();
    if (e.index % decimation != 0 && e.index + 1 != n) continue;
    tr.time_s.push_back(e.time_s);
    tr.chainage_m.push_back(config.survey.start_chainage_m + dir * e.distance_m);  // SPEC 1
    tr.position_nav.push_back(start_nav + e.position_nav);
    tr.attitude.push_back(e.attitude);
  }
  return tr;
}

}  // namespace tmls::nav
