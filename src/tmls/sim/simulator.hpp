#pragma once
// The survey simulator: writes OUT/survey (SPEC 2) and OUT/truth (SPEC 4).
// Every parameter, its unit and its TOML key: docs/simulator.md. SI units and
// radians inside; the scenario TOML file uses degrees (keys ending in _deg).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tmls/core/feedback.hpp"
#include "tmls/core/rotation.hpp"

namespace tmls::sim {

// ---- Alignment -------------------------------------------------
// The track centre line, parameterised by its 3D arc length s (SPEC 1 chainage
// before offset and direction). Heading curvature and cant are linear in s along a
// spiral (clothoid), constant along an arc; the grade is linear in s along a
// vertical curve (a parabola in s), constant between.
struct HorizontalElement {
  enum class Kind { Straight, Spiral, Arc };
  Kind kind = Kind::Straight;
  double length_m = 0.0;
  // Arc only: radius, side (+1 = curve to the right, heading grows; -1 = left), cant
  // (superelevation of the outer rail, m). A spiral runs from the curvature and
  // cant of the element before it to those of the element after it.
  double radius_m = 0.0;
  int direction = 1;
  double cant_m = 0.0;
};

// A change of grade centred at `distance_m` (s of the intersection point), joined
// by a vertical curve of radius `vertical_radius_m` (length = radius * |grade change|).
struct GradeChange {
  double distance_m = 0.0;
  double grade = 0.0;               // after the change, rise/run (0.03 = 30 per mille)
  double vertical_radius_m = 5000.0;
};

// Metro design limits; make_alignment throws InputError beyond them.
struct MetroLimits {
  double min_radius_m = 300.0;
  double max_grade = 0.030;
  double min_vertical_radius_m = 3000.0;
  double max_cant_m = 0.120;
};

struct AlignmentConfig {
  Vec3 start_position_nav = Vec3(1000.0, 2000.0, 50.0);  // track centre at s = 0, n frame
  double start_heading_rad = 0.5235987755982988;         // 30 deg
  double start_grade = 0.0;
  std::vector<HorizontalElement> horizontal;              // empty: one long straight
  std::vector<GradeChange> vertical;
  double rail_head_distance_m = 1.5;                      // SPEC 1: roll = asin(cant / 1.5 m)
  MetroLimits limits;
};

// ---- Tunnel --------------------------------------------------
// A ring deformation with known truth (docs/simulator.md#tunnel): over the chainage
// range the wall is the ellipse of semi-axes R + amplitude along `axis_angle_rad`
// (from the cross-section's left axis, counter-clockwise) and R - amplitude across
// it. axis_angle 0 with amplitude > 0 = squat (wider, lower); pi/2 = tall.
struct RingDeformation {
  double from_chainage_m = 0.0, to_chainage_m = 0.0;
  double amplitude_m = 0.0;
  double axis_angle_rad = 0.0;
};

// A local intrusion into the tunnel: over the chainage range and the angle range
// (from the left axis, counter-clockwise; 0 = left spring line, pi/2 = crown) the wall
// stands `depth_m` further in, radially (e.g. a duct, a bracket, a spalled patch pushed in).
struct Intrusion {
  double from_chainage_m = 0.0, to_chainage_m = 0.0;
  double from_angle_rad = 0.0, to_angle_rad = 0.0;
  double depth_m = 0.0;
};

struct TunnelConfig {
  double inner_radius_m = 2.7;        // 5.4 m inner diameter
  double axis_height_m = 1.75;        // tunnel axis above the track centre, along n up
  double bed_depth_m = 0.25;          // flat track bed below the track centre
  double ring_length_m = 1.5;         // ring joints every ring_length_m; 0 = none
  double joint_width_m = 0.012;
  double joint_depth_m = 0.006;       // the joint groove is this much outside the wall
  double wall_intensity = 30000.0;    // at normal incidence
  double bed_intensity = 18000.0;
  double joint_intensity = 12000.0;
  double target_intensity = 60000.0;  // retro-reflective: nearly independent of incidence
  double intensity_noise = 800.0;     // 1 sigma, intensity units
  std::vector<RingDeformation> deformations;  // ranges must not overlap
  std::vector<Intrusion> intrusions;
};

enum class TargetSide { Left, Right };

// A circular retro-reflective target on the wall.
struct TargetPlacement {
  std::string id;
  double chainage_m = 0.0;            // SPEC 1 chainage of its cross-section
  TargetSide side = TargetSide::Left;
  double height_m = 1.6;              // centre height above the track centre (n up)
  bool control = true;                // role control, else check
};

// ---- Motion ----------------------------------------------------
struct MotionConfig {
  double start_distance_m = 5.0;      // s of the trolley at the start (tunnel behind it)
  double travel_length_m = 260.0;     // distance travelled
  double static_start_s = 30.0;       // standing still at the start (>= 20 s)
  double static_end_s = 30.0;         // and at the end (>= 20 s)
  double acceleration_m_s2 = 0.15;    // mean acceleration of the (cosine) speed ramp
  double deceleration_m_s2 = 0.15;
  double speed_variation = 0.03;      // relative amplitude of the cruise speed changes
  double speed_variation_period_s = 23.0;
  // Vibration of b while moving (amplitude at cruise speed, scaled by speed):
  double vibration_roll_rad = 5.2359877559829886e-05;     // 0.003 deg
  double vibration_pitch_rad = 3.4906585039886593e-05;    // 0.002 deg
  double vibration_heading_rad = 1.7453292519943296e-05;  // 0.001 deg
  double vibration_vertical_m = 0.00005;
  double vibration_frequency_hz = 11.0;  // base frequency; harmonics at 1.7x and 2.9x
};

// ---- Sensors ---------------------------------------------------
// A re-alignment or jump of the INS mid-survey: its heading error changes by size_rad
// between two samples, at survey time time_s (< 0: the middle of the motion) or, when
// given, where the trolley passes chainage_m ([[imu.heading_step]]).
struct ImuHeadingStep {
  double time_s = -1.0;
  std::optional<double> chainage_m;
  double size_rad = 0.0;
};

// Each injected error is drawn once per seed from N(0, sigma) unless a value is given.
struct ImuConfig {
  double rate_hz = 200.0;
  double heading_alignment_sigma_rad = 1.0471975511965976e-03;  // 0.06 deg
  double level_alignment_sigma_rad = 3.4906585039886593e-04;    // 0.02 deg
  double gyro_bias_sigma_rad_per_s = 4.84813681109536e-08;      // 0.01 deg/h
  double angle_random_walk_rad_per_sqrt_s = 5.817764173314432e-06;  // 0.02 deg/sqrt(h)
  double scale_factor_sigma = 2.0e-5;                           // gyro scale factor
  double output_noise_rad = 1.7453292519943296e-05;             // 0.001 deg white
  double jitter_amplitude_rad = 3.4906585039886593e-05;         // 0.002 deg periodic
  double jitter_frequency_hz = 23.0;
  double time_jitter_s = 5.0e-5;                                // sample time jitter (uniform +-)
  std::optional<double> heading_alignment_error_rad, pitch_alignment_error_rad, roll_alignment_error_rad;
  std::optional<Vec3> gyro_bias_rad_per_s;                      // about (roll, pitch, heading)
  // Attitude error that wanders beyond bias and random walk: first-order Gauss-Markov
  // per axis (roll, pitch, heading), sigma and correlation time.
  double attitude_wander_sigma_rad = 0.0;
  double attitude_wander_correlation_s = 60.0;
  // A re-alignment mid-survey: the heading error jumps by heading_step_rad between two
  // samples at heading_step_time_s (survey time; < 0: the middle of the motion). 0 = none.
  double heading_step_rad = 0.0;
  double heading_step_time_s = -1.0;
  std::vector<ImuHeadingStep> heading_steps;  // more steps, each from its epoch on (added to the one above)
};

// A slip of the odometer wheel: it counts size_m more (spin, > 0) or less (skid, < 0)
// than it runs, smoothly over duration_s from time_s (survey time).
struct OdometerSlip {
  double time_s = 0.0;
  double size_m = 0.0;
  double duration_s = 0.2;
};

struct OdometerConfig {
  double rate_hz = 100.0;
  double scale_error_sigma = 4.5e-4;      // 0.45 per mille
  std::optional<double> scale_error;
  double resolution_m = 0.0003;           // encoder tick
  double latency_s = 0.004;               // reading at t is the distance at t - latency
  double slip_while_accelerating = 3.0e-4;  // fraction of the distance lost while |a| > 0.02 m/s^2
  double slip_random_walk_m_per_sqrt_m = 2.0e-5;
  // Slip events: given ones, plus ones drawn per seed while moving (a spin while
  // starting, a skid while stopping, a slip of either sign on a wet rail in cruise),
  // each of a size drawn uniformly in [slip_size_min_m, slip_size_max_m].
  std::vector<OdometerSlip> slip_events;
  int slips_at_start = 0;
  int slips_at_stop = 0;
  int slips_on_wet_rail = 0;
  double slip_size_min_m = 0.005;
  double slip_size_max_m = 0.030;
  double slip_duration_s = 0.2;
  // The scale wanders with temperature (first-order Gauss-Markov in time, relative) and
  // grows with wear (relative change per km travelled).
  double scale_wander_sigma = 0.0;
  double scale_wander_correlation_s = 300.0;
  double scale_wear_per_km = 0.0;
};

struct InclinometerConfig {
  double rate_hz = 50.0;
  double noise_rad = 1.7453292519943296e-04;      // 0.01 deg, 1 sigma per sample
  double resolution_rad = 1.7453292519943296e-05; // 0.001 deg
  double lowpass_tau_s = 0.3;                     // first-order filter of the sensing element
  Vec3 lever_arm_body = Vec3(0.0, 0.0, 0.3);      // where it sits in b (feels its own acceleration)
};

struct ScannerConfig {
  double field_of_view_rad = 5.585053606381854;   // 320 deg; the gap is around straight down
  double min_range_m = 0.3;
  double max_range_m = 365.0;
  double range_noise_m = 0.0005;
  double angle_noise_rad = 1.7453292519943296e-05;  // 0.001 deg
  double record_static_s = 3.0;   // scanning starts this long before moving and ends after stopping
  double pick_noise_m = 0.0005;   // target_observations.csv (manual picks), per axis y, z
};

struct TotalStationConfig {
  double range_sigma_m = 0.001;   // 1 mm + 2 ppm
  double range_sigma_ppm = 2.0;
  double angle_sigma_rad = 2.42406840554768e-06;  // 0.5"
  double station_distance_m = 40.0;                // station set up this far along the track
  double station_height_m = 1.5;                   // above the track centre
};

struct ReferenceConfig {
  bool enabled = true;            // reference.csv in the survey
  double rate_hz = 100.0;
  double position_sigma_m = 0.002;  // Gauss-Markov noise per axis
  double correlation_s = 2.0;
  double attitude_sigma_rad = 5.235987755982988e-05;  // 0.003 deg
};

// True calibration (what the sensors obey) and the 1-sigma error of the values written
// into survey.toml [calibration] (what a calibration would have found).
struct CalibrationSetup {
  // Defaults = those of the calibration simulator (calibration_data.hpp), so that the
  // SPEC 5 files written beside the survey calibrate to the truth of this survey.
  Vec3 scanner_lever_arm_body = Vec3(0.0512, -0.0198, 0.9497);
  MountingAngles scanner_boresight{0.0021, -0.0061, 0.0140};    // s in b (0.12, -0.35, 0.80 deg)
  MountingAngles imu_mounting{0.0021, -0.0014, 0.0061};         // i in b (0.12, -0.08, 0.35 deg)
  double inclinometer_zero_roll_rad = 0.00026;                  // reading = true + zero
  double inclinometer_zero_pitch_rad = -0.00017;
  double scanner_time_offset_s = 0.25;                  // survey time = scanner time + offset
  Vec3 prism_lever_arm_body = Vec3(0.0, 0.0, 1.2);
  // Where the odometer wheel touches its rail, in b (SPEC 2); 0 = on the track centre.
  Vec3 odometer_lever_arm_body = Vec3::Zero();
  double odometer_time_offset_s = 0.0;                  // survey time = odometer time + offset
  // The values declared in survey.toml when they are not true + residual (a survey whose
  // calibration is wrong): unset = the odometer lever arm as true, time offsets true +
  // time_offset_residual_s noise.
  std::optional<Vec3> declared_odometer_lever_arm_body;
  std::optional<double> declared_scanner_time_offset_s;
  std::optional<double> declared_odometer_time_offset_s;
  // residual errors of the calibration (1 sigma)
  double lever_arm_residual_m = 0.0005;
  double boresight_residual_rad = 8.726646259971648e-05;   // 0.005 deg
  double mounting_residual_rad = 8.726646259971648e-05;    // 0.005 deg
  double inclinometer_zero_residual_rad = 3.490658503988659e-05;  // 0.002 deg
  double time_offset_residual_s = 0.0002;
};

// The trolley's body against its track. The body is not tangent to the track: its
// heading is the track's plus a crab angle k * curvature (k = crab_per_curvature_m, the
// offset of the trolley's reference point from the middle of its wheelbase) plus a
// Gauss-Markov wander along the track (the play of the wheels against the rails). The
// INS and the scanner follow the body; the track centre (position) follows the track.
enum class TrolleyModel { Ideal, Realistic };
struct TrolleyConfig {
  TrolleyModel model = TrolleyModel::Ideal;   // the preset last applied (set_trolley_model)
  double crab_per_curvature_m = 0.0;          // crab (rad) = k * curvature (1/m)
  double crab_wander_sigma_rad = 0.0;
  double crab_wander_correlation_m = 20.0;    // along the track; standing still it stays
};

struct SurveyMeta {
  std::string crs;
  double start_chainage_m = 0.0;
  int chainage_direction = 1;
  double grid_convergence_rad = 0.0;   // the INS outputs true heading = grid + convergence
  double grid_scale_factor = 1.0;      // odometer ground distance = grid distance / k
};

struct TruthConfig {
  double trajectory_interval_s = 0.001;  // SPEC 4 asks 1 ms or finer; long scenarios may use more
};

struct ScenarioConfig {
  std::string name;
  std::uint64_t seed = 1;
  // Knobs that other modules' tests set (more live in the simulator's own structs):
  double cruise_speed_m_s = 1.0;
  double scan_profiles_per_s = 55.0;     // scanner profile rate
  int scan_points_per_profile = 20000;   // beam positions over 360 deg
  bool write_scan = true;                // false: no scan.las (trajectory-only tests)
  bool write_target_observations = true; // target_observations.csv (manual picks)
  bool write_calibration_files = true;   // SPEC 5 files beside the survey

  SurveyMeta survey;
  AlignmentConfig alignment;
  TunnelConfig tunnel;
  std::vector<TargetPlacement> targets;
  MotionConfig motion;
  ImuConfig imu;
  OdometerConfig odometer;
  InclinometerConfig inclinometer;
  ScannerConfig scanner;
  TotalStationConfig total_station;
  ReferenceConfig reference;
  CalibrationSetup calibration;
  TrolleyConfig trolley;
  TruthConfig truth;

  // Throws InputError naming the first bad field (STYLE 6: config structs validate themselves).
  void validate() const;
};

// The trolley presets (docs/simulator.md "Trolley"): Ideal = a wheel on the track
// centre, no slip events, no scale wander, no crab, no attitude wander, no odometer time
// offset; Realistic = the odometer wheel on the left rail head, a spin at the start, a
// skid at the stop and a wet-rail slip, a wandering odometer scale, crab, INS attitude
// wander and an odometer time offset. Sets only those fields; the heading step stays off.
void set_trolley_model(ScenarioConfig& config, TrolleyModel model);

// Built-in scenarios: "paper-260m", "metro-2km", "long-10km". Unknown name: InputError.
ScenarioConfig make_scenario(std::string_view name, std::uint64_t seed = 1);

// Every parameter overridable from a scenario TOML file (docs/simulator.md).
// Unknown keys and wrong types throw InputError (file, line, key).
void apply_scenario_file(ScenarioConfig& config, const std::filesystem::path& toml_path);

struct SimulationSummary {
  std::filesystem::path survey_dir;   // OUT/survey
  std::filesystem::path truth_dir;    // OUT/truth
  std::uint64_t scan_points = 0;
  double length_m = 0.0;
  double duration_s = 0.0;
};

// Expected output size before writing.
struct OutputEstimate {
  std::uint64_t scan_points = 0;
  std::uint64_t bytes = 0;
  double duration_s = 0.0;
};
OutputEstimate estimate_output(const ScenarioConfig& config);

SimulationSummary simulate_survey(const ScenarioConfig& config, const std::filesystem::path& out_dir,
                                  Feedback& feedback = null_feedback());

}  // namespace tmls::sim
