// A simulated survey read back with the project's readers, its scan rebuilt from the
// truth (SPEC 1), and the statistics of its injected errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>

#include "sim_test_util.hpp"
#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/sim/scanner.hpp"
#include "tmls/sim/sensors.hpp"

namespace tmls::sim {
namespace {

class SimSurvey : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    config_ = new ScenarioConfig(test::small_scenario());
    dir_ = new fs::path(test::scratch_dir("survey"));
    summary_ = new SimulationSummary(simulate_survey(*config_, *dir_));
    truth_ = new Trajectory(read_reference_csv(summary_->truth_dir / "trajectory.csv"));
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(*dir_, ec);
    delete truth_;
    delete summary_;
    delete dir_;
    delete config_;
  }
  static ScenarioConfig* config_;
  static fs::path* dir_;
  static SimulationSummary* summary_;
  static Trajectory* truth_;
};
ScenarioConfig* SimSurvey::config_ = nullptr;
fs::path* SimSurvey::dir_ = nullptr;
SimulationSummary* SimSurvey::summary_ = nullptr;
Trajectory* SimSurvey::truth_ = nullptr;

double mean(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / v.size(); }
double stddev(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / (v.size() - 1));
}

TEST_F(SimSurvey, EverythingPassesTheProjectReaders) {
  const SurveyConfig survey = read_survey_config(summary_->survey_dir);
  EXPECT_EQ(survey.survey.name, "small");
  const SurveyData data = read_survey_data(survey);
  EXPECT_GT(data.imu.size(), 200.0 * (summary_->duration_s - 1.0));
  EXPECT_GT(data.odometer.size(), 100.0 * (summary_->duration_s - 1.0));
  ASSERT_TRUE(data.inclinometer.has_value());
  ASSERT_TRUE(data.reference.has_value());
  EXPECT_EQ(data.targets.size(), config_->targets.size());
  EXPECT_EQ(data.target_observations.size(), config_->targets.size());
  ASSERT_EQ(survey.files.scan.size(), 1u);
  LasReader las(survey.files.scan.front());
  EXPECT_EQ(las.header().point_count, summary_->scan_points);
  EXPECT_EQ(las.header().point_format, 6);
  EXPECT_GT(summary_->scan_points, 10000u);
  // truth/ is beside the survey, never inside it (SPEC 4).
  EXPECT_EQ(summary_->truth_dir.parent_path(), summary_->survey_dir.parent_path());
  const Trajectory truth = read_reference_csv(summary_->truth_dir / "trajectory.csv");
  EXPECT_NEAR(truth.time_s[1] - truth.time_s[0], 0.001, 1e-12);
}

TEST_F(SimSurvey, ScanPointsRebuiltFromTheTruthLieOnTheTunnelWithinTheRangeNoise) {
  const TruthModel model(*config_);
  const Tunnel tunnel(config_->tunnel, model.alignment());
  const CalibrationSetup& cal = config_->calibration;
  const Mat3 R_body_scanner = R_parent_from_mounting(cal.scanner_boresight);
  LasReader las(summary_->survey_dir / "scan.las");
  std::vector<LasPoint> points;
  std::vector<double> residuals, exact;
  double exact_max = 0.0;
  const std::vector<MeasuredTarget> targets = place_and_measure_targets(*config_, model, tunnel);
  const ScanSimulator scanner(*config_, model, tunnel, targets, {0.0, 1.0});
  std::size_t hint = 0, profiles = 0;
  double previous_angle = 1e9;
  const double bed_up = -(config_->tunnel.axis_height_m + config_->tunnel.bed_depth_m);
  while (las.read(points, 200000) > 0) {
    for (std::size_t i = 0; i < points.size(); ++i) {
      const LasPoint& p = points[i];
      if (p.scan_angle_deg < previous_angle) ++profiles;  // SPEC 2: a profile begins where the angle wraps
      previous_angle = p.scan_angle_deg;
      EXPECT_EQ(p.x, 0.0);  // in the profile plane
      if (i % 5 != 0) continue;
      // SPEC 1: p_n = r_n + C_b^n (l_b + C_s^b p_s), at survey time = scanner time + offset.
      const Pose pose = interpolate_pose(*truth_, p.gps_time + cal.scanner_time_offset_s, &hint);
      const Vec3 p_nav =
          pose.position_nav + pose.R_nav_body * (cal.scanner_lever_arm_body + R_body_scanner * Vec3(p.x, p.y, p.z));
      const test::AxisDistance d = test::axis_distance(tunnel, model.alignment(), p_nav, model.alignment_s(pose.time_s));
      const double wall = d.radial_m - config_->tunnel.inner_radius_m;
      const double joint = wall - config_->tunnel.joint_depth_m;
      const double bed = d.up_m - bed_up;
      double r = wall;
      if (std::abs(joint) < std::abs(r)) r = joint;
      if (std::abs(bed) < std::abs(r)) r = bed;
      residuals.push_back(r);
      if (i % 97 == 0) {
        // Against the exact hit of the same beam from the continuous true pose (no grid).
        const double angle = std::atan2(-p.y, -p.z);  // SPEC 2: d_s = (0, -sin a, -cos a)
        const RayHit hit = scanner.cast_true(pose.time_s, angle);
        const Vec3 beam_nav = pose.R_nav_body * R_body_scanner * Vec3(0.0, -std::sin(angle), -std::cos(angle));
        const Vec3 diff = p_nav - hit.point_nav;
        exact.push_back(diff.dot(beam_nav));                           // the range noise
        EXPECT_LT((diff - diff.dot(beam_nav) * beam_nav).norm(), 2e-4);  // across: quantisation only
      }
    }
  }
  for (double e : exact) exact_max = std::max(exact_max, std::abs(e));
  ASSERT_GT(exact.size(), 100u);
  EXPECT_NEAR(stddev(exact), config_->scanner.range_noise_m, 0.2 * config_->scanner.range_noise_m);
  EXPECT_EQ(summary_->scan_points, profiles * 889u);  // every beam of the 320 deg hits the closed tunnel
  EXPECT_LT(exact_max, 5.0 * config_->scanner.range_noise_m + 1e-4);
  ASSERT_GT(residuals.size(), 1000u);
  std::vector<double> abs_r(residuals.size());
  std::transform(residuals.begin(), residuals.end(), abs_r.begin(), [](double v) { return std::abs(v); });
  std::sort(abs_r.begin(), abs_r.end());
  // Range noise 0.5 mm (the surface normal is near the beam), 0.05 mm LAS quantisation.
  EXPECT_LT(abs_r[abs_r.size() * 999 / 1000], 2.5e-3);
  EXPECT_LT(std::abs(mean(residuals)), 1e-4);
  EXPECT_NEAR(stddev(residuals), 0.5e-3, 0.15e-3);
}

TEST_F(SimSurvey, TargetsAreBrightAndTheWallIsNot) {
  const CalibrationSetup& cal = config_->calibration;
  const Mat3 R_body_scanner = R_parent_from_mounting(cal.scanner_boresight);
  std::vector<Vec3> centres;
  for (const Target& t : read_targets_csv(summary_->truth_dir / "targets.csv")) centres.push_back(t.position_nav);
  LasReader las(summary_->survey_dir / "scan.las");
  std::vector<LasPoint> points;
  std::size_t hint = 0, bright = 0, inside = 0;
  while (las.read(points, 200000) > 0) {
    for (const LasPoint& p : points) {
      const Pose pose = interpolate_pose(*truth_, p.gps_time + cal.scanner_time_offset_s, &hint);
      const Vec3 p_nav =
          pose.position_nav + pose.R_nav_body * (cal.scanner_lever_arm_body + R_body_scanner * Vec3(p.x, p.y, p.z));
      double nearest = 1e9;
      for (const Vec3& c : centres) nearest = std::min(nearest, (p_nav - c).norm());
      if (p.intensity >= 50000) ++bright;
      if (nearest < 0.07) {
        ++inside;
        EXPECT_GE(p.intensity, 50000);
      } else if (nearest > 0.08) {
        EXPECT_LT(p.intensity, 50000);
      }
    }
  }
  EXPECT_GT(inside, 4u * 5u);
  EXPECT_GE(bright, inside);
}

TEST_F(SimSurvey, TargetObservationsAreTheCentresInTheScannerFrame) {
  const SurveyConfig survey = read_survey_config(summary_->survey_dir);
  const auto obs = read_target_observations_csv(survey.files.target_observations);
  const auto truth_targets = read_targets_csv(summary_->truth_dir / "targets.csv");
  const TruthModel model(*config_);
  for (const TargetObservation& o : obs) {
    const auto it = std::find_if(truth_targets.begin(), truth_targets.end(), [&](const Target& t) { return t.id == o.id; });
    ASSERT_NE(it, truth_targets.end());
    const Vec3 p = scanner_point(model, config_->calibration, it->position_nav,
                                 o.time_s + config_->calibration.scanner_time_offset_s);
    EXPECT_NEAR(p.x(), 0.0, 1e-6);
    EXPECT_NEAR((p - o.position_scanner).norm(), 0.0, 5.0 * config_->scanner.pick_noise_m);
  }
}

TEST_F(SimSurvey, InjectedErrorsShowInTheSensorData) {
  const SurveyConfig survey = read_survey_config(summary_->survey_dir);
  const SurveyData data = read_survey_data(survey);
  const InjectedErrors e = draw_errors(*config_);
  const TruthModel model(*config_);
  const Mat3 R_body_imu = R_parent_from_mounting(config_->calibration.imu_mounting);
  // INS during the first static span: heading, pitch and roll errors = alignment errors.
  std::vector<double> dh, dp, dr;
  for (std::size_t i = 0; i < data.imu.size() && data.imu.time_s[i] < 5.0; ++i) {
    const Attitude truth = attitude_from_R_nav(model.pose(data.imu.time_s[i]).R_nav_body * R_body_imu);
    const Attitude ins = data.imu.attitude_nav_imu(i);
    dh.push_back(wrap_pi(ins.heading - truth.heading));
    dp.push_back(ins.pitch - truth.pitch);
    dr.push_back(ins.roll - truth.roll);
  }
  const double tol = deg_to_rad(0.002);  // noise and jitter average out; ARW over 5 s is ~0.0005 deg
  EXPECT_NEAR(mean(dh), e.imu_heading_alignment_rad, tol);
  EXPECT_NEAR(mean(dp), e.imu_pitch_alignment_rad, tol);
  EXPECT_NEAR(mean(dr), e.imu_roll_alignment_rad, tol);
  EXPECT_NEAR(stddev(dh), std::hypot(config_->imu.output_noise_rad, config_->imu.jitter_amplitude_rad / std::sqrt(2.0)),
              0.3 * config_->imu.output_noise_rad);

  // Odometer: the final reading = (1 + scale error) travelled, within the slip.
  const double travelled = config_->motion.travel_length_m;
  EXPECT_NEAR(data.odometer.distance_m.back() / travelled - 1.0, e.odometer_scale_error, 1.5e-4);

  // Inclinometer standing still: true tilt + zero offset, 0.01 deg noise.
  const InclinometerSeries& inc = *data.inclinometer;
  std::vector<double> droll;
  for (std::size_t i = 0; i < inc.size() && inc.time_s[i] < 5.0; ++i) {
    if (inc.time_s[i] < 2.0) continue;  // the low-pass settles
    droll.push_back(inc.roll_rad[i] - model.pose(inc.time_s[i]).attitude.roll);
  }
  EXPECT_NEAR(mean(droll), config_->calibration.inclinometer_zero_roll_rad, deg_to_rad(0.003));
  EXPECT_NEAR(stddev(droll), config_->inclinometer.noise_rad, 0.2 * config_->inclinometer.noise_rad);

  // In the 300 m arc at cruise the inclinometer feels the centripetal acceleration:
  // reading - true roll = -atan(v^2 / (g R)) (towards the inside of the curve).
  std::vector<double> excess, expected;
  for (std::size_t i = 0; i < inc.size(); ++i) {
    const double t = inc.time_s[i];
    const double s = model.alignment_s(t);
    if (s < 40.0 || s > 60.0 || t > model.motion().motion_end_s() - 10.0) continue;
    const double v = model.motion().speed(t);
    excess.push_back(inc.roll_rad[i] - config_->calibration.inclinometer_zero_roll_rad - model.pose(t).attitude.roll);
    expected.push_back(-std::atan(v * v / (9.80665 * 300.0)));
  }
  ASSERT_GT(excess.size(), 50u);
  EXPECT_NEAR(mean(excess), mean(expected), deg_to_rad(0.002));

  // Reference: 2 mm noise.
  const Trajectory& ref = *data.reference;
  std::vector<double> de;
  for (std::size_t i = 0; i < ref.size(); ++i) de.push_back(ref.position_nav[i].x() - model.pose(ref.time_s[i]).position_nav.x());
  EXPECT_NEAR(stddev(de), config_->reference.position_sigma_m, 0.6 * config_->reference.position_sigma_m);

  // Total station: within a few sigma of the truth.
  const auto measured = read_targets_csv(survey.files.targets);
  const auto exact = read_targets_csv(summary_->truth_dir / "targets.csv");
  for (std::size_t i = 0; i < measured.size(); ++i) {
    EXPECT_EQ(measured[i].id, exact[i].id);
    EXPECT_LT((measured[i].position_nav - exact[i].position_nav).norm(), 0.006);
  }
}

TEST(SimErrors, DrawnErrorsHaveTheConfiguredSpread) {
  ScenarioConfig c = make_scenario("paper-260m");
  std::vector<double> heading, level, bias, odo, lever;
  for (std::uint64_t seed = 1; seed <= 4000; ++seed) {
    c.seed = seed;
    const InjectedErrors e = draw_errors(c);
    heading.push_back(e.imu_heading_alignment_rad);
    level.push_back(e.imu_roll_alignment_rad);
    bias.push_back(e.gyro_bias_rad_per_s.z());
    odo.push_back(e.odometer_scale_error);
    lever.push_back(e.nominal_lever_arm_body.x() - c.calibration.scanner_lever_arm_body.x());
  }
  // 4000 draws: the sample standard deviation is within 5 % (3.4 sigma).
  EXPECT_NEAR(stddev(heading), c.imu.heading_alignment_sigma_rad, 0.05 * c.imu.heading_alignment_sigma_rad);
  EXPECT_NEAR(stddev(level), c.imu.level_alignment_sigma_rad, 0.05 * c.imu.level_alignment_sigma_rad);
  EXPECT_NEAR(stddev(bias), c.imu.gyro_bias_sigma_rad_per_s, 0.05 * c.imu.gyro_bias_sigma_rad_per_s);
  EXPECT_NEAR(stddev(odo), c.odometer.scale_error_sigma, 0.05 * c.odometer.scale_error_sigma);
  EXPECT_NEAR(stddev(lever), c.calibration.lever_arm_residual_m, 0.05 * c.calibration.lever_arm_residual_m);
  EXPECT_NEAR(mean(heading), 0.0, 0.06 * c.imu.heading_alignment_sigma_rad);
  // Fixed values override the draw.
  c.imu.heading_alignment_error_rad = 0.001;
  c.odometer.scale_error = -3e-4;
  const InjectedErrors fixed = draw_errors(c);
  EXPECT_EQ(fixed.imu_heading_alignment_rad, 0.001);
  EXPECT_EQ(fixed.odometer_scale_error, -3e-4);
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(SimDeterminism, SameSeedSameFilesOtherSeedOtherFiles) {
  ScenarioConfig c = test::small_scenario(11);
  c.scan_profiles_per_s = 2.0;
  c.scan_points_per_profile = 200;
  c.write_calibration_files = false;
  c.motion.travel_length_m = 20.0;
  c.motion.static_start_s = c.motion.static_end_s = 3.0;
  const fs::path dir = test::scratch_dir("determinism");
  simulate_survey(c, dir / "a");
  simulate_survey(c, dir / "b");
  c.seed = 12;
  simulate_survey(c, dir / "c");
  for (const char* f : {"survey/imu.csv", "survey/odometer.csv", "survey/scan.las", "truth/params.toml"}) {
    EXPECT_EQ(slurp(dir / "a" / f), slurp(dir / "b" / f)) << f;
  }
  EXPECT_NE(slurp(dir / "a/survey/imu.csv"), slurp(dir / "c/survey/imu.csv"));
  fs::remove_all(dir);
}

TEST(SimScenario, BuiltInScenariosAreValidAndUnknownNamesAreInputErrors) {
  for (const char* name : {"paper-260m", "metro-2km", "long-10km"}) {
    const ScenarioConfig c = make_scenario(name, 3);
    EXPECT_NO_THROW(c.validate()) << name;
    EXPECT_NO_THROW(TruthModel{c}) << name;
    EXPECT_GE(c.motion.static_start_s, 20.0);
    EXPECT_GE(c.motion.static_end_s, 20.0);
  }
  const ScenarioConfig paper = make_scenario("paper-260m");
  EXPECT_EQ(std::count_if(paper.targets.begin(), paper.targets.end(), [](const TargetPlacement& t) { return t.control; }),
            4);
  EXPECT_THROW(make_scenario("nowhere"), InputError);
}

TEST(SimScenario, ExampleFileAppliesAndUnknownKeysNameTheLine) {
  ScenarioConfig c = make_scenario("paper-260m");
  apply_scenario_file(c, fs::path(TMLS_SOURCE_DIR) / "scenarios/example.toml");
  EXPECT_EQ(c.name, "example-curve");
  EXPECT_DOUBLE_EQ(c.cruise_speed_m_s, 1.5);
  EXPECT_EQ(c.alignment.horizontal.size(), 5u);
  EXPECT_NEAR(c.imu.heading_alignment_sigma_rad, deg_to_rad(0.06), 1e-15);
  const fs::path dir = test::scratch_dir("scenario-file");
  std::ofstream(dir / "bad.toml") << "[motion]\ntravel_length_m = 100\ncruise_sped = 2\n";
  try {
    apply_scenario_file(c, dir / "bad.toml");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3u);
    EXPECT_EQ(e.column(), "motion.cruise_sped");
  }
  std::ofstream(dir / "limit.toml") << "[[alignment.horizontal]]\ntype = \"arc\"\nlength_m = 100\nradius_m = 200\n";
  EXPECT_THROW(apply_scenario_file(c, dir / "limit.toml"), InputError);
  fs::remove_all(dir);
}

TEST(SimScanner, ProfilesBeginStraightUpAndSkipTheGapBelow) {
  ScenarioConfig c = test::small_scenario();
  const TruthModel truth(c);
  const Tunnel tunnel(c.tunnel, truth.alignment());
  const std::vector<MeasuredTarget> targets;
  const ScanSimulator scanner(c, truth, tunnel, targets, {10.0, 11.0});
  EXPECT_EQ(scanner.profile_count(), 10u);
  EXPECT_EQ(scanner.beams_per_profile(), 889u);  // 320 of 360 deg of 1000 positions
  std::vector<LasPoint> pts;
  scanner.simulate(0, 1, pts);
  ASSERT_EQ(pts.size(), 889u);
  EXPECT_NEAR(pts.front().scan_angle_deg, -180.0, 1e-6);
  EXPECT_GT(pts.front().z, 2.0);  // straight up: the crown
  for (const LasPoint& p : pts) EXPECT_GE(std::abs(p.scan_angle_deg), 20.0 - 1e-4);
  for (std::size_t i = 1; i < pts.size(); ++i) {
    EXPECT_GT(pts[i].gps_time, pts[i - 1].gps_time);
    EXPECT_GT(pts[i].scan_angle_deg, pts[i - 1].scan_angle_deg);
  }
  // Scan angle 90 deg points toward -y (SPEC 2).
  const auto right = std::find_if(pts.begin(), pts.end(), [](const LasPoint& p) { return std::abs(p.scan_angle_deg - 90.0) < 0.2; });
  ASSERT_NE(right, pts.end());
  EXPECT_LT(right->y, -2.0);
  // Survey time = scanner time + offset (SPEC 2).
  EXPECT_NEAR(pts.front().gps_time, 10.0 - c.calibration.scanner_time_offset_s, 1e-12);
}

}  // namespace
}  // namespace tmls::sim
