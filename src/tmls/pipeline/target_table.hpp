#pragma once
// targets.csv (SPEC 3): every target, found in the generated cloud, against its
// surveyed coordinates (Han 2022 Table 5).
#include <filesystem>
#include <string>
#include <vector>

#include "tmls/core/trajectory.hpp"
#include "tmls/core/trajectory_stream.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/nav/solver.hpp"
#include "tmls/scan/targets.hpp"

namespace tmls::pipeline {

struct TargetRow {
  std::string id;
  TargetRole role = TargetRole::Control;
  std::string status;              // used, rejected, check, not_found (SPEC 3)
  std::string reason;              // why rejected
  bool found = false;
  double time_s = 0.0;             // survey time of the crossing
  Vec3 surveyed_nav = Vec3::Zero();
  Vec3 found_nav = Vec3::Zero();   // centre as found in the generated cloud
  int observations = 0;
  int points = 0;                  // from extraction; 0 for manual picks
  double fit_residual_m = -1.0;    // < 0: not known (manual picks)
  Vec3 delta_nav() const { return found_nav - surveyed_nav; }
};

struct TargetTable {
  std::vector<TargetRow> rows;     // in targets.csv order
  int checks_found = 0;
  int checks_total = 0;
  double check_horizontal_mean_m = -1.0;  // SPEC 3: mean sqrt(dE^2 + dN^2); < 0 none found
  double check_vertical_mean_m = -1.0;    // mean |dH|
  double check_horizontal_max_m = -1.0;
  double check_vertical_max_m = -1.0;
  double control_horizontal_mean_m = -1.0;  // used controls (an internal check only)
  double control_vertical_mean_m = -1.0;
};

// The observations' centres are georeferenced with the final trajectory: the same
// equation (SPEC 1) that places every point of the cloud.
TargetTable build_target_table(const SurveyConfig& config, const SurveyData& data,
                               const std::vector<TargetObservation>& observations,
                               const scan::ExtractionResult& extraction,
                               const nav::SolverResult& nav_result, TrajectorySource& trajectory);

void write_targets_csv(const std::filesystem::path& path, const TargetTable& table);

// Only the observations of control targets go into the estimation.
std::vector<TargetObservation> control_observations(const std::vector<Target>& targets,
                                                    const std::vector<TargetObservation>& observations);

}  // namespace tmls::pipeline
