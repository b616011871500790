#pragma once
// The output folder's diagnostics (docs/architecture.md, "Output folder"): what the
// report plots beyond the SPEC 3 files.
#include <filesystem>
#include <vector>

#include "tmls/io/survey.hpp"
#include "tmls/nav/evaluation.hpp"
#include "tmls/nav/solver.hpp"

namespace tmls::pipeline {

// Deviations from the reference before (dead reckoning) and after correction, and the
// rows every 25 m (Han 2022 Table 4): nav::evaluate_trajectory.
using nav::Evaluation;
inline constexpr double kEvaluationStepM = 25.0;

// diagnostics/deviations.csv
void write_deviations_csv(const std::filesystem::path& path, const Evaluation& evaluation);

// diagnostics/dead_reckoning.csv, error_states.csv, roll.csv, attitude_smoothing.csv
void write_diagnostics(const std::filesystem::path& folder, const nav::SolverResult& result);

}  // namespace tmls::pipeline
