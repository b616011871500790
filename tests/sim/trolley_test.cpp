// The realistic trolley (docs/simulator.md "Trolley"): the odometer wheel on a rail,
// slip events, a wandering odometer scale, clock offsets, the INS heading step and
// attitude wander, and the crab of the body against the track. Each model is checked
// against what it says, on files written by the simulator and read by the project's
// readers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>

#include <fmt/format.h>

#include "sim_test_util.hpp"
#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"
#include "tmls/core/rotation.hpp"
#include "tmls/io/csv.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/sim/odometer.hpp"
#include "tmls/sim/sensors.hpp"

namespace tmls::sim {
namespace {

// Columns of a CSV file by name.
std::vector<std::vector<double>> read_columns(const fs::path& path, const std::vector<std::string>& names) {
  CsvReader csv(path, names);
  std::vector<std::vector<double>> out(names.size());
  while (csv.next()) {
    for (std::size_t k = 0; k < names.size(); ++k) out[k].push_back(csv.number(k));
  }
  return out;
}

// A sensor-only survey (no scan) on the small scenario (60 m through a spiral into an
// arc R 300 m to the right), with an exact odometer: no scale error, no slip, no tick.
ScenarioConfig exact_odometer(std::uint64_t seed = 7) {
  ScenarioConfig c = test::small_scenario(seed);
  c.write_scan = false;
  c.write_calibration_files = false;
  c.reference.enabled = false;
  c.odometer.scale_error = 0.0;
  c.odometer.resolution_m = 0.0;
  c.odometer.latency_s = 0.0;
  c.odometer.slip_while_accelerating = 0.0;
  c.odometer.slip_random_walk_m_per_sqrt_m = 0.0;
  return c;
}

// odometer.csv alone, written by the simulator's writer.
OdometerSeries odometer_of(const ScenarioConfig& c, const std::string& name) {
  const fs::path dir = test::scratch_dir("trolley-" + name);
  const TruthModel truth(c);
  const InjectedErrors e = draw_errors(c);
  write_odometer_csv(dir / "odometer.csv", dir / "odometer_truth.csv", c, truth, e, {0.0, truth.motion().duration_s()});
  OdometerSeries o = read_odometer_csv(dir / "odometer.csv");
  fs::remove_all(dir);
  return o;
}

// The reading at survey time t (linear between samples).
double reading_at(const OdometerSeries& o, double t) {
  const auto it = std::upper_bound(o.time_s.begin(), o.time_s.end(), t);
  const std::size_t i = std::clamp<std::size_t>(static_cast<std::size_t>(it - o.time_s.begin()), 1, o.size() - 1);
  const double w = (t - o.time_s[i - 1]) / (o.time_s[i] - o.time_s[i - 1]);
  return o.distance_m[i - 1] + w * (o.distance_m[i] - o.distance_m[i - 1]);
}

double time_at_s(const TruthModel& truth, double s) {
  double lo = 0.0, hi = truth.motion().duration_s();
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (truth.alignment_s(mid) < s ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

TEST(TrolleyWheel, OverAnArcTheWheelRunsRPlusOrMinusYTimesTheHeadingChange) {
  // SPEC 2: ds_wheel = ds + y dpsi. The arc turns right (dpsi > 0): a wheel on the left
  // rail (y = +0.75) is on the outer rail, R + 0.75; on the right rail, R - 0.75.
  ScenarioConfig c = exact_odometer();
  const TruthModel truth(c);
  const double s1 = 45.0, s2 = 60.0;  // inside the arc R 300 m (it begins at 35 m)
  const double t1 = time_at_s(truth, s1), t2 = time_at_s(truth, s2);
  const double dpsi = wrap_pi(truth.alignment().heading(s2) - truth.alignment().heading(s1));
  ASSERT_NEAR(dpsi, (s2 - s1) / 300.0, 1e-9);
  const double track = reading_at(odometer_of(c, "centre"), t2) - reading_at(odometer_of(c, "centre"), t1);
  EXPECT_NEAR(track, 300.0 * dpsi, 1e-4);
  for (double y : {0.75, -0.75}) {
    c.calibration.odometer_lever_arm_body = Vec3(0.0, y, 0.0);
    const OdometerSeries o = odometer_of(c, y > 0 ? "left" : "right");
    // The 3D track distance differs from R dpsi by the grade (1e-4 relative); the
    // heading vibration adds y times its swing (0.001 deg: 13 um).
    EXPECT_NEAR(reading_at(o, t2) - reading_at(o, t1), track + y * dpsi, 5e-5) << y;
    EXPECT_NEAR((reading_at(o, t2) - reading_at(o, t1)) / dpsi, 300.0 + y, 0.004) << y;
  }
}

TEST(TrolleyWheel, TheWheelModelReproducesAnOutsideGeneratorsOdometer) {
  // sample40-rail: a survey by another writer with the wheel on the left rail and a
  // curve to the left. The model of odometer.cpp run over its exact trajectory gives its
  // odometer within its own slip noise, and ~49 mm less than the track centre.
  const fs::path dir = fs::path(TMLS_TEST_DATA_DIR) / "samples/sample40-rail";
  const SurveyConfig survey = read_survey_config(dir / "survey");
  const Vec3 lever = survey.calibration.odometer_lever_arm_body;
  ASSERT_NEAR(lever.y(), 0.75, 1e-12);
  const Trajectory truth = read_reference_csv(dir / "truth/trajectory.csv");
  const OdometerSeries odo = read_odometer_csv(dir / "survey/odometer.csv");
  std::ifstream params(dir / "truth/params.toml");
  std::string line;
  double scale_error = std::nan("");
  while (std::getline(params, line)) {
    if (line.rfind("odometer_scale_error", 0) == 0) scale_error = std::stod(line.substr(line.find('=') + 1));
  }
  ASSERT_TRUE(std::isfinite(scale_error));
  double track = 0.0, wheel = 0.0, worst = 0.0;
  std::size_t j = 0;
  Mat3 previous = R_nav_from_attitude(truth.attitude[0]);
  for (std::size_t i = 1; i < truth.size(); ++i) {
    const double ds = (truth.position_nav[i] - truth.position_nav[i - 1]).norm();
    const Mat3 R = R_nav_from_attitude(truth.attitude[i]);
    track += ds;
    wheel += ds + wheel_turn_increment(previous, R, lever);
    previous = R;
    while (j < odo.size() && odo.time_s[j] <= truth.time_s[i] + 1e-9) {
      if (std::abs(odo.time_s[j] - truth.time_s[i]) < 1e-6) {
        worst = std::max(worst, std::abs(odo.distance_m[j] - (1.0 + scale_error) * wheel));
      }
      ++j;
    }
  }
  EXPECT_NEAR(track - wheel, 0.04875, 0.0005);  // 0.75 m x 3.724 deg
  EXPECT_LT(worst, 0.005);  // its own slip, lag and ticks (up to 3.9 mm)
  // The track centre's distance is 50 mm off at the end: the sign of y dpsi matters.
  EXPECT_GT(std::abs(odo.distance_m.back() - (1.0 + scale_error) * track), 0.045);
  EXPECT_LT(std::abs(odo.distance_m.back() - (1.0 + scale_error) * wheel), 0.003);
}

TEST(TrolleySlip, SlipEventsAppearInTheOdometerWithTheTruthsSizes) {
  ScenarioConfig c = exact_odometer();
  const OdometerSeries clean = odometer_of(c, "noslip");
  c.odometer.slips_at_start = 1;
  c.odometer.slips_at_stop = 1;
  c.odometer.slips_on_wet_rail = 2;
  c.odometer.slip_events = {{40.0, 0.012, 0.3}};
  const InjectedErrors e = draw_errors(c);
  ASSERT_EQ(e.slips.size(), 5u);
  const TruthModel truth(c);
  int spins = 0, skids = 0;
  for (const SlipEvent& s : e.slips) {
    if (s.kind == "given") {
      EXPECT_EQ(s.size_m, 0.012);
      EXPECT_EQ(s.time_s, 40.0);
    } else {
      EXPECT_GE(std::abs(s.size_m), 0.005) << s.kind;
      EXPECT_LE(std::abs(s.size_m), 0.030) << s.kind;
    }
    if (s.kind == "start") {
      ++spins;
      EXPECT_GT(s.size_m, 0.0);
    }
    if (s.kind == "stop") {
      ++skids;
      EXPECT_LT(s.size_m, 0.0);
    }
    // While moving (the static spans stay still), at the trolley's chainage then.
    EXPECT_GT(truth.motion().speed(s.time_s), 0.05) << s.kind;
    EXPECT_NEAR(s.chainage_m, truth.pose(s.time_s).chainage_m, 1e-9);
  }
  EXPECT_EQ(spins, 1);
  EXPECT_EQ(skids, 1);
  const OdometerSeries slipped = odometer_of(c, "slip");
  ASSERT_EQ(slipped.size(), clean.size());
  // The difference of the two files steps by each event's size over its duration.
  for (const SlipEvent& s : e.slips) {
    const double before = reading_at(slipped, s.time_s - 0.01) - reading_at(clean, s.time_s - 0.01);
    const double after = reading_at(slipped, s.time_s + s.duration_s + 0.01) -
                         reading_at(clean, s.time_s + s.duration_s + 0.01);
    EXPECT_NEAR(after - before, s.size_m, 2.1e-5) << s.kind << " at " << s.time_s;  // 4 x 5 um printing
  }
  double total = 0.0;
  for (const SlipEvent& s : e.slips) total += s.size_m;
  EXPECT_NEAR(slipped.distance_m.back() - clean.distance_m.back(), total, 1.1e-5);
}

TEST(TrolleySlip, TheOdometerScaleWandersWithTheTruthsScaleError) {
  ScenarioConfig c = exact_odometer();
  c.odometer.scale_wander_sigma = 2e-4;
  c.odometer.scale_wander_correlation_s = 5.0;
  c.odometer.scale_wear_per_km = 1e-3;
  const fs::path dir = test::scratch_dir("trolley-scale");
  const TruthModel truth(c);
  write_odometer_csv(dir / "odometer.csv", dir / "truth.csv", c, truth, draw_errors(c), {0.0, truth.motion().duration_s()});
  const OdometerSeries o = read_odometer_csv(dir / "odometer.csv");
  const auto t = read_columns(dir / "truth.csv", {"time_s", "wheel_distance_m", "scale_error"});
  const std::vector<double>&time = t[0], &wheel = t[1], &scale = t[2];
  // reading increments = (1 + scale error) x wheel increments (sampled at 10 Hz here).
  double predicted = 0.0, worst = 0.0, spread = 0.0;
  for (std::size_t i = 1; i < time.size(); ++i) {
    predicted += (1.0 + 0.5 * (scale[i] + scale[i - 1])) * (wheel[i] - wheel[i - 1]);
    worst = std::max(worst, std::abs(reading_at(o, time[i]) - predicted));
    spread = std::max(spread, std::abs(scale[i]));
  }
  EXPECT_LT(worst, 5e-5);  // 10 Hz trapezoid against the 100 Hz sum; the wander itself is ~10 mm
  EXPECT_GT(spread, 1e-4);  // it did wander (2e-4 sigma over 14 correlation times)
  EXPECT_GT(std::abs(o.distance_m.back() - wheel.back()), 1e-6);
  fs::remove_all(dir);
}

TEST(TrolleyClock, TimeOffsetsShiftTheStampsExactly) {
  ScenarioConfig c = exact_odometer();
  c.odometer.slip_random_walk_m_per_sqrt_m = 2e-5;  // noise too: the same draws, shifted
  const OdometerSeries base = odometer_of(c, "offset0");
  c.calibration.odometer_time_offset_s = 0.05;  // 5 samples: odometer time + 0.05 = survey time
  const OdometerSeries shifted = odometer_of(c, "offset5");
  ASSERT_EQ(base.size(), shifted.size());
  for (std::size_t k = 0; k + 5 < base.size(); ++k) {
    ASSERT_EQ(shifted.distance_m[k], base.distance_m[k + 5]) << k;
    ASSERT_EQ(shifted.time_s[k], base.time_s[k]);
  }
  // The declared values in survey.toml: true + residual, or what is given.
  c.calibration.time_offset_residual_s = 0.0;
  EXPECT_EQ(draw_errors(c).nominal_odometer_time_offset_s, 0.05);
  c.calibration.declared_odometer_time_offset_s = 0.0;
  c.calibration.declared_scanner_time_offset_s = 0.1;
  const InjectedErrors e = draw_errors(c);
  EXPECT_EQ(e.nominal_odometer_time_offset_s, 0.0);
  EXPECT_EQ(e.nominal_scanner_time_offset_s, 0.1);
  const fs::path dir = test::scratch_dir("trolley-declared");
  c.write_target_observations = true;
  const SimulationSummary sum = simulate_survey(c, dir);
  const SurveyConfig survey = read_survey_config(sum.survey_dir);
  EXPECT_EQ(survey.calibration.odometer_time_offset_s, 0.0);
  EXPECT_EQ(survey.calibration.scanner_time_offset_s, 0.1);
  // The picks are stamped in scanner time with the true offset (0.25 s), not the declared.
  const auto picks = read_target_observations_csv(sum.survey_dir / "target_observations.csv");
  const std::vector<double> crossing = read_columns(sum.truth_dir / "targets.csv", {"crossing_time_s"})[0];
  ASSERT_EQ(picks.size(), crossing.size());
  for (std::size_t i = 0; i < picks.size(); ++i) {
    EXPECT_NEAR(picks[i].time_s + c.calibration.scanner_time_offset_s, crossing[i], 2e-6);
  }
  fs::remove_all(dir);
}

// imu.csv heading minus the true i-frame heading, per sample.
std::vector<double> heading_errors(const ScenarioConfig& c, const std::string& name, std::vector<double>* times) {
  const fs::path dir = test::scratch_dir("trolley-imu-" + name);
  const TruthModel truth(c);
  write_imu_csv(dir / "imu.csv", c, truth, draw_errors(c), {0.0, truth.motion().duration_s()});
  const ImuSeries imu = read_imu_csv(dir / "imu.csv");
  fs::remove_all(dir);
  const Mat3 R_body_imu = R_parent_from_mounting(c.calibration.imu_mounting);
  std::vector<double> out;
  if (times) times->clear();
  for (std::size_t i = 0; i < imu.size(); ++i) {
    const Attitude a = attitude_from_R_nav(truth.pose(imu.time_s[i]).R_nav_body * R_body_imu);
    out.push_back(wrap_pi(imu.heading_rad(i) - a.heading));
    if (times) times->push_back(imu.time_s[i]);
  }
  return out;
}

TEST(TrolleyImu, AHeadingStepJumpsBetweenTwoSamplesAndTheWanderIsGaussMarkov) {
  ScenarioConfig c = exact_odometer();
  std::vector<double> times;
  const std::vector<double> base = heading_errors(c, "base", &times);
  c.imu.heading_step_rad = deg_to_rad(0.1);
  c.imu.heading_step_time_s = 30.0;
  const std::vector<double> stepped = heading_errors(c, "step", nullptr);
  ASSERT_EQ(base.size(), stepped.size());
  for (std::size_t i = 0; i < base.size(); ++i) {
    const double expected = times[i] >= 30.0 ? deg_to_rad(0.1) : 0.0;
    ASSERT_NEAR(stepped[i] - base[i], expected, deg_to_rad(2e-7)) << times[i];
  }
  EXPECT_EQ(draw_errors(c).heading_step_time_s, 30.0);
  c.imu.heading_step_time_s = -1.0;  // the middle of the motion
  const TruthModel truth(c);
  EXPECT_NEAR(draw_errors(c).heading_step_time_s,
              0.5 * (truth.motion().motion_begin_s() + truth.motion().motion_end_s()), 1e-9);

  c.imu.heading_step_rad = 0.0;
  c.imu.attitude_wander_sigma_rad = deg_to_rad(0.003);
  c.imu.attitude_wander_correlation_s = 0.5;
  const std::vector<double> wandering = heading_errors(c, "wander", nullptr);
  std::vector<double> w;
  for (std::size_t i = 0; i < base.size(); ++i) w.push_back(wandering[i] - base[i]);
  const double mean = std::accumulate(w.begin(), w.end(), 0.0) / w.size();
  double var = 0.0, cov = 0.0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    var += (w[i] - mean) * (w[i] - mean);
    if (i > 0) cov += (w[i] - mean) * (w[i - 1] - mean);
  }
  // 72 s of a 0.5 s process: ~140 correlation times, the spread within 15 %.
  EXPECT_NEAR(std::sqrt(var / w.size()), deg_to_rad(0.003), 0.15 * deg_to_rad(0.003));
  EXPECT_NEAR(cov / var, std::exp(-0.005 / 0.5), 0.005);  // 200 Hz: phi = exp(-dt / tau)
}

// [[imu.heading_step]]: several steps, by time or by chainage, each from its sample on;
// the scenario file reads them and a chainage off the track is an error.
TEST(TrolleyImu, HeadingStepsByTimeAndByChainageAddUp) {
  ScenarioConfig c = exact_odometer();
  std::vector<double> times;
  const std::vector<double> base = heading_errors(c, "steps-base", &times);
  const TruthModel truth(c);
  const double at_chainage = 40.0;
  c.imu.heading_steps = {{35.0, std::nullopt, deg_to_rad(0.1)}, {-1.0, at_chainage, deg_to_rad(-0.03)}};
  const InjectedErrors e = draw_errors(c);
  ASSERT_EQ(e.heading_steps.size(), 2u);
  const HeadingStepEvent& by_chainage = e.heading_steps[0].time_s == 35.0 ? e.heading_steps[1] : e.heading_steps[0];
  EXPECT_NEAR(by_chainage.chainage_m, at_chainage, 1e-6);
  EXPECT_NEAR(truth.chainage_of_s(truth.alignment_s(by_chainage.time_s)), at_chainage, 1e-6);
  EXPECT_LE(e.heading_steps[0].time_s, e.heading_steps[1].time_s);
  const std::vector<double> stepped = heading_errors(c, "steps", nullptr);
  ASSERT_EQ(base.size(), stepped.size());
  for (std::size_t i = 0; i < base.size(); ++i) {
    const double expected = (times[i] >= 35.0 ? deg_to_rad(0.1) : 0.0) +
                            (times[i] >= by_chainage.time_s ? deg_to_rad(-0.03) : 0.0);
    ASSERT_NEAR(stepped[i] - base[i], expected, deg_to_rad(2e-7)) << times[i];
  }
  const fs::path dir = test::scratch_dir("trolley-heading-steps");
  std::ofstream(dir / "steps.toml") << "[[imu.heading_step]]\ntime_s = 100.0\nsize_deg = 0.1\n"
                                    << "[[imu.heading_step]]\nchainage_m = 120.0\nsize_deg = -0.05\n";
  ScenarioConfig f = make_scenario("paper-260m", 1);
  apply_scenario_file(f, dir / "steps.toml");
  ASSERT_EQ(f.imu.heading_steps.size(), 2u);
  EXPECT_EQ(f.imu.heading_steps[0].time_s, 100.0);
  EXPECT_NEAR(f.imu.heading_steps[0].size_rad, deg_to_rad(0.1), 1e-15);
  ASSERT_TRUE(f.imu.heading_steps[1].chainage_m.has_value());
  EXPECT_EQ(*f.imu.heading_steps[1].chainage_m, 120.0);
  f.imu.heading_steps[1].chainage_m = 1.0e4;
  EXPECT_THROW(draw_errors(f), InputError);
  std::ofstream(dir / "typo.toml") << "[[imu.heading_step]]\ntime_s = 100.0\nsize = 0.1\n";
  EXPECT_THROW(apply_scenario_file(f, dir / "typo.toml"), InputError);
  fs::remove_all(dir);
}

TEST(TrolleyCrab, InASteadyCurveTheCrabIsKTimesTheCurvatureAndTheTrackCentreStays) {
  ScenarioConfig c = exact_odometer();
  c.motion.vibration_heading_rad = 0.0;
  ScenarioConfig crabbed = c;
  crabbed.trolley.crab_per_curvature_m = 0.1;
  const TruthModel straight(c), crab(crabbed);
  for (double s : {10.0, 25.0, 45.0, 60.0}) {  // straight, spiral, arc R 300 m
    const double t = time_at_s(crab, s);
    const double curvature = crab.alignment().at(s).curvature;
    const Pose p = crab.pose(t), q = straight.pose(t);
    EXPECT_NEAR(wrap_pi(p.attitude.heading - q.attitude.heading), 0.1 * curvature, 1e-12) << s;
    EXPECT_NEAR(crab.crab_rad(t), 0.1 * curvature, 1e-12);
    EXPECT_TRUE((p.position_nav - q.position_nav).isZero(1e-12));  // the track centre follows the track
    EXPECT_NEAR(p.attitude.pitch, q.attitude.pitch, 1e-12);
  }
  EXPECT_NEAR(crab.crab_rad(time_at_s(crab, 50.0)), 0.1 / 300.0, 1e-12);

  // The wander: Gauss-Markov along the track, held while standing still.
  crabbed.trolley.crab_wander_sigma_rad = deg_to_rad(0.01);
  crabbed.trolley.crab_wander_correlation_m = 2.0;
  const TruthModel wander(crabbed);
  EXPECT_EQ(wander.crab_rad(1.0), wander.crab_rad(5.0));  // standing at the start
  std::vector<double> w;
  for (double s = 6.0; s < 64.0; s += 0.5) {
    const double t = time_at_s(wander, s);
    w.push_back(wander.crab_rad(t) - 0.1 * wander.alignment().at(wander.alignment_s(t)).curvature);
  }
  double rms = 0.0;
  for (double x : w) rms += x * x;
  rms = std::sqrt(rms / w.size());
  EXPECT_GT(rms, deg_to_rad(0.005));  // 29 correlation lengths of a 0.01 deg process
  EXPECT_LT(rms, deg_to_rad(0.016));
  // The INS follows the body: its heading error is the same with and without crab.
  const std::vector<double> e0 = heading_errors(c, "nocrab", nullptr);
  const std::vector<double> e1 = heading_errors(crabbed, "crab", nullptr);
  ASSERT_EQ(e0.size(), e1.size());
  // (up to the gyro scale factor 2e-5 times the crab's heading change: 4e-9 rad)
  for (std::size_t i = 0; i < e0.size(); i += 97) ASSERT_NEAR(e1[i], e0[i], 2e-8);
}

TEST(TrolleyModelSwitch, RealisticPresetSetsTheModelsAndKeysOverrideIt) {
  for (const char* name : {"paper-260m", "metro-2km", "long-10km"}) {
    const ScenarioConfig builtin = make_scenario(name, 1);  // the built-in scenarios run the realistic trolley
    EXPECT_EQ(builtin.trolley.model, TrolleyModel::Realistic) << name;
    EXPECT_NEAR(builtin.calibration.odometer_lever_arm_body.y(), 0.75, 1e-15) << name;
    EXPECT_GT(builtin.trolley.crab_per_curvature_m, 0.0) << name;
    EXPECT_GT(builtin.imu.attitude_wander_sigma_rad, 0.0) << name;
  }
  ScenarioConfig ideal = make_scenario("paper-260m", 1);
  apply_scenario_file(ideal, fs::path(TMLS_SOURCE_DIR) / "scenarios" / "ideal-trolley.toml");
  EXPECT_EQ(ideal.trolley.model, TrolleyModel::Ideal);
  EXPECT_TRUE(ideal.calibration.odometer_lever_arm_body.isZero(0.0));
  EXPECT_EQ(ideal.trolley.crab_per_curvature_m, 0.0);
  EXPECT_EQ(ideal.imu.attitude_wander_sigma_rad, 0.0);
  EXPECT_EQ(ideal.odometer.slips_at_start + ideal.odometer.slips_at_stop + ideal.odometer.slips_on_wet_rail, 0);
  EXPECT_TRUE(draw_errors(ideal).slips.empty());

  const fs::path dir = test::scratch_dir("trolley-toml");
  std::ofstream(dir / "real.toml") << "[trolley]\nmodel = \"realistic\"\n\n[odometer]\nslips_on_wet_rail = 3\n";
  ScenarioConfig c = ideal;
  apply_scenario_file(c, dir / "real.toml");
  EXPECT_EQ(c.trolley.model, TrolleyModel::Realistic);
  EXPECT_NEAR(c.calibration.odometer_lever_arm_body.y(), 0.75, 1e-15);
  EXPECT_GT(c.trolley.crab_per_curvature_m, 0.0);
  EXPECT_GT(c.trolley.crab_wander_sigma_rad, 0.0);
  EXPECT_GT(c.imu.attitude_wander_sigma_rad, 0.0);
  EXPECT_GT(c.odometer.scale_wander_sigma, 0.0);
  EXPECT_EQ(c.odometer.slips_at_start, 1);
  EXPECT_EQ(c.odometer.slips_on_wet_rail, 3);  // the key after the preset wins
  EXPECT_EQ(c.imu.heading_step_rad, 0.0);      // off unless asked for
  EXPECT_EQ(draw_errors(c).slips.size(), 5u);

  std::ofstream(dir / "wheel.toml") << "[trolley]\nodometer_wheel = \"right\"\ncrab_wander_deg = 0.02\n"
                                    << "[calibration]\ndeclared_odometer_lever_arm_m = [0, 0, 0]\n";
  ScenarioConfig w = ideal;
  apply_scenario_file(w, dir / "wheel.toml");
  EXPECT_NEAR(w.calibration.odometer_lever_arm_body.y(), -0.75, 1e-15);
  EXPECT_NEAR(w.trolley.crab_wander_sigma_rad, deg_to_rad(0.02), 1e-15);
  EXPECT_TRUE(draw_errors(w).nominal_odometer_lever_arm_body.isZero(0.0));  // a survey that forgot it

  std::ofstream(dir / "bad.toml") << "[trolley]\nmodel = \"real\"\n";
  try {
    apply_scenario_file(w, dir / "bad.toml");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 2u);
    EXPECT_EQ(e.column(), "trolley.model");
  }
  std::ofstream(dir / "far.toml") << "[calibration]\nodometer_lever_arm_m = [0, 2.5, 0]\n";
  EXPECT_THROW(apply_scenario_file(w, dir / "far.toml"), InputError);
  fs::remove_all(dir);
}

TEST(TrolleyTruth, ParamsListTheSlipsTheWheelAndTheCrab) {
  ScenarioConfig c = exact_odometer();
  set_trolley_model(c, TrolleyModel::Realistic);
  c.imu.heading_step_rad = deg_to_rad(0.1);
  const fs::path dir = test::scratch_dir("trolley-params");
  const SimulationSummary sum = simulate_survey(c, dir);
  std::ifstream in(sum.truth_dir / "params.toml");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string params = ss.str();
  const InjectedErrors e = draw_errors(c);
  EXPECT_NE(params.find("odometer_lever_arm_m = [0.000000000, 0.750000000, 0.000000000]"), std::string::npos);
  EXPECT_NE(params.find("model = \"realistic\""), std::string::npos);
  EXPECT_NE(params.find("heading_step_time_s"), std::string::npos);
  ASSERT_EQ(e.heading_steps.size(), 1u);
  EXPECT_NE(params.find(fmt::format("[[imu.heading_step]]  # the heading error changes by size_deg from time_s on\n"
                                    "time_s = {:.6f}",
                                    e.heading_steps[0].time_s)),
            std::string::npos);
  for (const SlipEvent& s : e.slips) {
    EXPECT_NE(params.find(fmt::format("time_s = {:.6f}", s.time_s)), std::string::npos);
    EXPECT_NE(params.find(fmt::format("size_m = {:.6f}", s.size_m)), std::string::npos);
  }
  const SurveyConfig survey = read_survey_config(sum.survey_dir);
  EXPECT_NEAR(survey.calibration.odometer_lever_arm_body.y(), 0.75, 1e-12);
  EXPECT_NEAR(survey.calibration.odometer_time_offset_s, c.calibration.odometer_time_offset_s, 1e-3);
  EXPECT_TRUE(fs::exists(sum.truth_dir / "odometer.csv"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tmls::sim
