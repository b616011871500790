#pragma once
// A small in-memory survey with exact truth (GTSAM's `Scenario` idea): straight,
// constant-curvature arc, straight, on a constant grade, with known attitude and
// odometer errors. For the nav unit tests and benchmarks; the full simulator is
// tmls::sim.
#include <cstdint>
#include <limits>
#include <vector>

#include "tmls/core/trajectory.hpp"
#include "tmls/io/survey.hpp"

namespace tmls::nav {

struct SyntheticOptions {
  std::uint64_t seed = 1;
  double length_m = 260.0;
  double speed_m_s = 1.0;
  double accel_m_s2 = 0.5;
  double static_s = 8.0;            // standing still at start and end
  double imu_rate_hz = 200.0;
  double odometer_rate_hz = 100.0;
  double inclinometer_rate_hz = 20.0;
  double heading0_deg = 30.0;
  double arc_start_m = 80.0;        // along the path
  double arc_length_m = 100.0;
  double arc_curvature_per_m = 1.0 / 400.0;  // > 0 turns right (heading grows); 0 = straight
  double grade = 0.01;              // rise / run
  double cant_m = 0.06;             // on the arc, outer rail raised (SPEC 1)
  bool reverse_segment = false;     // back up 2 m in the middle
  // Injected errors (measured - true), constant unless noted.
  double heading_error_rad = 1.0e-3;
  double gyro_z_bias_rad_s = 5.0e-8;
  double pitch_error_rad = 3.0e-4;
  double gyro_y_bias_rad_s = 3.0e-8;
  double roll_error_rad = 2.0e-4;
  double roll_drift_rad_s = 1.0e-7;
  double odometer_scale = 4.5e-4;    // true = (1 + k) measured
  double odometer_lever_arm_y_m = 0.0;   // the wheel on a rail: +0.75 left (SPEC 2)
  double declared_lever_arm_y_m = std::numeric_limits<double>::quiet_NaN();  // in survey.toml; NaN = the true one
  double arw_rad_sqrt_s = 0.0;       // angle random walk on heading and pitch
  double attitude_noise_rad = 0.0;   // white noise on the INS angles
  double odometer_noise_m = 0.0;
  double inclinometer_noise_rad = 1.0e-5;
  double inclinometer_zero_roll_rad = 5.0e-4;
  double inclinometer_zero_pitch_rad = -3.0e-4;
  MountingAngles imu_mounting{};     // i in b (the INS output includes it)
  // Control targets: pairs at these arc lengths, left and right of the track.
  std::vector<double> control_at_m = {20.0, 100.0, 180.0, 240.0};
  bool control_pairs = false;        // false: alternate sides
  std::vector<double> check_at_m = {60.0, 140.0};
  double target_offset_m = 2.2;      // lateral, in the scanner frame
  double target_height_m = 0.6;      // above the scanner, in the scanner frame
  double target_pick_noise_m = 0.0;  // noise of the picked centre in s, per axis
  double control_noise_m = 0.0;      // noise of the surveyed coordinates, per axis
  bool keep_truth = true;            // false: no truth trajectory (large benchmarks)
};

struct SyntheticSurvey {
  SurveyConfig config;
  SurveyData data;
  std::vector<TargetObservation> observations;
  Trajectory truth;   // at the IMU epochs, b frame, with chainage (empty without keep_truth)
};

SyntheticSurvey make_synthetic_survey(const SyntheticOptions& options);

}  // namespace tmls::nav
