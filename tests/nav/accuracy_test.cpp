// Accuracy against the simulator's truth: several seeds, both
// methods and the dead reckoning alone. Slow: the AddressSanitizer run skips it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <string>

#include "tmls/io/survey.hpp"
#include "tmls/nav/evaluation.hpp"
#include "tmls/nav/solver.hpp"
#include "tmls/sim/simulator.hpp"
#include "simulated_survey.hpp"

namespace tmls::nav {
namespace {

namespace fs = std::filesystem;

using SimRun = testing::SimulatedSurvey;

// config_file: a scenario file applied on top of the scenario (e.g. the ideal trolley).
// tweak: changes to the scenario after the file.
SimRun simulate(const std::string& scenario, std::uint64_t seed, const fs::path& config_file = {},
                const std::function<void(sim::ScenarioConfig&)>& tweak = {}) {
  sim::ScenarioConfig c = sim::make_scenario(scenario, seed);
  if (!config_file.empty()) {
    sim::apply_scenario_file(c, config_file);
    c.seed = seed;
  }
  if (tweak) tweak(c);
  return testing::simulate_for_test(c, "nav_accuracy", scenario + "-" + std::to_string(seed));
}

struct Row {
  DeviationStats dr, paper, def;
  double nees_default = 0.0, nees_paper = 0.0;  // mean position NEES per degree of freedom
};

// Mean 3-dof NEES / 3 of the smoothed position at the filter nodes, every ~10 m.
double mean_nees(const SolverResult& r, const Trajectory& truth) {
  double sum = 0.0, last = -1e9;
  int n = 0;
  for (std::size_t k = 0; k < r.state_time_s.size(); ++k) {
    const Pose est = interpolate_pose(r.trajectory, r.state_time_s[k]);
    if (est.chainage_m - last < 10.0) continue;
    last = est.chainage_m;
    const Vec3 e = est.position_nav - interpolate_pose(truth, r.state_time_s[k]).position_nav;
    sum += e.dot(r.position_covariance_nav[k].ldlt().solve(e)) / 3.0;
    ++n;
  }
  return n ? sum / n : 0.0;
}

Row evaluate(const SimRun& s) {
  Row row;
  for (Method m : {Method::Paper, Method::Default}) {
    SolverOptions o;
    o.method = m;
    const SolverResult r = solve_trajectory(s.config, s.data, s.data.target_observations, o);
    (m == Method::Paper ? row.paper : row.def) = summarize(compute_deviations(r.trajectory, s.truth));
    (m == Method::Paper ? row.nees_paper : row.nees_default) = mean_nees(r, s.truth);
    if (m == Method::Default) row.dr = summarize(compute_deviations(r.dead_reckoning, s.truth));
  }
  return row;
}

int heading_steps_named(const SolverResult& r) {
  return static_cast<int>(std::count_if(r.statistics.steps.begin(), r.statistics.steps.end(), [](const DetectedStep& d) {
    return d.kind == DetectedStep::Kind::HeadingStep;
  }));
}

void print(const char* scenario, std::uint64_t seed, const char* method, const DeviationStats& d) {
  std::printf("%-11s seed %2llu %-14s lateral mean %7.2f max %7.2f  vertical mean %7.2f max %7.2f mm\n", scenario,
              static_cast<unsigned long long>(seed), method, d.lateral.mean_abs * 1e3, d.lateral.max_abs * 1e3,
              d.vertical.mean_abs * 1e3, d.vertical.max_abs * 1e3);
}

// The ideal trolley (scenarios/ideal-trolley.toml): a wheel on the track centre, no
// slips, crab or wander. Both methods keep 3 mm mean, and the default's covariance is
// consistent.
TEST(AccuracySlow, IdealTrolleyPaper260mBothMethodsWithin3mmMeanAnd10mmMax) {
  const fs::path ideal = fs::path(TMLS_SOURCE_DIR) / "scenarios" / "ideal-trolley.toml";
  double nees_default = 0.0;
  for (std::uint64_t seed : {1, 2, 3, 4}) {
    const SimRun s = simulate("paper-260m", seed, ideal);
    const Row r = evaluate(s);
    print("paper-260m", seed, "dead-reckoning", r.dr);
    print("paper-260m", seed, "paper", r.paper);
    print("paper-260m", seed, "default", r.def);
    std::printf("paper-260m  seed %2llu NEES/dof default %.2f paper %.2f\n", static_cast<unsigned long long>(seed),
                r.nees_default, r.nees_paper);
    nees_default += r.nees_default / 4.0;
    for (const DeviationStats* d : {&r.paper, &r.def}) {
      EXPECT_LE(d->lateral.mean_abs, 0.003) << seed;
      EXPECT_LE(d->vertical.mean_abs, 0.003) << seed;
      EXPECT_LE(d->lateral.max_abs, 0.010) << seed;
      EXPECT_LE(d->vertical.max_abs, 0.010) << seed;
    }
    EXPECT_GT(std::max(r.dr.lateral.max_abs, r.dr.vertical.max_abs), 0.02) << "the dead reckoning drifts";
  }
  // Consistency of the default method's covariance: the mean NEES per dof over 4
  // runs lies in the 95 % band of chi2(12)/12 (samples within a run are correlated).
  const double nees_band = 1.96 * std::sqrt(2.0 / 12.0);
  std::printf("paper-260m  mean NEES/dof default %.2f (95 %% band %.2f to %.2f)\n", nees_default, 1.0 - nees_band,
              1.0 + nees_band);
  EXPECT_NEAR(nees_default, 1.0, nees_band);
}

// The realistic trolley (scenarios/realistic-trolley.toml): the odometer wheel on the
// left rail, slips, a wandering odometer scale, a 20 ms odometer lag, crab and INS
// attitude wander. Over 5 seeds the default method keeps 2 mm mean lateral and
// vertical, at least a third below the paper's method, rejects no good control, gives
// sigmas with rms(error / sigma) in 0.8-1.25, and finds the crab per curvature
// (0.13 m) within 3 sigma.
TEST(AccuracySlow, RealisticTrolleyPaper260mDefaultBeatsPaperWithHonestSigmas) {
  const fs::path trolley = fs::path(TMLS_SOURCE_DIR) / "scenarios" / "realistic-trolley.toml";
  double lat_def = 0.0, lat_paper = 0.0, vert_def = 0.0, vert_paper = 0.0, zl = 0.0, zv = 0.0;
  const int seeds = 5;
  for (std::uint64_t seed = 1; seed <= static_cast<std::uint64_t>(seeds); ++seed) {
    const SimRun s = simulate("paper-260m", seed, trolley);
    SolverOptions o;
    o.method = Method::Paper;
    const SolverResult paper = solve_trajectory(s.config, s.data, s.data.target_observations, o);
    o.method = Method::Default;
    const SolverResult def = solve_trajectory(s.config, s.data, s.data.target_observations, o);
    const DeviationStats dp = summarize(compute_deviations(paper.trajectory, s.truth));
    const DeviationStats dd = summarize(compute_deviations(def.trajectory, s.truth));
    print("realistic", seed, "paper", dp);
    print("realistic", seed, "default", dd);
    lat_def += dd.lateral.mean_abs / seeds;
    vert_def += dd.vertical.mean_abs / seeds;
    lat_paper += dp.lateral.mean_abs / seeds;
    vert_paper += dp.vertical.mean_abs / seeds;
    const NormalisedErrorRms z =
        normalised_error_rms(def.trajectory, s.truth, def.state_time_s, def.position_covariance_nav);
    zl += z.lateral / seeds;
    zv += z.vertical / seeds;
    EXPECT_LE(dd.lateral.mean_abs, 0.0025) << seed;
    EXPECT_LE(dd.vertical.mean_abs, 0.0025) << seed;
    EXPECT_TRUE(def.rejected_controls.empty()) << seed << ": " << def.rejected_controls.front().id;
    EXPECT_EQ(heading_steps_named(def), 0) << seed << ": no false alarm on the realistic trolley";
    const EstimatedQuantity& crab = def.statistics.crab_per_curvature_m;
    ASSERT_TRUE(crab.estimated) << seed;
    EXPECT_NEAR(crab.value, 0.13, 3.0 * crab.sigma) << seed;
    // The inclinometer's pitch zero (docs/estimator.md 16): the declared one is the
    // true one plus the calibration's residual; the estimate finds the true one.
    sim::ScenarioConfig truth = sim::make_scenario("paper-260m", seed);
    sim::apply_scenario_file(truth, trolley);
    const EstimatedQuantity& zero = def.statistics.inclinometer_zero_pitch_rad;
    ASSERT_TRUE(zero.estimated) << seed;
    EXPECT_NEAR(zero.value, truth.calibration.inclinometer_zero_pitch_rad, 3.0 * zero.sigma) << seed;
    EXPECT_LT(zero.sigma, 0.8 * s.config.sensors.inclinometer_zero_sigma_rad) << seed;
  }
  std::printf("realistic mean of %d seeds: lateral %.2f (paper %.2f) vertical %.2f (paper %.2f) mm, rms z %.2f %.2f\n",
              seeds, lat_def * 1e3, lat_paper * 1e3, vert_def * 1e3, vert_paper * 1e3, zl, zv);
  EXPECT_LE(lat_def, 0.002);
  EXPECT_LE(vert_def, 0.0012);  // the inclinometer in motion holds the pitch wander (0.88 mm measured)
  EXPECT_LE(lat_def, lat_paper * 2.0 / 3.0);
  EXPECT_LE(vert_def, vert_paper * 2.0 / 3.0);
  EXPECT_GE(zl, 0.8);
  EXPECT_LE(zl, 1.25);
  EXPECT_GE(zv, 0.8);
  EXPECT_LE(zv, 1.25);
}

// The ideal trolley with its odometer wheel on the left rail (scenarios/wheel-on-rail.toml):
// the declared lever arm turns wheel distance into track distance, and both axes keep
// 1.5 mm mean over 5 seeds.
TEST(AccuracySlow, WheelOnARailPaper260mWithin1p5mmMean) {
  const fs::path wheel = fs::path(TMLS_SOURCE_DIR) / "scenarios" / "wheel-on-rail.toml";
  double lat = 0.0, vert = 0.0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const SimRun s = simulate("paper-260m", seed, wheel);
    ASSERT_DOUBLE_EQ(s.config.calibration.odometer_lever_arm_body.y(), 0.75);
    const SolverResult r = solve_trajectory(s.config, s.data, s.data.target_observations, SolverOptions{});
    const DeviationStats d = summarize(compute_deviations(r.trajectory, s.truth));
    print("wheel-rail", seed, "default", d);
    lat += d.lateral.mean_abs / 5.0;
    vert += d.vertical.mean_abs / 5.0;
    EXPECT_TRUE(r.rejected_controls.empty()) << seed;
  }
  EXPECT_LE(lat, 0.0015);
  EXPECT_LE(vert, 0.0015);
}

// Each control of paper-260m with a partner on the other wall (a pair, as metro
// surveys place them), so that one control of a pair is checked by the other.
void add_partner_controls(sim::ScenarioConfig& c) {
  std::vector<sim::TargetPlacement> partners;
  for (const sim::TargetPlacement& t : c.targets)
    if (t.control) {
      sim::TargetPlacement p = t;
      p.id = t.id + "b";
      p.chainage_m = t.chainage_m + 0.5;  // half a metre on: its crossing follows
      p.side = t.side == sim::TargetSide::Left ? sim::TargetSide::Right : sim::TargetSide::Left;
      partners.push_back(p);
    }
  c.targets.insert(c.targets.end(), partners.begin(), partners.end());
  // In chainage order: the observations are written in the targets' order and must rise in time.
  std::stable_sort(c.targets.begin(), c.targets.end(),
                   [](const sim::TargetPlacement& a, const sim::TargetPlacement& b) { return a.chainage_m < b.chainage_m; });
}

// A 40 mm spin of the odometer wheel between the second and the third control pair
// of paper-260m, where the odometer's own test does not look ([sensors]
// odometer_slip_min_m = 0: a slip it cannot see, a creep, shows to the controls the
// same way), is named: one wheel slip between those pairs, its size within 3 sigma
// of the truth, and no control rejected; the same survey without it names none. (With
// controls 85 m apart the along-track innovation has a sigma of about 10 mm, mostly
// the odometer scale's wander, so slips from about 33 mm on are named. With single
// controls a slip and a gross error in the control beside it look alike, and the
// control is rejected instead: docs/estimator.md section 10.)
TEST(AccuracySlow, WheelSlipBetweenControlPairsIsNamed) {
  SimRun plain = simulate("paper-260m", 1, {}, add_partner_controls);
  plain.config.sensors.odometer_slip_min_m = 0.0;
  const SolverResult r0 = solve_trajectory(plain.config, plain.data, plain.data.target_observations, SolverOptions{});
  EXPECT_TRUE(r0.statistics.steps.empty());
  EXPECT_TRUE(r0.rejected_controls.empty());
  // The pairs' crossing times, in time order (scanner time = survey time here).
  std::map<std::string, TargetRole> role;
  for (const Target& t : plain.data.targets) role[t.id] = t.role;
  std::vector<double> pair_times;
  for (const TargetObservation& ob : plain.data.target_observations)
    if (role[ob.id] == TargetRole::Control) pair_times.push_back(ob.time_s);
  std::sort(pair_times.begin(), pair_times.end());
  std::vector<double> pairs;
  for (double t : pair_times)
    if (pairs.empty() || t - pairs.back() > 5.0) pairs.push_back(t);
  ASSERT_GE(pairs.size(), 4u);
  SimRun s = simulate("paper-260m", 1, {}, [&](sim::ScenarioConfig& c) {
    add_partner_controls(c);
    c.odometer.slip_events.push_back({0.5 * (pairs[1] + pairs[2]), 0.040, 0.2});
  });
  s.config.sensors.odometer_slip_min_m = 0.0;
  const SolverResult r = solve_trajectory(s.config, s.data, s.data.target_observations, SolverOptions{});
  EXPECT_TRUE(r.rejected_controls.empty());
  ASSERT_EQ(r.statistics.steps.size(), 1u);
  const DetectedStep& step = r.statistics.steps.front();
  EXPECT_EQ(step.kind, DetectedStep::Kind::WheelSlip);
  EXPECT_NEAR(step.size, 0.040, 3.0 * step.sigma);
  EXPECT_NEAR(step.time_s, pairs[2], 5.0);
  EXPECT_LT(step.from_chainage_m, step.chainage_m);
  bool named = false;
  for (const std::string& w : r.warnings)
    named = named || (w.find("wheel slip") != std::string::npos && w.find("at chainage K0+") != std::string::npos);
  EXPECT_TRUE(named) << "a wheel-slip warning naming its chainage as K0+...";
}

// Wheel slips in the odometer itself (docs/estimator.md section 15): on paper-260m
// with the realistic trolley and its slips replaced by known ones (a 10 mm spin in the
// start ramp, a 6 mm skid in cruise, a 20 mm skid in the stop ramp, cosine steps over
// 0.2 s), over 3 seeds each is named once by both methods, within 0.05 s of its middle
// and its size within 3 sigma, and nothing else is named; the default method removes
// them and keeps the along-track error within 3 mm mean, below the same surveys
// without the test. The ideal trolley's surveys name none.
TEST(AccuracySlow, OdometerSlipsAreNamedAndRemoved) {
  const fs::path trolley = fs::path(TMLS_SOURCE_DIR) / "scenarios" / "realistic-trolley.toml";
  const fs::path ideal = fs::path(TMLS_SOURCE_DIR) / "scenarios" / "ideal-trolley.toml";
  struct Given {
    double time_s, size_m;
  };
  const std::vector<Given> given = {{33.5, 0.010}, {150.0, -0.006}, {293.0, -0.020}};
  const int seeds = 3;
  double along = 0.0, along_left_in = 0.0;
  for (std::uint64_t seed = 1; seed <= static_cast<std::uint64_t>(seeds); ++seed) {
    SimRun s = simulate("paper-260m", seed, trolley, [&](sim::ScenarioConfig& c) {
      c.odometer.slips_at_start = c.odometer.slips_at_stop = c.odometer.slips_on_wet_rail = 0;
      for (const Given& g : given) c.odometer.slip_events.push_back({g.time_s, g.size_m, 0.2});
    });
    for (Method m : {Method::Paper, Method::Default}) {
      SolverOptions o;
      o.method = m;
      const SolverResult r = solve_trajectory(s.config, s.data, s.data.target_observations, o);
      std::vector<DetectedStep> slips;
      for (const DetectedStep& d : r.statistics.steps)
        if (d.kind == DetectedStep::Kind::OdometerSlip) slips.push_back(d);
      ASSERT_EQ(slips.size(), given.size()) << seed << " " << to_string(m);
      for (std::size_t i = 0; i < given.size(); ++i) {
        EXPECT_NEAR(slips[i].time_s, given[i].time_s + 0.1, 0.05) << seed << " " << i;
        EXPECT_NEAR(slips[i].size, given[i].size_m, 3.0 * slips[i].sigma) << seed << " " << i;
        EXPECT_LT(slips[i].sigma, 0.0005) << seed << " " << i;
      }
      int named = 0;
      for (const std::string& w : r.warnings) named += w.find("wheel slip: the odometer counts") != std::string::npos;
      EXPECT_EQ(named, static_cast<int>(given.size())) << seed;
      if (m == Method::Default) {
        EXPECT_TRUE(r.rejected_controls.empty()) << seed;
        along += summarize(compute_deviations(r.trajectory, s.truth)).along.mean_abs / seeds;
      }
    }
    s.config.sensors.odometer_slip_min_m = 0.0;
    const SolverResult left_in = solve_trajectory(s.config, s.data, s.data.target_observations, SolverOptions{});
    along_left_in += summarize(compute_deviations(left_in.trajectory, s.truth)).along.mean_abs / seeds;
    const SimRun clean = simulate("paper-260m", seed, ideal);
    const SolverResult r0 = solve_trajectory(clean.config, clean.data, clean.data.target_observations, SolverOptions{});
    EXPECT_TRUE(r0.statistics.steps.empty()) << seed;
  }
  std::printf("odometer slips: along-track mean %.2f mm removed, %.2f mm left in\n", along * 1e3, along_left_in * 1e3);
  EXPECT_LE(along, 0.003);
  EXPECT_LT(along, along_left_in);
}

// A re-alignment of the INS: a heading step of 0.1 deg in one sample, half way between
// the second and the third control of paper-260m (0.1 deg over 40 m is 70 mm lateral).
// Over 3 seeds the step is named at its sample with its size within 3 sigma, no control
// is rejected and the default method's lateral error stays within 0.2 mm (mean; 0.5 mm
// max) of the same survey without the step (measured: 0.77 mm mean with and without
// it); the surveys without it name no heading step. The
// paper's method names it too but does not model it (docs/estimator.md section 13).
TEST(AccuracySlow, HeadingStepBetweenControlsIsNamedAndModelled) {
  const int seeds = 3;
  double lat_plain = 0.0, lat_step = 0.0, lat_paper = 0.0;
  for (std::uint64_t seed = 1; seed <= static_cast<std::uint64_t>(seeds); ++seed) {
    const SimRun plain = simulate("paper-260m", seed);
    const SolverResult r0 = solve_trajectory(plain.config, plain.data, plain.data.target_observations, SolverOptions{});
    EXPECT_EQ(heading_steps_named(r0), 0) << seed;
    std::map<std::string, TargetRole> role;
    for (const Target& t : plain.data.targets) role[t.id] = t.role;
    std::vector<double> controls;
    for (const TargetObservation& ob : plain.data.target_observations)
      if (role[ob.id] == TargetRole::Control) controls.push_back(ob.time_s + plain.config.calibration.scanner_time_offset_s);
    std::sort(controls.begin(), controls.end());
    ASSERT_GE(controls.size(), 4u);
    const double t_step = 0.5 * (controls[1] + controls[2]);
    const SimRun s = simulate("paper-260m", seed, {}, [&](sim::ScenarioConfig& c) {
      c.imu.heading_steps = {{t_step, std::nullopt, deg_to_rad(0.1)}};
    });
    const SolverResult r = solve_trajectory(s.config, s.data, s.data.target_observations, SolverOptions{});
    ASSERT_EQ(heading_steps_named(r), 1) << seed;
    const auto it = std::find_if(r.statistics.steps.begin(), r.statistics.steps.end(),
                                 [](const DetectedStep& d) { return d.kind == DetectedStep::Kind::HeadingStep; });
    EXPECT_GE(it->time_s, t_step) << seed;                // the first sample that carries it ...
    EXPECT_LE(it->time_s, t_step + 3.0 / 200.0) << seed;  // ... within a few samples (200 Hz)
    EXPECT_NEAR(it->size, deg_to_rad(0.1), 3.0 * it->sigma) << seed;
    std::printf("hstep       seed %2llu step at %.3f s named at %.3f s: %.5f +- %.5f deg\n",
                static_cast<unsigned long long>(seed), t_step, it->time_s, rad_to_deg(it->size), rad_to_deg(it->sigma));
    EXPECT_TRUE(r.rejected_controls.empty()) << seed << ": " << r.rejected_controls.front().id;
    SolverOptions paper;
    paper.method = Method::Paper;
    const SolverResult rp = solve_trajectory(s.config, s.data, s.data.target_observations, paper);
    EXPECT_EQ(heading_steps_named(rp), 1) << seed;
    const DeviationStats d0 = summarize(compute_deviations(r0.trajectory, plain.truth));
    const DeviationStats d = summarize(compute_deviations(r.trajectory, s.truth));
    const DeviationStats dp = summarize(compute_deviations(rp.trajectory, s.truth));
    print("hstep", seed, "no step", d0);
    print("hstep", seed, "default", d);
    print("hstep", seed, "paper", dp);
    lat_plain += d0.lateral.mean_abs / seeds;
    lat_step += d.lateral.mean_abs / seeds;
    lat_paper += dp.lateral.mean_abs / seeds;
    EXPECT_LE(d.lateral.max_abs, d0.lateral.max_abs + 0.0005) << seed;
  }
  std::printf("heading step, mean of %d seeds: lateral %.2f mm (without the step %.2f, paper %.2f)\n", seeds,
              lat_step * 1e3, lat_plain * 1e3, lat_paper * 1e3);
  EXPECT_LE(lat_step, lat_plain + 0.0002);
  EXPECT_LE(lat_step, 0.002);
  EXPECT_GT(lat_paper, 3.0 * lat_step);  // the step unmodelled
}

// A 4 cm typo in a control of the realistic trolley's survey is found: in height at
// the first, a middle and the last control, and across the track at a middle one;
// that control and no other is rejected. Across the track at the first or the last
// control the same typo is not found: with the INS and crab wander, the adjustment
// without that control predicts it only to about 17 mm (docs/estimator.md section 10),
// and that control is named as unchecked instead.
TEST(AccuracySlow, RealisticTrolleyTypoInAControlIsRejected) {
  const fs::path trolley = fs::path(TMLS_SOURCE_DIR) / "scenarios" / "realistic-trolley.toml";
  const SimRun s = simulate("paper-260m", 1, trolley);
  std::vector<std::size_t> controls;
  for (std::size_t i = 0; i < s.data.targets.size(); ++i)
    if (s.data.targets[i].role == TargetRole::Control) controls.push_back(i);
  ASSERT_GE(controls.size(), 3u);
  // Across the track: horizontal and perpendicular to the truth's heading nearest the target.
  auto across = [&](std::size_t target) {
    const Vec3 p = s.data.targets[target].position_nav;
    std::size_t nearest = 0;
    for (std::size_t k = 0; k < s.truth.size(); k += 10)
      if ((s.truth.position_nav[k] - p).head<2>().norm() < (s.truth.position_nav[nearest] - p).head<2>().norm())
        nearest = k;
    const double h = s.truth.attitude[nearest].heading;
    return Vec3(-std::cos(h), std::sin(h), 0.0);
  };
  const std::size_t first = controls.front(), middle = controls[controls.size() / 2], last = controls.back();
  const std::vector<std::pair<std::size_t, Vec3>> typos = {{first, Vec3(0.0, 0.0, 0.04)},
                                                           {middle, Vec3(0.0, 0.0, 0.04)},
                                                           {last, Vec3(0.0, 0.0, 0.04)},
                                                           {middle, 0.04 * across(middle)}};
  for (const auto& [pick, typo] : typos) {
    SurveyData data = s.data;
    data.targets[pick].position_nav += typo;
    const SolverResult r = solve_trajectory(s.config, data, data.target_observations, SolverOptions{});
    ASSERT_EQ(r.rejected_controls.size(), 1u) << data.targets[pick].id << " typo " << typo.transpose();
    EXPECT_EQ(r.rejected_controls.front().id, data.targets[pick].id);
  }
  // The same typo across the track at the first or the last control is below their
  // minimal detectable bias: not rejected, but that control is named in the warnings as
  // one the others cannot check, and the section beyond its neighbour as unchecked
  // (docs/estimator.md section 10, "Minimal detectable bias").
  for (const std::size_t pick : {first, last}) {
    SurveyData data = s.data;
    data.targets[pick].position_nav += 0.04 * across(pick);
    const SolverResult r = solve_trajectory(s.config, data, data.target_observations, SolverOptions{});
    const std::string& id = data.targets[pick].id;
    EXPECT_TRUE(r.rejected_controls.empty()) << id;
    const auto named = std::find_if(r.warnings.begin(), r.warnings.end(), [&](const std::string& w) {
      return w.rfind("control " + id + " at chainage", 0) == 0 && w.find("a lateral error below") != std::string::npos &&
             w.find("would go unnoticed") != std::string::npos;
    });
    EXPECT_NE(named, r.warnings.end()) << id;
    const ControlResidual* c = nullptr;
    for (const ControlResidual& x : r.statistics.controls)
      if (x.id == id) c = &x;
    ASSERT_NE(c, nullptr) << id;
    EXPECT_FALSE(c->checked);
    EXPECT_GT(c->mdb_lateral_m, 0.04) << id;
    bool section = false;
    for (const UncheckedSection& u : r.statistics.unchecked)
      section = section || (u.at_start == (pick == first) && std::count(u.controls.begin(), u.controls.end(), id) == 1);
    EXPECT_TRUE(section) << id;
    // The middle controls check each other.
    for (const ControlResidual& x : r.statistics.controls) {
      if (x.id == data.targets[middle].id) {
        EXPECT_TRUE(x.checked) << x.id;
      }
    }
  }
}

TEST(AccuracySlow, Metro2kmBothMethodsWithin5mmMean) {
  for (std::uint64_t seed : {1, 2}) {
    const SimRun s = simulate("metro-2km", seed);
    const Row r = evaluate(s);
    print("metro-2km", seed, "dead-reckoning", r.dr);
    print("metro-2km", seed, "paper", r.paper);
    print("metro-2km", seed, "default", r.def);
    std::printf("metro-2km   seed %2llu NEES/dof default %.2f paper %.2f\n", static_cast<unsigned long long>(seed),
                r.nees_default, r.nees_paper);
    for (const DeviationStats* d : {&r.paper, &r.def}) {
      EXPECT_LE(d->lateral.mean_abs, 0.005) << seed;
      EXPECT_LE(d->vertical.mean_abs, 0.005) << seed;
    }
  }
}

}  // namespace
}  // namespace tmls::nav
