#pragma once
// Used by the pipeline, `tmls evaluate` and the report.
//
// Deviations of an estimated trajectory from a reference (SPEC 1: lateral positive to
// the reference's left, vertical = height difference, along-track on its forward axis).
#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "tmls/core/trajectory.hpp"
#include "tmls/core/trajectory_stream.hpp"

namespace tmls::nav {

struct DeviationSample {
  double time_s = 0.0;
  double chainage_m = 0.0;    // of the estimate at that time
  double lateral_m = 0.0;
  double vertical_m = 0.0;
  double along_m = 0.0;
};

struct AxisStats {
  double mean_abs = 0.0, max_abs = 0.0, rms = 0.0;
};

struct DeviationStats {
  AxisStats lateral, vertical, along;
  std::size_t count = 0;
};

// At the reference epochs inside the estimate's time span.
std::vector<DeviationSample> compute_deviations(const Trajectory& estimate, const Trajectory& reference);
// The same with the estimate read once from a stream.
std::vector<DeviationSample> compute_deviations(TrajectorySource& estimate, const Trajectory& reference);

DeviationStats summarize(const std::vector<DeviationSample>& samples);

// One sample at every `step_m` of chainage (the nearest epoch), as Han 2022 Table 4.
std::vector<DeviationSample> every_chainage_step(const std::vector<DeviationSample>& samples,
                                                 double step_m = 25.0);

// `tmls evaluate`: deviations after correction and, when the dead
// reckoning is given, before it, at the reference epochs; the Table 4 rows every
// step_m of chainage (of the corrected trajectory) with both.
struct EvaluationRow {
  double chainage_m = 0.0, time_s = 0.0;
  double lateral_before_m = 0.0, vertical_before_m = 0.0, along_before_m = 0.0;
  double lateral_m = 0.0, vertical_m = 0.0, along_m = 0.0;
};

struct Evaluation {
  bool has_before = false;
  std::vector<DeviationSample> before, after;   // at the reference epochs
  DeviationStats before_stats, after_stats;
  std::vector<EvaluationRow> table;
};

Evaluation evaluate_trajectory(const Trajectory& corrected, const Trajectory* dead_reckoning,
                               const Trajectory& reference, double step_m = 25.0);
// The same with the trajectories read once from streams.
Evaluation evaluate_trajectory(TrajectorySource& corrected, TrajectorySource* dead_reckoning,
                               const Trajectory& reference, double step_m = 25.0);

// The printed form: the table in millimetres, then mean |.|, max |.| and RMS.
std::string format_evaluation(const Evaluation& evaluation);

// How honest the sigmas are: the rms of error / sigma on the reference's lateral
// (left) and vertical axes at the epochs `time_s`, with the position covariance
// (E/N/U) of the estimate at each; epochs without a positive variance are skipped.
// About 1 for honest sigmas.
struct NormalisedErrorRms {
  double lateral = 0.0, vertical = 0.0;
  int epochs = 0;
};
NormalisedErrorRms normalised_error_rms(const Trajectory& estimate, const Trajectory& reference,
                                        const std::vector<double>& time_s,
                                        const std::vector<Eigen::Matrix3d>& position_covariance_nav);

}  // namespace tmls::nav
