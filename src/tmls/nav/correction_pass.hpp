#pragma once
// The second pass over the dead reckoning (docs/estimator.md sections 1, 7, 8): the
// smoothed error states interpolated exactly between nodes, the corrected position,
// attitude and chainage, the roll correction, attitude smoothing, output decimation.
#include <cstddef>
#include <vector>

#include "tmls/core/feedback.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/nav/attitude_filters.hpp"
#include "tmls/nav/site_smoother.hpp"
#include "tmls/nav/solver.hpp"

namespace tmls::nav {

// Length of the diagnostics window of attitude smoothing (s), around the fastest turn.
inline constexpr double kSmoothingDiagnosticsWindowS = 20.0;
// A block counts as moving above this mean speed (m/s) when choosing that window.
inline constexpr double kMovingSpeedMS = 0.01;

// Output epochs: every `decimation`-th IMU epoch and the last.
struct OutputGrid {
  std::size_t epochs = 0;
  std::size_t decimation = 1;
  bool is_output(std::size_t j) const { return j % decimation == 0 || j + 1 == epochs; }
  std::size_t size() const { return (epochs - 1) / decimation + 1 + ((epochs - 1) % decimation != 0 ? 1 : 0); }
  std::size_t slot(std::size_t j) const { return j / decimation + ((j + 1 == epochs && j % decimation != 0) ? 1 : 0); }
};

// Smoothed error states at every node (zero when uncorrected) and their position covariance.
struct NodeStates {
  bool corrected = false;
  std::vector<VecE> x;
  std::vector<Mat3> P_position;
};

// odometer: the one the first pass read (wheel slips removed, odometer_slips.hpp);
// heading_corrections: the INS heading steps the first pass removed (the same).
// The corrected epochs go to `out` in time order (started with sigmas when corrected);
// result takes the smoothing window and its diagnostics.
void correction_pass(const SurveyConfig& config, const SurveyData& data, const OdometerSeries& odometer,
                     const SolverOptions& options,
                     const std::vector<Node>& nodes, const NodeStates& states, const Vec3& anchor,
                     const PiecewiseLinear& roll_fix, const OutputGrid& grid,
                     const std::vector<HeadingCorrection>& heading_corrections, TrajectorySink& out,
                     SolverResult& result, Feedback& feedback);

}  // namespace tmls::nav
