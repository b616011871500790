#pragma once
// Trajectory of the track centre without GNSS (Han 2022 sections 2-3; docs/estimator.md):
// what the pipeline calls.
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "tmls/core/feedback.hpp"
#include "tmls/core/trajectory.hpp"
#include "tmls/core/trajectory_stream.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/nav/adjustment_statistics.hpp"
#include "tmls/nav/heading_steps.hpp"
#include "tmls/nav/inclinometer_motion.hpp"
#include "tmls/nav/odometer_slips.hpp"
#include "tmls/nav/time_offsets.hpp"

namespace tmls::nav {

enum class Method { Paper, Default };

struct SolverOptions {
  Method method = Method::Default;
  bool correct_roll = true;           // Han 2022 eq. 32
  enum class Smoothing { None, Causal, ZeroPhase } smoothing = Smoothing::ZeroPhase;  // sec. 3.3
  int smoothing_window = 0;           // samples; 0 = chosen from the IMU rate
  // Defaults as documented in docs/estimator.md:
  double output_rate_hz = 0.0;        // trajectory rate; 0 = every IMU epoch
  double node_interval_s = 0.25;      // filter grid; exact interpolation between nodes
  double max_gap_s = 1.0;             // longer sensor gaps are warned about
  double target_pick_sigma_m = 0.001; // picked target centre in s, per axis, 1 sigma
  double heading_scale_sigma = 1.0e-4;  // default method: prior of the heading scale factor
  double odometer_scale_walk_m = 1000.0;  // the scale may wander by its sigma over this distance
  double gyro_bias_walk_s = 3600.0;   // the biases may wander by their sigma over this time
  double lever_arm_prior_sigma_m = 0.5;   // default method: prior of the odometer lever arm's y correction
  double crab_prior_sigma_m = 0.3;        // default method: prior of the crab per curvature (docs/estimator.md)
  double lever_arm_min_heading_change_rad = 0.349066;  // 20 deg: estimate the lever arm's y from this turn on
  double crab_min_heading_change_rad = 0.0872665;      // 5 deg: estimate the crab from this turn on
  double gross_error_probability = 0.999;  // chi-square bound of the innovation and leave-one-out tests
  // Minimal detectable bias of every control (docs/estimator.md section 10): with this
  // power of the leave-one-out test; a control that cannot expose an error of
  // mdb_limit_m on some track axis is named as unchecked.
  double detection_power = 0.8;
  double mdb_limit_m = 0.03;
  double secondary_threshold_m = 1.0e-4;   // secondary filtering stops below this change
  // The trajectory sigmas are scaled by sqrt(variance factor) when the adjustment has
  // at least this redundancy and the factor lies above its chi-square upper bound
  // (never scaled down).
  int min_dof_sigma_scaling = 8;
  int max_iterations = 10;
  // INS heading steps (docs/estimator.md section 13): found and named by both methods;
  // the default method removes them from the dead reckoning and re-opens the heading
  // error there, the paper's method (Han 2022 has no such model) leaves them in.
  HeadingStepBounds heading_steps;
  // Wheel slips in the odometer (docs/estimator.md section 15): found and named by both
  // methods; the default method removes them from the odometer distance before dead
  // reckoning, the paper's method leaves them in. min_step_m is taken from
  // [sensors] odometer_slip_min_m.
  OdometerSlipOptions odometer_slips;
  TimeOffsetOptions time_offsets;     // sensor time offsets from the data (docs/estimator.md section 14)
  // The inclinometer in motion (docs/estimator.md section 16): the default method's
  // observation of the pitch error in windows of steady travel.
  InclinometerMotionOptions inclinometer_motion;
  bool validate(std::string* error) const;
};

struct RejectedControl {
  std::string id;
  std::string reason;
};

// Time series of one named quantity with its 1-sigma, for the report (error states).
struct NamedSeries {
  std::string name;                   // e.g. "heading_error_deg", unit in the name
  std::vector<double> value;
  std::vector<double> sigma;          // empty when none
};

// diagnostics/roll.csv (docs/architecture.md), at the inclinometer epochs.
struct RollDiagnostics {
  std::vector<double> time_s;
  std::vector<double> imu_roll_rad;          // body roll from the INS, before correction
  std::vector<double> inclinometer_roll_rad; // reading - zero
  std::vector<double> corrected_roll_rad;    // eq. 32
  std::vector<char> is_static;
};

// diagnostics/attitude_smoothing.csv: ~20 s of motion at full IMU rate, attitude after
// the filter and roll corrections, before and after smoothing.
struct SmoothingWindow {
  std::vector<double> time_s;
  std::vector<Attitude> raw;
  std::vector<Attitude> smoothed;
};

struct SolverResult {
  Trajectory trajectory;              // corrected, at IMU epochs (or the chosen rate), sigma filled
  Trajectory dead_reckoning;          // the same epochs before any correction (anchor_nav added)
  std::vector<std::string> used_controls;
  std::vector<RejectedControl> rejected_controls;
  std::vector<double> state_time_s;   // epochs of the error-state series
  std::vector<NamedSeries> states;    // smoothed error states
  std::vector<std::string> warnings;  // also sent to Feedback
  int iterations = 0;                 // secondary filtering passes
  std::vector<Eigen::Matrix3d> position_covariance_nav;  // at state_time_s, smoothed, E/N/U (scaled as the sigmas)
  RollDiagnostics roll;
  SmoothingWindow attitude_smoothing;
  int smoothing_window = 0;           // samples actually used
  Vec3 anchor_nav = Vec3::Zero();     // translation applied to the dead reckoning (docs/estimator.md)
  AdjustmentStatistics statistics;    // variance factor, control residuals, findings (docs/estimator.md)
};

const char* to_string(Method method);

// Where the epochs of the trajectory and the dead reckoning go as the passes produce
// them, in time order (core/trajectory_stream.hpp); without a sink they are collected
// into SolverResult::trajectory and SolverResult::dead_reckoning.
struct SolverSinks {
  TrajectorySink* trajectory = nullptr;
  // Pushed by the first pass, before the anchor is known: the positions are from the
  // dead reckoning's origin, SolverResult::anchor_nav is to be added to each.
  TrajectorySink* dead_reckoning = nullptr;
};

// observations: control-target centres in the scanner frame (scanner time), from
// target_observations.csv or from the scan's target extraction.
SolverResult solve_trajectory(const SurveyConfig& config, const SurveyData& data,
                              const std::vector<TargetObservation>& observations,
                              const SolverOptions& options, Feedback& feedback = null_feedback(),
                              const SolverSinks& sinks = {});

}  // namespace tmls::nav
