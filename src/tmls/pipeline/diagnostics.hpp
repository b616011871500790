#pragma once
// The output folder's diagnostics (docs/architecture.md, "Output folder"): what the
// report plots beyond the SPEC 3 files.
#include <filesystem>
#include <memory>
#include <vector>

#include "tmls/io/survey.hpp"
#include "tmls/io/trajectory_spill.hpp"
#include "tmls/nav/evaluation.hpp"
#include "tmls/nav/solver.hpp"

namespace tmls::pipeline {

// Deviations from the reference before (dead reckoning) and after correction, and the
// rows every 25 m (Han 2022 Table 4): nav::evaluate_trajectory.
using nav::Evaluation;
inline constexpr double kEvaluationStepM = 25.0;

// diagnostics/deviations.csv
void write_deviations_csv(const std::filesystem::path& path, const Evaluation& evaluation);

// The solver's trajectory and dead reckoning as it streamed them (nav::SolverSinks),
// each spilled to a file that its consumers read in turn.
struct SpilledTrajectories {
  TrajectorySpill trajectory;
  TrajectorySpill dead_reckoning;   // positions from the dead reckoning's origin
  Vec3 anchor_nav = Vec3::Zero();   // SolverResult::anchor_nav
  std::unique_ptr<TrajectorySource> open_trajectory() const { return trajectory.open(); }
  // The dead reckoning as SolverResult::dead_reckoning would hold it: the anchor added.
  std::unique_ptr<TrajectorySource> open_dead_reckoning() const { return dead_reckoning.open(anchor_nav); }
};

// diagnostics/dead_reckoning.csv, error_states.csv, roll.csv, attitude_smoothing.csv
void write_diagnostics(const std::filesystem::path& folder, const nav::SolverResult& result,
                       const SpilledTrajectories& trajectories);

}  // namespace tmls::pipeline
