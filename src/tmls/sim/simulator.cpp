// simulate_survey: OUT/survey (SPEC 2) and OUT/truth (SPEC 4), streamed in chunks.
#include "tmls/sim/simulator.hpp"

#include <fmt/format.h>
#include <tbb/parallel_invoke.h>

#include <cmath>
#include <memory>

#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/atomic_file.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/sim/calibration_data.hpp"
#include "tmls/sim/odometer.hpp"
#include "tmls/sim/scanner.hpp"
#include "tmls/sim/sensors.hpp"

namespace tmls::sim {
namespace {

constexpr std::uint64_t kBytesPerLasPoint = 30;  // format 6

Span survey_span(const TruthModel& truth) { return {0.0, truth.motion().duration_s()}; }
Span scan_span(const ScenarioConfig& c, const TruthModel& truth) {
  const MotionProfile& m = truth.motion();
  return {std::max(0.0, m.motion_begin_s() - c.scanner.record_static_s),
          std::min(m.duration_s(), m.motion_end_s() + c.scanner.record_static_s)};
}

std::string deg_array(const MountingAngles& m) {
  return fmt::format("[{:.9f}, {:.9f}, {:.9f}]", rad_to_deg(m.roll), rad_to_deg(m.pitch), rad_to_deg(m.heading));
}
std::string vec_array(const Vec3& v, double scale = 1.0, int decimals = 6) {
  return fmt::format("[{:.{}f}, {:.{}f}, {:.{}f}]", v.x() * scale, decimals, v.y() * scale, decimals,
                     v.z() * scale, decimals);
}

std::string params_toml(const ScenarioConfig& c, const InjectedErrors& e, const TruthModel& truth,
                        std::uint64_t scan_points) {
  const double deg_per_h = rad_to_deg(1.0) * 3600.0;
  const CalibrationSetup& cal = c.calibration;
  std::string s;
  s += "# tmls simulate: every injected error (SPEC 4). Models: docs/simulator.md.\n";
  s += fmt::format("scenario = \"{}\"\nseed = {}\nscan_points = {}\n", c.name, c.seed, scan_points);
  s += fmt::format("duration_s = {:.6f}\nmotion_begin_s = {:.6f}\nmotion_end_s = {:.6f}\ntravel_length_m = {:.6f}\n",
                   truth.motion().duration_s(), truth.motion().motion_begin_s(), truth.motion().motion_end_s(),
                   truth.motion().travel_length_m());
  s += fmt::format("truth_trajectory_interval_s = {}\n", c.truth.trajectory_interval_s);
  s += "\n[ins]\n# output angle = true angle of C_i^n + error + jitter + noise;\n";
  s += "# heading_error(t) = heading_alignment + gyro_bias[2] t + scale_factor (heading_i(t) - heading_i(0)) + ARW\n";
  s += "# pitch_error(t) = pitch_alignment + gyro_bias[1] t + ARW; roll_error(t) = roll_alignment + gyro_bias[0] t + ARW\n";
  s += fmt::format("heading_alignment_error_deg = {:.9f}\n", rad_to_deg(e.imu_heading_alignment_rad));
  s += fmt::format("pitch_alignment_error_deg = {:.9f}\n", rad_to_deg(e.imu_pitch_alignment_rad));
  s += fmt::format("roll_alignment_error_deg = {:.9f}\n", rad_to_deg(e.imu_roll_alignment_rad));
  s += fmt::format("gyro_bias_deg_per_h = {}  # drift of [roll, pitch, heading] errors\n",
                   vec_array(e.gyro_bias_rad_per_s, deg_per_h, 9));
  s += fmt::format("gyro_scale_factor = {:.9e}\n", e.gyro_scale_factor);
  s += fmt::format("angle_random_walk_deg_per_sqrt_h = {}\n",
                   rad_to_deg(c.imu.angle_random_walk_rad_per_sqrt_s) * 60.0);
  s += fmt::format("output_noise_deg = {}\n", rad_to_deg(c.imu.output_noise_rad));
  s += fmt::format("jitter_amplitude_deg = {}\njitter_frequency_hz = {}\n", rad_to_deg(c.imu.jitter_amplitude_rad),
                   c.imu.jitter_frequency_hz);
  s += fmt::format("jitter_phase_rad = [{:.9f}, {:.9f}, {:.9f}]  # roll, pitch, heading\n", e.jitter_phase[0],
                   e.jitter_phase[1], e.jitter_phase[2]);
  s += fmt::format("time_jitter_s = {}\nrate_hz = {}\n", c.imu.time_jitter_s, c.imu.rate_hz);
  s += "# + Gauss-Markov wander per axis (sigma, correlation time); + heading_step_deg from heading_step_time_s on\n";
  s += fmt::format("attitude_wander_sigma_deg = {}\nattitude_wander_correlation_s = {}\n",
                   rad_to_deg(c.imu.attitude_wander_sigma_rad), c.imu.attitude_wander_correlation_s);
  s += fmt::format("heading_step_deg = {}\n", e.heading_step_time_s >= 0.0 ? rad_to_deg(c.imu.heading_step_rad) : 0.0);
  if (e.heading_step_time_s >= 0.0) {
    s += fmt::format("heading_step_time_s = {:.6f}\nheading_step_chainage_m = {:.6f}\n", e.heading_step_time_s,
                     truth.pose(e.heading_step_time_s).chainage_m);
  }
  for (const HeadingStepEvent& h : e.heading_steps)
    s += fmt::format("\n[[imu.heading_step]]  # the heading error changes by size_deg from time_s on\n"
                     "time_s = {:.6f}\nchainage_m = {:.6f}\nsize_deg = {:.9f}\n",
                     h.time_s, h.chainage_m, rad_to_deg(h.size_rad));
  s += "\n[odometer]\n# reading(odometer time t) at survey time u = t + time_offset_s - latency_s:\n";
  s += "# quantise(((1 + scale_error) X(u) + integral of eps dX) / grid_scale_factor),\n";
  s += "# X = wheel distance (track distance + integral of (omega x lever_arm)_x) - slip + slip events,\n";
  s += "# eps = Gauss-Markov scale wander + scale_wear_per_km * distance; truth/odometer.csv has them\n";
  s += fmt::format("lever_arm_m = {}\n", vec_array(cal.odometer_lever_arm_body, 1.0, 9));
  s += fmt::format("time_offset_s = {:.9f}\n", cal.odometer_time_offset_s);
  s += fmt::format("scale_error = {:.9e}\n", e.odometer_scale_error);
  s += fmt::format("latency_s = {}\nresolution_m = {}\n", c.odometer.latency_s, c.odometer.resolution_m);
  s += fmt::format("slip_while_accelerating = {}\nslip_random_walk_m_per_sqrt_m = {}\nrate_hz = {}\n",
                   c.odometer.slip_while_accelerating, c.odometer.slip_random_walk_m_per_sqrt_m, c.odometer.rate_hz);
  s += fmt::format("scale_wander_sigma = {}\nscale_wander_correlation_s = {}\nscale_wear_per_km = {}\n",
                   c.odometer.scale_wander_sigma, c.odometer.scale_wander_correlation_s, c.odometer.scale_wear_per_km);
  s += fmt::format("slip_events = {}\n", e.slips.size());
  for (const SlipEvent& slip : e.slips) {
    s += fmt::format("\n[[odometer.slip]]  # counted minus run, a cosine step over duration_s\nkind = \"{}\"\n"
                     "time_s = {:.6f}\nchainage_m = {:.6f}\nsize_m = {:.6f}\nduration_s = {}\n",
                     slip.kind, slip.time_s, slip.chainage_m, slip.size_m, slip.duration_s);
  }
  s += "\n[trolley]\n# heading of b = heading of the track + crab; crab = crab_per_curvature_m * curvature + wander(s)\n";
  s += fmt::format("model = \"{}\"\n", c.trolley.model == TrolleyModel::Realistic ? "realistic" : "ideal");
  s += fmt::format("crab_per_curvature_m = {}\ncrab_wander_sigma_deg = {}\ncrab_wander_correlation_m = {}\n",
                   c.trolley.crab_per_curvature_m, rad_to_deg(c.trolley.crab_wander_sigma_rad),
                   c.trolley.crab_wander_correlation_m);
  s += "\n[inclinometer]\n# reading = lowpass(tilt of the specific force in b) + zero + noise, quantised\n";
  s += fmt::format("zero_deg = [{:.9f}, {:.9f}]\n", rad_to_deg(cal.inclinometer_zero_roll_rad),
                   rad_to_deg(cal.inclinometer_zero_pitch_rad));
  s += fmt::format("noise_deg = {}\nresolution_deg = {}\nlowpass_tau_s = {}\nlever_arm_m = {}\nrate_hz = {}\n",
                   rad_to_deg(c.inclinometer.noise_rad), rad_to_deg(c.inclinometer.resolution_rad),
                   c.inclinometer.lowpass_tau_s, vec_array(c.inclinometer.lever_arm_body), c.inclinometer.rate_hz);
  s += "\n[calibration]\n# true values (the sensors obey these); survey.toml holds nominal = true + residual\n";
  s += fmt::format("scanner_lever_arm_m = {}\n", vec_array(cal.scanner_lever_arm_body, 1.0, 9));
  s += fmt::format("scanner_boresight_deg = {}\n", deg_array(cal.scanner_boresight));
  s += fmt::format("imu_mounting_deg = {}\n", deg_array(cal.imu_mounting));
  s += fmt::format("inclinometer_zero_deg = [{:.9f}, {:.9f}]\n", rad_to_deg(cal.inclinometer_zero_roll_rad),
                   rad_to_deg(cal.inclinometer_zero_pitch_rad));
  s += fmt::format("scanner_time_offset_s = {:.9f}\n", cal.scanner_time_offset_s);
  s += fmt::format("prism_lever_arm_m = {}\n", vec_array(cal.prism_lever_arm_body));
  s += fmt::format("odometer_lever_arm_m = {}\n", vec_array(cal.odometer_lever_arm_body, 1.0, 9));
  s += fmt::format("odometer_time_offset_s = {:.9f}\n", cal.odometer_time_offset_s);
  s += "\n[calibration_error]\n# nominal (survey.toml) - true\n";
  s += fmt::format("scanner_lever_arm_m = {}\n", vec_array(e.nominal_lever_arm_body - cal.scanner_lever_arm_body, 1.0, 9));
  auto diff = [](const MountingAngles& a, const MountingAngles& b) {
    return MountingAngles{a.roll - b.roll, a.pitch - b.pitch, a.heading - b.heading};
  };
  s += fmt::format("scanner_boresight_deg = {}\n", deg_array(diff(e.nominal_boresight, cal.scanner_boresight)));
  s += fmt::format("imu_mounting_deg = {}\n", deg_array(diff(e.nominal_imu_mounting, cal.imu_mounting)));
  s += fmt::format("inclinometer_zero_deg = [{:.9f}, {:.9f}]\n",
                   rad_to_deg(e.nominal_inclinometer_zero_roll_rad - cal.inclinometer_zero_roll_rad),
                   rad_to_deg(e.nominal_inclinometer_zero_pitch_rad - cal.inclinometer_zero_pitch_rad));
  s += fmt::format("scanner_time_offset_s = {:.9f}\n", e.nominal_scanner_time_offset_s - cal.scanner_time_offset_s);
  s += fmt::format("odometer_lever_arm_m = {}\n",
                   vec_array(e.nominal_odometer_lever_arm_body - cal.odometer_lever_arm_body, 1.0, 9));
  s += fmt::format("odometer_time_offset_s = {:.9f}\n", e.nominal_odometer_time_offset_s - cal.odometer_time_offset_s);
  s += "\n[scanner]\n";
  s += fmt::format("profiles_per_s = {}\npoints_per_profile = {}\nfield_of_view_deg = {}\n", c.scan_profiles_per_s,
                   c.scan_points_per_profile, rad_to_deg(c.scanner.field_of_view_rad));
  s += fmt::format("range_noise_m = {}\nangle_noise_deg = {}\nmin_range_m = {}\n", c.scanner.range_noise_m,
                   rad_to_deg(c.scanner.angle_noise_rad), c.scanner.min_range_m);
  s += fmt::format("pick_noise_m = {}\n", c.scanner.pick_noise_m);
  s += "\n[total_station]\n";
  s += fmt::format("range_sigma_m = {}\nrange_sigma_ppm = {}\nangle_sigma_arcsec = {}\nstation_distance_m = {}\n",
                   c.total_station.range_sigma_m, c.total_station.range_sigma_ppm,
                   rad_to_deg(c.total_station.angle_sigma_rad) * 3600.0, c.total_station.station_distance_m);
  s += "\n[reference]\n";
  s += fmt::format("position_sigma_m = {}\ncorrelation_s = {}\nattitude_sigma_deg = {}\nrate_hz = {}\n",
                   c.reference.position_sigma_m, c.reference.correlation_s,
                   rad_to_deg(c.reference.attitude_sigma_rad), c.reference.rate_hz);
  s += "\n[tunnel]\n";
  s += fmt::format("inner_radius_m = {}\naxis_height_m = {}\nbed_depth_m = {}\nring_length_m = {}\n",
                   c.tunnel.inner_radius_m, c.tunnel.axis_height_m, c.tunnel.bed_depth_m, c.tunnel.ring_length_m);
  return s;
}

SurveyConfig survey_config(const ScenarioConfig& c, const InjectedErrors& e, const std::filesystem::path& dir) {
  SurveyConfig s;
  s.folder = dir;
  s.toml_path = dir / "survey.toml";
  s.survey.name = c.name;
  s.survey.crs = c.survey.crs;
  s.survey.start_chainage_m = c.survey.start_chainage_m;
  s.survey.chainage_direction = c.survey.chainage_direction;
  s.survey.grid_convergence_rad = c.survey.grid_convergence_rad;
  s.survey.grid_scale_factor = c.survey.grid_scale_factor;
  s.files.imu = dir / "imu.csv";
  s.files.odometer = dir / "odometer.csv";
  s.files.inclinometer = dir / "inclinometer.csv";
  // SPEC 2 requires a scan; without write_scan it is a valid LAS with no points.
  s.files.scan = {dir / "scan.las"};
  s.files.targets = dir / "targets.csv";
  if (c.write_target_observations) s.files.target_observations = dir / "target_observations.csv";
  if (c.reference.enabled) s.files.reference = dir / "reference.csv";
  s.calibration.scanner_lever_arm_body = e.nominal_lever_arm_body;
  s.calibration.scanner_boresight = e.nominal_boresight;
  s.calibration.imu_mounting = e.nominal_imu_mounting;
  s.calibration.inclinometer_zero_roll_rad = e.nominal_inclinometer_zero_roll_rad;
  s.calibration.inclinometer_zero_pitch_rad = e.nominal_inclinometer_zero_pitch_rad;
  s.calibration.scanner_time_offset_s = e.nominal_scanner_time_offset_s;
  s.calibration.prism_lever_arm_body = c.calibration.prism_lever_arm_body;
  s.calibration.odometer_lever_arm_body = e.nominal_odometer_lever_arm_body;
  s.calibration.odometer_time_offset_s = e.nominal_odometer_time_offset_s;
  // [sensors]: the a-priori 1-sigma accuracies the errors were drawn with.
  s.sensors.gyro_bias_rad_per_s = c.imu.gyro_bias_sigma_rad_per_s;
  s.sensors.angle_random_walk_rad_per_sqrt_s = c.imu.angle_random_walk_rad_per_sqrt_s;
  s.sensors.heading_alignment_rad = c.imu.heading_alignment_sigma_rad;
  s.sensors.level_alignment_rad = c.imu.level_alignment_sigma_rad;
  s.sensors.odometer_scale = c.odometer.scale_error_sigma;
  s.sensors.inclinometer_static_rad = c.inclinometer.noise_rad;
  s.sensors.inclinometer_zero_sigma_rad = c.calibration.inclinometer_zero_residual_rad;
  s.sensors.inclinometer_time_constant_s = c.inclinometer.lowpass_tau_s;
  s.sensors.control_point_m = 0.002;
  s.sensors.attitude_wander_rad = c.imu.attitude_wander_sigma_rad;
  s.sensors.attitude_wander_correlation_s = c.imu.attitude_wander_correlation_s;
  s.sensors.crab_wander_rad = c.trolley.crab_wander_sigma_rad;
  s.sensors.crab_wander_correlation_m = c.trolley.crab_wander_correlation_m;
  s.targets.diameter_m = 0.15;
  s.targets.min_intensity = 50000;
  return s;
}

CalibrationTruth calibration_truth(const ScenarioConfig& c) {
  CalibrationTruth t;
  t.scanner_lever_arm_body = c.calibration.scanner_lever_arm_body;
  t.scanner_boresight = c.calibration.scanner_boresight;
  t.imu_mounting = c.calibration.imu_mounting;
  t.inclinometer_zero_roll_rad = c.calibration.inclinometer_zero_roll_rad;
  t.inclinometer_zero_pitch_rad = c.calibration.inclinometer_zero_pitch_rad;
  t.scene.tunnel_radius_m = c.tunnel.inner_radius_m;
  t.scene.tunnel_axis_height_m = c.tunnel.axis_height_m;
  t.scene.ins_heading_offset_rad = c.survey.grid_convergence_rad;
  return t;
}

std::string human_bytes(std::uint64_t b) {
  if (b >= (1ULL << 30)) return fmt::format("{:.1f} GB", static_cast<double>(b) / (1ULL << 30));
  return fmt::format("{:.1f} MB", static_cast<double>(b) / (1ULL << 20));
}

}  // namespace

OutputEstimate estimate_output(const ScenarioConfig& c) {
  const MotionProfile motion(c.motion, c.cruise_speed_m_s);
  OutputEstimate e;
  e.duration_s = motion.duration_s();
  const double scan_s = std::min(motion.duration_s(), motion.motion_end_s() + c.scanner.record_static_s) -
                        std::max(0.0, motion.motion_begin_s() - c.scanner.record_static_s);
  if (c.write_scan) {
    const double fov = c.scanner.field_of_view_rad / kTwoPi;
    e.scan_points = static_cast<std::uint64_t>(scan_s * c.scan_profiles_per_s * c.scan_points_per_profile * fov);
  }
  const double d = e.duration_s;
  e.bytes = e.scan_points * kBytesPerLasPoint +
            static_cast<std::uint64_t>(d * (c.imu.rate_hz * 45.0 + c.odometer.rate_hz * 18.0 +
                                            c.inclinometer.rate_hz * 24.0 + c.odometer.rate_hz * 6.0 +
                                            (c.reference.enabled ? c.reference.rate_hz * 70.0 : 0.0) +
                                            110.0 / c.truth.trajectory_interval_s));
  return e;
}

SimulationSummary simulate_survey(const ScenarioConfig& config, const std::filesystem::path& out_dir,
                                  Feedback& feedback) {
  config.validate();
  if (config.motion.static_start_s < 20.0 || config.motion.static_end_s < 20.0) {
    feedback.warn(fmt::format("static spans of {} s and {} s: the roll correction wants at least 20 s each",
                              config.motion.static_start_s, config.motion.static_end_s));
  }
  const TruthModel truth(config);
  const Tunnel tunnel(config.tunnel, truth.alignment(), [&truth](double s) { return truth.chainage_of_s(s); });
  const InjectedErrors errors = draw_errors(config);

  SimulationSummary summary;
  // SurveyFiles holds absolute paths (io/survey.hpp): a relative --out is taken
  // from the working folder, and survey.toml then names the files relative to itself.
  const std::filesystem::path out_abs = std::filesystem::absolute(out_dir).lexically_normal();
  summary.survey_dir = out_abs / "survey";
  summary.truth_dir = out_abs / "truth";
  summary.length_m = config.motion.travel_length_m;
  summary.duration_s = truth.motion().duration_s();
  std::filesystem::create_directories(summary.survey_dir);
  std::filesystem::create_directories(summary.truth_dir);

  const OutputEstimate estimate = estimate_output(config);
  feedback.info(fmt::format("simulating {} (seed {}): {:.0f} m in {:.0f} s, about {} scan points, {} to write",
                            config.name, config.seed, summary.length_m, summary.duration_s, estimate.scan_points,
                            human_bytes(estimate.bytes)));

  const std::vector<MeasuredTarget> targets = place_and_measure_targets(config, truth, tunnel);
  for (const MeasuredTarget& t : targets) {
    if (t.crossing_time_s < 0.0) {
      feedback.warn(fmt::format("target {} at chainage {:.3f} m is not passed by the trolley",
                                t.truth.placement.id, t.truth.placement.chainage_m));
    }
  }

  const Span span = survey_span(truth);
  const std::filesystem::path& sd = summary.survey_dir;
  const std::filesystem::path& td = summary.truth_dir;
  {
    ProgressScope progress(feedback, "sensors", 0);
    tbb::parallel_invoke([&] { write_imu_csv(sd / "imu.csv", config, truth, errors, span); },
                         [&] { write_odometer_csv(sd / "odometer.csv", td / "odometer.csv", config, truth, errors, span); },
                         [&] { write_inclinometer_csv(sd / "inclinometer.csv", config, truth, span); },
                         [&] {
                           if (config.reference.enabled) write_reference_csv(sd / "reference.csv", config, truth, span);
                         },
                         [&] {
                           write_truth_trajectory_csv(td / "trajectory.csv", truth, span,
                                                      config.truth.trajectory_interval_s);
                         });
  }
  write_targets_csv(sd / "targets.csv", targets);
  write_truth_targets_csv(td / "targets.csv", targets);
  if (config.write_target_observations) {
    write_target_observations_csv(sd / "target_observations.csv", config, truth, targets);
  }
  if (config.write_scan) {
    summary.scan_points = write_scan_las(config, truth, tunnel, targets, scan_span(config, truth), sd / "scan.las", feedback);
  } else {
    LasWriter empty(sd / "scan.las", scan_writer_options());
    empty.close();
  }
  write_file_atomically(td / "params.toml", params_toml(config, errors, truth, summary.scan_points));
  if (config.write_calibration_files) {
    const std::filesystem::path cal_dir = out_dir / "calibration";
    std::filesystem::create_directories(cal_dir);
    write_calibration_files(calibration_truth(config), CalibrationNoise{}, static_cast<unsigned>(config.seed),
                            cal_dir);
  }
  // survey.toml last: a survey folder with one is complete.
  write_survey_config(survey_config(config, errors, sd), sd / "survey.toml");
  return summary;
}

}  // namespace tmls::sim
