#pragma once
// Sensor error models and the survey CSV files they write (SPEC 2).
// The injected errors are drawn once per seed (draw_errors) and written to
// truth/params.toml; the noise of each file comes from its own random stream, so
// the files do not depend on each other or on the order they are written in.
#include <filesystem>
#include <string>
#include <vector>

#include "tmls/sim/random_streams.hpp"
#include "tmls/sim/tunnel.hpp"

namespace tmls::sim {

// A slip event of the odometer wheel as it happened (truth/params.toml [[odometer.slip]]).
struct SlipEvent {
  std::string kind;         // "start", "stop", "wet_rail" or "given"
  double time_s = 0.0;      // survey time it begins
  double chainage_m = 0.0;  // SPEC 1 chainage of the trolley then
  double size_m = 0.0;      // counted minus run: > 0 spin, < 0 skid
  double duration_s = 0.2;
};

// A heading step of the INS as it happened (truth/params.toml [[imu.heading_step]]).
struct HeadingStepEvent {
  double time_s = 0.0;      // survey time: the samples at and after it carry it
  double chainage_m = 0.0;  // SPEC 1 chainage of the trolley then
  double size_rad = 0.0;    // change of the heading error
};

// Everything injected, SI units. The INS angle errors are (docs/simulator.md):
//   d_heading(t) = heading_alignment + gyro_bias.z * t + gyro_scale * (heading_i(t) - heading_i(0)) + ARW
//   d_pitch(t)   = pitch_alignment   + gyro_bias.y * t + ARW
//   d_roll(t)    = roll_alignment    + gyro_bias.x * t + ARW
// plus an optional Gauss-Markov wander per axis and a heading step at heading_step_time_s;
// output = angles of C_i^n = C_b^n C_i^b (true mounting, C_b^n with the crab) + d + jitter
// + white noise.
struct InjectedErrors {
  double imu_heading_alignment_rad = 0.0;
  double imu_pitch_alignment_rad = 0.0;
  double imu_roll_alignment_rad = 0.0;
  Vec3 gyro_bias_rad_per_s = Vec3::Zero();  // drift rate of the (roll, pitch, heading) errors
  double gyro_scale_factor = 0.0;           // on heading changes
  double jitter_phase[3] = {0.0, 0.0, 0.0};
  double odometer_scale_error = 0.0;        // reading = (1 + e) * distance
  // The [calibration] written to survey.toml: true value + residual error.
  Vec3 nominal_lever_arm_body = Vec3::Zero();
  MountingAngles nominal_boresight;
  MountingAngles nominal_imu_mounting;
  double nominal_inclinometer_zero_roll_rad = 0.0;
  double nominal_inclinometer_zero_pitch_rad = 0.0;
  double nominal_scanner_time_offset_s = 0.0;
  Vec3 nominal_odometer_lever_arm_body = Vec3::Zero();
  double nominal_odometer_time_offset_s = 0.0;
  // Odometer slip events and the INS heading step (survey time it happens, < 0 none).
  std::vector<SlipEvent> slips;
  double heading_step_time_s = -1.0;           // of ImuConfig::heading_step_rad
  std::vector<HeadingStepEvent> heading_steps;  // all of them, that one included, in time order
};

InjectedErrors draw_errors(const ScenarioConfig& config);

// The heading, pitch and roll errors of the INS output at t (without jitter and white
// noise): `arw` is the angle random walk value (roll, pitch, heading) at t and
// heading_change the unwrapped change of the true i-frame heading since t = 0.
Vec3 ins_angle_error(const InjectedErrors& e, double t, double heading_change, const Vec3& arw);

// Survey span in survey time: [0, duration].
struct Span {
  double begin_s = 0.0;
  double end_s = 0.0;
};

void write_imu_csv(const std::filesystem::path& path, const ScenarioConfig& config, const TruthModel& truth,
                   const InjectedErrors& errors, Span span);
void write_inclinometer_csv(const std::filesystem::path& path, const ScenarioConfig& config,
                            const TruthModel& truth, Span span);
void write_reference_csv(const std::filesystem::path& path, const ScenarioConfig& config, const TruthModel& truth,
                         Span span);
// truth/trajectory.csv: reference columns + chainage_m, exact, every `interval_s`.
void write_truth_trajectory_csv(const std::filesystem::path& path, const TruthModel& truth, Span span,
                                double interval_s);

// Targets: exact centres and their total-station measurement.
struct MeasuredTarget {
  WallTarget truth;
  Vec3 measured_nav = Vec3::Zero();
  double sigma_m = 0.0;
  double crossing_time_s = -1.0;  // survey time the profile plane holds the centre; < 0 never
};
std::vector<MeasuredTarget> place_and_measure_targets(const ScenarioConfig& config, const TruthModel& truth,
                                                      const Tunnel& tunnel);
// Time in [begin, end] at which x_s of the centre is 0 (true calibration), or -1.
double crossing_time(const TruthModel& truth, const CalibrationSetup& calibration, const Vec3& point_nav,
                     Span span);
// The point in the scanner frame at survey time t (true pose and calibration, SPEC 1 inverted).
Vec3 scanner_point(const TruthModel& truth, const CalibrationSetup& calibration, const Vec3& point_nav, double t);

void write_targets_csv(const std::filesystem::path& path, const std::vector<MeasuredTarget>& targets);
void write_truth_targets_csv(const std::filesystem::path& path, const std::vector<MeasuredTarget>& targets);
// target_observations.csv (scanner time, pick noise on y and z).
void write_target_observations_csv(const std::filesystem::path& path, const ScenarioConfig& config,
                                   const TruthModel& truth, const std::vector<MeasuredTarget>& targets);

}  // namespace tmls::sim
