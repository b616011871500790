#pragma once
// A survey on disk (SPEC 2): survey.toml and the files it names.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tmls/core/angles.hpp"
#include "tmls/core/feedback.hpp"
#include "tmls/core/rotation.hpp"
#include "tmls/core/trajectory.hpp"
#include "tmls/io/sensor_data.hpp"

namespace tmls {

namespace fs = std::filesystem;

// [survey]
struct SurveyInfo {
  std::string name;
  std::string crs;                  // AUTH:CODE, WKT or PROJ string as written; "" = local grid
  double start_chainage_m = 0.0;
  int chainage_direction = 1;       // +1 or -1
  double grid_convergence_rad = 0.0;
  double grid_scale_factor = 1.0;
  // Whether survey.toml gives them; when not and crs is set, PROJ's values at the
  // survey area are used (io/survey_crs.hpp).
  bool grid_convergence_given = false;
  bool grid_scale_factor_given = false;
  std::string crs_name;             // PROJ's name of crs ("" = local grid)
  std::string crs_wkt;              // crs as OGC WKT 1, for the LAS 2112 record ("" = local grid)
};

// [files], resolved to absolute paths; empty path = not given.
struct SurveyFiles {
  fs::path imu;
  fs::path odometer;
  fs::path inclinometer;
  std::vector<fs::path> scan;
  fs::path targets;
  fs::path target_observations;
  fs::path position_fixes;
  fs::path reference;
};

// [calibration], SI units.
struct Calibration {
  Vec3 scanner_lever_arm_body = Vec3(0.0, 0.0, 0.9);  // scanner origin in b, m
  MountingAngles scanner_boresight;                   // s in b
  MountingAngles imu_mounting;                        // i in b
  double inclinometer_zero_roll_rad = 0.0;            // reading = true + zero
  double inclinometer_zero_pitch_rad = 0.0;
  double scanner_time_offset_s = 0.0;                 // survey time = scanner time + offset
  Vec3 prism_lever_arm_body = Vec3(0.0, 0.0, 1.2);    // prism centre in b, m
  // Where the odometer wheel touches its rail, in b (SPEC 2: ds = ds_wheel - y dpsi);
  // zero = a wheel on the track centre.
  Vec3 odometer_lever_arm_body = Vec3::Zero();
  double odometer_time_offset_s = 0.0;                // survey time = odometer time + offset
};

// [sensors], a-priori 1-sigma accuracies, SI units.
// Defaults: the values of the SPEC 2 example (used when survey.toml omits a key).
struct SensorAccuracy {
  double gyro_bias_rad_per_s = deg_to_rad(0.01) / 3600.0;              // from gyro_bias_deg_per_h
  double angle_random_walk_rad_per_sqrt_s = deg_to_rad(0.02) / 60.0;   // from angle_random_walk_deg_per_sqrt_h
  double heading_alignment_rad = deg_to_rad(0.06);
  double level_alignment_rad = deg_to_rad(0.02);
  double odometer_scale = 0.00045;                                     // relative
  double inclinometer_static_rad = deg_to_rad(0.01);
  // The declared inclinometer zero's pitch (its calibration, 1 sigma) and the sensing
  // element's time constant: the inclinometer in motion (docs/estimator.md section 16).
  double inclinometer_zero_sigma_rad = deg_to_rad(0.002);              // from inclinometer_zero_sigma_deg
  double inclinometer_time_constant_s = 0.3;
  double odometer_slip_m_per_sqrt_m = 0.01 / 31.622776601683793;       // from odometer_slip_m_per_sqrt_km
  // The smallest wheel slip (a spin or skid within a fraction of a second) found in the
  // odometer itself, named and removed (docs/estimator.md section 15); 0: not searched.
  double odometer_slip_min_m = 0.002;
  // Gauss-Markov wander beyond bias and random walk (docs/estimator.md): the INS
  // heading and pitch errors (in time) and the trolley's crab (in distance).
  double attitude_wander_rad = deg_to_rad(0.005);                      // from attitude_wander_deg
  double attitude_wander_correlation_s = 60.0;
  double crab_wander_rad = deg_to_rad(0.004);                          // from crab_wander_deg
  double crab_wander_correlation_m = 20.0;
  double control_point_m = 0.002;
};

// [targets]
struct TargetSettings {
  double diameter_m = 0.15;
  double min_intensity = 50000;
};

struct SurveyConfig {
  fs::path folder;      // the survey folder (absolute)
  fs::path toml_path;   // its survey.toml
  SurveyInfo survey;
  SurveyFiles files;
  Calibration calibration;
  SensorAccuracy sensors;
  TargetSettings targets;
};

// Reads survey.toml from a folder or the file itself. Unknown keys are warned about
// through `feedback`; a key of the wrong type, a missing required file name or a
// value out of range throws InputError (file, line, key).
SurveyConfig read_survey_config(const fs::path& folder_or_toml, Feedback& feedback = null_feedback());

// survey.toml and every file it names (those given), for the checks that no output
// overwrites or removes an input.
std::vector<fs::path> survey_input_files(const SurveyConfig& config);

// Writes survey.toml (atomically) in the SPEC 2 layout, degrees at the edge; paths
// are written relative to the toml's folder.
void write_survey_config(const SurveyConfig& config, const fs::path& toml_path);

// The CSV files of a survey, read and checked (SPEC 2). Scans are not loaded: they
// are streamed with LasReader.
struct SurveyData {
  ImuSeries imu;
  OdometerSeries odometer;
  std::optional<InclinometerSeries> inclinometer;
  std::vector<Target> targets;
  std::vector<TargetObservation> target_observations;  // empty: extract from the scan
  std::vector<PositionFix> position_fixes;
  std::optional<Trajectory> reference;                 // evaluation only, no chainage
};

SurveyData read_survey_data(const SurveyConfig& config, Feedback& feedback = null_feedback());

// The single readers, for tools that need one file.
ImuSeries read_imu_csv(const fs::path& path, double grid_convergence_rad = 0.0);
OdometerSeries read_odometer_csv(const fs::path& path);
InclinometerSeries read_inclinometer_csv(const fs::path& path);
std::vector<Target> read_targets_csv(const fs::path& path);
std::vector<TargetObservation> read_target_observations_csv(const fs::path& path);
std::vector<PositionFix> read_position_fixes_csv(const fs::path& path);
// SPEC 2 `reference` columns (also truth/trajectory.csv, SPEC 4).
Trajectory read_reference_csv(const fs::path& path);

}  // namespace tmls
