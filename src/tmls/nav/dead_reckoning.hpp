#pragma once
// Dead reckoning of the track centre from INS attitude and odometer (Han 2022 eq. 5,
// 22; SPEC 1): C_b^n = C_i^n C_b^i, the odometer distance interpolated to the IMU
// epochs and scaled by grid_scale_factor, the position integrated with the trapezoid
// rule on the forward axis (second order in the step):
//
//   r(j) = r(j-1) + ds(j) * (f(j-1) + f(j)) / 2,   f = C_b^n [1,0,0]' = (sin h cos p, cos h cos p, sin p)
//
// The odometer wheel touches its rail at l = odometer_lever_arm_m in b (SPEC 2): the
// track centre's step is the wheel's less the lever arm's rotation,
//
//   ds = ds_wheel - (theta x l)_x = ds_wheel - theta_y l_z + theta_z l_y,
//
// theta the body rotation vector over the step (R_nav_body(j-1)' R_nav_body(j) = exp[theta x]);
// on the level theta_z = -d(heading), so ds = ds_wheel - y d(heading) (a wheel on the
// left rail, y > 0, counts less in a left-hand curve).
// Backing up: ds < 0 moves r backwards along f (f stays the trolley's front).
// Heading wrap: the integration uses f, never heading differences; the unwrapped
// heading is carried for the error model (heading scale factor).
#include <cstddef>
#include <string>
#include <vector>

#include "tmls/core/feedback.hpp"
#include "tmls/core/rotation.hpp"
#include "tmls/core/trajectory.hpp"
#include "tmls/io/survey.hpp"

namespace tmls::nav {

// One IMU epoch of the dead reckoning.
struct DeadReckoningEpoch {
  std::size_t index = 0;
  double time_s = 0.0;
  double distance_m = 0.0;        // track-centre distance since the first epoch, grid scale applied (signed)
  double step_m = 0.0;            // track-centre distance since the previous epoch (0 at the first)
  double wheel_step_m = 0.0;      // the wheel's distance over the same step, grid scale applied
  double step_per_lever_arm_y = 0.0;  // d(step_m)/d(l_y) = grid scale * theta_z (error model)
  Vec3 position_nav = Vec3::Zero();   // integrated from 0 at the first epoch
  Attitude attitude;              // b in n
  Mat3 R_nav_body = Mat3::Identity();
  Vec3 forward_nav = Vec3::Zero();    // f = R_nav_body [1,0,0]' = (sin h cos p, cos h cos p, sin p)
  Vec3 J_forward_heading = Vec3::Zero();  // df/dh = (cos h cos p, -sin h cos p, 0)
  Vec3 J_forward_pitch = Vec3::Zero();    // df/dp = (-sin h sin p, -cos h sin p, cos p)
  double heading_unwrapped = 0.0; // continuous heading (rad), = attitude.heading at epoch 0
};

// A change of the INS heading error from an epoch on (a re-alignment, heading_steps.hpp):
// the stream subtracts size_rad from the INS heading at `epoch` and after,
// C_i^n <- R_z(size_rad) C_i^n (SPEC 1: C = R_z(-h) ..., so the heading drops by size_rad).
struct HeadingCorrection {
  std::size_t epoch = 0;
  double size_rad = 0.0;
};

// A gap in a sensor stream longer than the threshold.
struct SensorGap {
  std::string sensor;   // "imu" or "odometer"
  double begin_s = 0.0;
  double end_s = 0.0;
};

// Streams the dead reckoning epoch by epoch, so that a 20 M-epoch survey needs no
// per-epoch storage beyond what the caller keeps. Deterministic: two streams over the
// same input give bit-identical epochs.
class DeadReckoningStream {
 public:
  // R_body_imu = C_i^b from the IMU mounting (SPEC 1); the stream applies C_b^i = R_body_imu'.
  // odometer_lever_arm_body: where the wheel touches its rail, in b; odometer_time_offset_s:
  // odometer time + offset = survey time (SPEC 2).
  DeadReckoningStream(const ImuSeries& imu, const OdometerSeries& odometer, const Mat3& R_body_imu,
                      double grid_scale_factor, const Vec3& odometer_lever_arm_body = Vec3::Zero(),
                      double odometer_time_offset_s = 0.0);
  // Heading steps to remove from the INS heading (in epoch order), before the first next().
  void set_heading_corrections(std::vector<HeadingCorrection> corrections);
  // Advances to the next epoch (the first call gives epoch 0); false after the last.
  bool next();
  const DeadReckoningEpoch& current() const { return current_; }
  const DeadReckoningEpoch& previous() const { return previous_; }
  std::size_t size() const { return imu_.size(); }

 private:
  double odometer_at(double t);
  const ImuSeries& imu_;
  const OdometerSeries& odometer_;
  Mat3 R_imu_body_;
  double scale_;
  Vec3 lever_;
  double odometer_offset_s_ = 0.0;
  double wheel_distance_ = 0.0;   // the wheel's distance since the first epoch (grid scale applied)
  std::size_t next_index_ = 0;
  std::size_t odo_hint_ = 0;
  double distance0_ = 0.0;
  std::vector<HeadingCorrection> corrections_;
  std::size_t next_correction_ = 0;
  double heading_correction_rad_ = 0.0;  // sum of the corrections up to the current epoch
  DeadReckoningEpoch current_, previous_;
  // The INS epochs [buffer_first_, buffer_first_ + buffer_size_), decoded a block at a time.
  static constexpr std::size_t kBuffer = 256;
  std::size_t buffer_first_ = 0, buffer_size_ = 0;
  double buffer_time_s_[kBuffer] = {};
  Attitude buffer_attitude_[kBuffer] = {};
};

// Gaps longer than max_gap_s in the IMU and odometer streams, and IMU epochs outside
// the odometer's time span (there the distance is held).
std::vector<SensorGap> find_sensor_gaps(const ImuSeries& imu, const OdometerSeries& odometer, double max_gap_s);

// Body attitude from an INS attitude and the mounting: C_b^n = C_i^n C_b^i (SPEC 1).
Attitude body_attitude(const Attitude& attitude_nav_imu, const Mat3& R_body_imu);

// The whole dead reckoning as a trajectory (from position 0 at the first epoch, or
// `start_nav`), chainage per SPEC 1 without odometer correction, every `decimation`-th
// epoch and the last. Gaps are warned through `feedback`.
Trajectory dead_reckon(const SurveyConfig& config, const SurveyData& data, Feedback& feedback = null_feedback(),
                       const Vec3& start_nav = Vec3::Zero(), std::size_t decimation = 1, double max_gap_s = 1.0);

}  // namespace tmls::nav
