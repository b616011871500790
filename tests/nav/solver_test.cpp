// The estimator end to end on the in-memory synthetic survey (exact truth).
#include "tmls/nav/solver.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <fmt/format.h>

#include "nav_test_util.hpp"
#include "tmls/core/angles.hpp"
#include "tmls/nav/chi_square.hpp"
#include "tmls/nav/evaluation.hpp"
#include "tmls/nav/gross_errors.hpp"
#include "tmls/nav/synthetic.hpp"

namespace tmls::nav {
namespace {

DeviationStats after(const SolverResult& r, const SyntheticSurvey& s) {
  return summarize(compute_deviations(r.trajectory, s.truth));
}
DeviationStats before(const SolverResult& r, const SyntheticSurvey& s) {
  return summarize(compute_deviations(r.dead_reckoning, s.truth));
}

// 50 Hz is plenty for what these tests check, and keeps the sanitizer run short.
SyntheticOptions fast() {
  SyntheticOptions o;
  o.imu_rate_hz = 50.0;
  o.odometer_rate_hz = 50.0;
  return o;
}

SolverOptions with(Method m) {
  SolverOptions o;
  o.method = m;
  return o;
}

TEST(Solver, BothMethodsRemoveTheDeadReckoningDrift) {
  SyntheticOptions o = fast();
  o.arw_rad_sqrt_s = deg_to_rad(0.02) / 60.0;
  o.attitude_noise_rad = 1.7e-5;
  o.target_pick_noise_m = 0.0005;
  const SyntheticSurvey s = make_synthetic_survey(o);
  for (Method m : {Method::Default, Method::Paper}) {
    const SolverResult r = solve_trajectory(s.config, s.data, s.observations, with(m));
    const DeviationStats b = before(r, s), a = after(r, s);
    EXPECT_GT(b.lateral.max_abs, 0.1) << to_string(m);  // decimetres uncorrected
    EXPECT_LT(a.lateral.mean_abs, 0.002) << to_string(m);
    EXPECT_LT(a.vertical.mean_abs, 0.002) << to_string(m);
    EXPECT_LT(a.lateral.max_abs, 0.006) << to_string(m);
    EXPECT_LT(a.vertical.max_abs, 0.006) << to_string(m);
    EXPECT_EQ(r.used_controls.size(), 4u);
    EXPECT_TRUE(r.rejected_controls.empty());
    EXPECT_GE(r.iterations, 1);
    ASSERT_EQ(r.trajectory.size(), s.truth.size());
    ASSERT_TRUE(r.trajectory.has_sigma());
    // Corrected chainage: the odometer scale is estimated.
    EXPECT_NEAR(r.trajectory.chainage_m.back(), s.truth.chainage_m.back(), 0.01) << to_string(m);
  }
}

TEST(Solver, SigmaIsSmallAtTheControlsAndGrowsBetweenThem) {
  const SyntheticSurvey s = make_synthetic_survey(fast());
  const SolverResult r = solve_trajectory(s.config, s.data, s.observations, SolverOptions{});
  auto sigma_at = [&](double chainage) {
    std::size_t best = 0;
    for (std::size_t i = 0; i < s.truth.size(); ++i)
      if (std::abs(s.truth.chainage_m[i] - chainage) < std::abs(s.truth.chainage_m[best] - chainage)) best = i;
    return r.trajectory.sigma_nav[best].norm();
  };
  EXPECT_LT(sigma_at(100.0), sigma_at(140.0));
  EXPECT_GT(sigma_at(140.0), 0.0);
  EXPECT_LT(sigma_at(100.0), 0.005);
}

TEST(Solver, GrossErrorInAControlIsDetectedAndReported) {
  for (const char* bad : {"C1", "C2", "C4"}) {
    SyntheticSurvey s = make_synthetic_survey(fast());
    for (Target& t : s.data.targets)
      if (t.id == bad) t.position_nav.x() += 0.04;  // a 4 cm typo in East
    for (Method m : {Method::Default, Method::Paper}) {
      testing::RecordingFeedback fb;
      const SolverResult r = solve_trajectory(s.config, s.data, s.observations, with(m), fb);
      ASSERT_EQ(r.rejected_controls.size(), 1u) << bad << " " << to_string(m);
      EXPECT_EQ(r.rejected_controls[0].id, bad);
      EXPECT_NE(r.rejected_controls[0].reason.find("leave-one-out"), std::string::npos);
      EXPECT_NE(r.rejected_controls[0].reason.find("innovation"), std::string::npos);
      EXPECT_EQ(r.used_controls.size(), 3u);
      EXPECT_TRUE(fb.warned(bad));
      EXPECT_LT(after(r, s).lateral.mean_abs, 0.003) << bad << " " << to_string(m);
    }
  }
}

// No control left in the adjustment lies beyond its leave-one-out bound.
void expect_used_controls_within_bound(const SolverResult& r, const char* what) {
  for (const ControlResidual& c : r.statistics.controls) {
    if (!c.rejected && c.dof > 0) {
      EXPECT_LE(c.chi_square, chi_square_quantile(c.dof, SolverOptions{}.gross_error_probability)) << what << " " << c.id;
    }
  }
}

TEST(Solver, UsedControlsNeverLieBeyondTheirBound) {
  for (const char* bad : {"", "C1", "C2", "C4"}) {
    SyntheticSurvey s = make_synthetic_survey(fast());
    for (Target& t : s.data.targets)
      if (t.id == bad) t.position_nav.z() += 0.04;
    for (Method m : {Method::Default, Method::Paper}) {
      const SolverResult r = solve_trajectory(s.config, s.data, s.observations, with(m));
      expect_used_controls_within_bound(r, bad);
      for (const ControlResidual& c : r.statistics.controls)
        EXPECT_EQ(c.rejected, c.id == std::string(bad)) << bad << " " << c.id;
    }
  }
}

// Two controls predict each other: when they disagree beyond the bound, nothing tells
// which is wrong, so both are rejected by name; when they agree, both are used.
TEST(Solver, TwoControlsThatDisagreeAreBothRejected) {
  SyntheticOptions o = fast();
  o.control_at_m = {40.0, 160.0};
  for (const double typo : {0.0, 0.10}) {  // 10 cm: beyond the bound over these 120 m
    SyntheticSurvey s = make_synthetic_survey(o);
    ASSERT_GE(s.data.targets.size(), 2u);
    Target* last = nullptr;
    for (Target& t : s.data.targets)
      if (t.role == TargetRole::Control) last = &t;
    ASSERT_NE(last, nullptr);
    last->position_nav.z() += typo;
    const std::string moved = last->id;
    testing::RecordingFeedback fb;
    const SolverResult r = solve_trajectory(s.config, s.data, s.observations, SolverOptions{}, fb);
    expect_used_controls_within_bound(r, moved.c_str());
    if (typo == 0.0) {
      EXPECT_EQ(r.used_controls.size(), 2u);
      EXPECT_TRUE(r.rejected_controls.empty());
    } else {
      EXPECT_TRUE(r.used_controls.empty());
      ASSERT_EQ(r.rejected_controls.size(), 2u);
      for (const RejectedControl& c : r.rejected_controls) {
        EXPECT_NE(c.reason.find("disagrees with control"), std::string::npos) << c.reason;
        EXPECT_NE(c.reason.find("neither can be singled out"), std::string::npos) << c.reason;
        EXPECT_TRUE(fb.warned(c.id));
      }
    }
  }
}

TEST(Solver, CheckTargetsNeverEnterTheEstimation) {
  SyntheticSurvey s = make_synthetic_survey(fast());
  const SolverResult r0 = solve_trajectory(s.config, s.data, s.observations, SolverOptions{});
  for (Target& t : s.data.targets)
    if (t.role == TargetRole::Check) t.position_nav += Vec3(5.0, -3.0, 1.0);
  const SolverResult r1 = solve_trajectory(s.config, s.data, s.observations, SolverOptions{});
  for (const auto& id : r1.used_controls) EXPECT_EQ(id[0], 'C');
  EXPECT_TRUE(r1.rejected_controls.empty());
  for (std::size_t i = 0; i < r0.trajectory.size(); i += 97)
    EXPECT_EQ(r0.trajectory.position_nav[i], r1.trajectory.position_nav[i]);
}

TEST(Solver, FewerThanTwoControlsGiveTheDeadReckoningWithAWarning) {
  SyntheticOptions o = fast();
  o.control_at_m = {100.0};
  const SyntheticSurvey s = make_synthetic_survey(o);
  testing::RecordingFeedback fb;
  SolverOptions opt;
  opt.smoothing = SolverOptions::Smoothing::None;
  const SolverResult r = solve_trajectory(s.config, s.data, s.observations, opt, fb);
  EXPECT_TRUE(fb.warned("at least 2"));
  EXPECT_FALSE(r.trajectory.has_sigma());
  for (std::size_t i = 0; i < r.trajectory.size(); i += 101)
    EXPECT_LT((r.trajectory.position_nav[i] - r.dead_reckoning.position_nav[i]).norm(), 1e-12);
  // Anchored through the one control: small error there.
  const auto dev = compute_deviations(r.trajectory, s.truth);
  for (const auto& d : dev)
    if (std::abs(d.chainage_m - 100.0) < 0.01) {
      EXPECT_LT(std::hypot(d.lateral_m, d.vertical_m), 0.003);
    }
}

TEST(Solver, UnknownTargetIdsAreRejectedByName) {
  SyntheticSurvey s = make_synthetic_survey(fast());
  TargetObservation ob = s.observations.front();
  ob.id = "NOPE";
  s.observations.push_back(ob);
  const SolverResult r = solve_trajectory(s.config, s.data, s.observations, SolverOptions{});
  ASSERT_EQ(r.rejected_controls.size(), 1u);
  EXPECT_EQ(r.rejected_controls[0].id, "NOPE");
}

TEST(Solver, ReversingAndHeadingWrapWithScannerTimeOffset) {
  SyntheticOptions o = fast();
  o.heading0_deg = 358.5;
  o.arc_curvature_per_m = 1.0 / 250.0;
  o.reverse_segment = true;
  SyntheticSurvey s = make_synthetic_survey(o);
  s.config.calibration.scanner_time_offset_s = 0.25;
  for (TargetObservation& ob : s.observations) ob.time_s -= 0.25;
  for (Method m : {Method::Default, Method::Paper}) {
    const SolverResult r = solve_trajectory(s.config, s.data, s.observations, with(m));
    EXPECT_LT(after(r, s).lateral.max_abs, 0.003) << to_string(m);
    EXPECT_LT(after(r, s).vertical.max_abs, 0.003) << to_string(m);
  }
}

TEST(Solver, OutputRateDecimatesTheTrajectory) {
  const SyntheticSurvey s = make_synthetic_survey(fast());
  SolverOptions opt;
  opt.output_rate_hz = 12.5;  // a quarter of the IMU rate
  const SolverResult r = solve_trajectory(s.config, s.data, s.observations, opt);
  EXPECT_EQ(r.trajectory.size(), (s.truth.size() - 1) / 4 + 1 + ((s.truth.size() - 1) % 4 ? 1 : 0));
  EXPECT_EQ(r.trajectory.size(), r.dead_reckoning.size());
  EXPECT_EQ(r.trajectory.time_s.back(), s.truth.time_s.back());
  EXPECT_LT(after(r, s).lateral.mean_abs, 0.002);
}

// The epochs streamed to sinks (nav::SolverSinks) are those collected without them,
// the dead reckoning without the anchor, at every epoch and decimated, corrected or not.
TEST(Solver, SinksTakeTheEpochsTheResultWouldHold) {
  const SyntheticSurvey s = make_synthetic_survey(fast());
  for (double rate : {0.0, 12.5})
    for (std::size_t controls : {s.observations.size(), std::size_t{1}}) {
      SCOPED_TRACE(::testing::Message() << "rate " << rate << " controls " << controls);
      SolverOptions opt;
      opt.output_rate_hz = rate;
      const std::vector<TargetObservation> obs(s.observations.begin(), s.observations.begin() + controls);
      const SolverResult whole = solve_trajectory(s.config, s.data, obs, opt);
      Trajectory trajectory, dead_reckoning;
      TrajectoryCollector to_trajectory(trajectory), to_dead_reckoning(dead_reckoning);
      const SolverResult streamed =
          solve_trajectory(s.config, s.data, obs, opt, null_feedback(), SolverSinks{&to_trajectory, &to_dead_reckoning});
      EXPECT_TRUE(streamed.trajectory.empty());
      EXPECT_TRUE(streamed.dead_reckoning.empty());
      ASSERT_GT(trajectory.size(), 100u);
      EXPECT_EQ(trajectory.has_sigma(), controls > 1);
      EXPECT_EQ(trajectory.time_s, whole.trajectory.time_s);
      EXPECT_EQ(trajectory.chainage_m, whole.trajectory.chainage_m);
      EXPECT_EQ(trajectory.position_nav, whole.trajectory.position_nav);
      EXPECT_EQ(trajectory.sigma_nav, whole.trajectory.sigma_nav);
      ASSERT_EQ(trajectory.attitude.size(), whole.trajectory.attitude.size());
      for (std::size_t k = 0; k < trajectory.size(); ++k) {
        ASSERT_EQ(trajectory.attitude[k].heading, whole.trajectory.attitude[k].heading) << k;
        ASSERT_EQ(trajectory.attitude[k].roll, whole.trajectory.attitude[k].roll) << k;
      }
      EXPECT_EQ(dead_reckoning.time_s, whole.dead_reckoning.time_s);
      ASSERT_EQ(dead_reckoning.size(), whole.dead_reckoning.size());
      for (std::size_t k = 0; k < dead_reckoning.size(); ++k) {
        Vec3 p = dead_reckoning.position_nav[k];
        p += streamed.anchor_nav;
        ASSERT_EQ(p, whole.dead_reckoning.position_nav[k]) << k;
      }
      EXPECT_EQ(streamed.roll.imu_roll_rad, whole.roll.imu_roll_rad);
      // The roll taken as the first pass goes by is interpolate_pose's on the whole dead reckoning.
      ASSERT_GT(whole.roll.time_s.size(), 10u);
      for (std::size_t k = 0; k < whole.roll.time_s.size(); ++k)
        ASSERT_EQ(whole.roll.imu_roll_rad[k], interpolate_pose(whole.dead_reckoning, whole.roll.time_s[k]).attitude.roll) << k;
      EXPECT_EQ(streamed.attitude_smoothing.time_s, whole.attitude_smoothing.time_s);
    }
}

TEST(Solver, PositionFixesActLikeControls) {
  SyntheticOptions o = fast();
  o.control_at_m = {};
  SyntheticSurvey s = make_synthetic_survey(o);
  for (double t : {120.0, 180.0, 240.0, 300.0}) {
    const Pose p = interpolate_pose(s.truth, t);
    PositionFix f;
    f.time_s = t;
    f.position_nav = p.position_nav + p.R_nav_body * s.config.calibration.prism_lever_arm_body;
    f.sigma_h_m = f.sigma_v_m = 0.002;
    s.data.position_fixes.push_back(f);
  }
  const SolverResult r = solve_trajectory(s.config, s.data, s.observations, SolverOptions{});
  EXPECT_TRUE(r.used_controls.empty());  // fixes are not control targets
  EXPECT_TRUE(r.trajectory.has_sigma());
  EXPECT_LT(after(r, s).lateral.mean_abs, 0.003);
}

TEST(Solver, ErrorStatesEstimateTheInjectedErrors) {
  SyntheticOptions o = fast();
  const SyntheticSurvey s = make_synthetic_survey(o);
  const SolverResult r = solve_trajectory(s.config, s.data, s.observations, SolverOptions{});
  auto state = [&](const std::string& name) {
    for (const auto& st : r.states)
      if (st.name == name) return st.value.front();
    ADD_FAILURE() << name;
    return 0.0;
  };
  EXPECT_NEAR(state("heading_error_deg"), rad_to_deg(o.heading_error_rad), 0.003);
  EXPECT_NEAR(state("pitch_error_deg"), rad_to_deg(o.pitch_error_rad), 0.002);
  EXPECT_NEAR(state("odometer_scale"), o.odometer_scale, 1e-4);
  EXPECT_EQ(r.state_time_s.size(), r.states.front().value.size());
  EXPECT_EQ(r.position_covariance_nav.size(), r.state_time_s.size());
}

// NEES of the smoothed position over seeds with errors drawn from the [sensors]
// priors: the mean over N runs times N is chi-square with 3N degrees of freedom.
TEST(Solver, PositionCovarianceIsConsistent) {
  const int runs = 24;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  double nees_sum = 0.0;
  int samples = 0;
  for (int k = 0; k < runs; ++k) {
    SyntheticOptions o = fast();
    o.seed = static_cast<std::uint64_t>(100 + k);
    o.imu_rate_hz = 50.0;
    o.heading_error_rad = deg_to_rad(0.06) * g(rng);
    o.pitch_error_rad = deg_to_rad(0.02) * g(rng);
    o.gyro_z_bias_rad_s = deg_to_rad(0.01) / 3600.0 * g(rng);
    o.gyro_y_bias_rad_s = deg_to_rad(0.01) / 3600.0 * g(rng);
    o.odometer_scale = 4.5e-4 * g(rng);
    o.arw_rad_sqrt_s = deg_to_rad(0.02) / 60.0;
    o.control_noise_m = 0.002;
    o.target_pick_noise_m = 0.001;
    const SyntheticSurvey s = make_synthetic_survey(o);
    SolverOptions opt;
    opt.smoothing = SolverOptions::Smoothing::None;
    const SolverResult r = solve_trajectory(s.config, s.data, s.observations, opt);
    // At the filter nodes every ~20 m of motion.
    double last = -1e9;
    for (std::size_t n = 0; n < r.state_time_s.size(); ++n) {
      const double t = r.state_time_s[n];
      const Pose est = interpolate_pose(r.trajectory, t);
      const Pose tru = interpolate_pose(s.truth, t);
      if (tru.chainage_m < 5.0 || tru.chainage_m > 255.0 || tru.chainage_m - last < 20.0) continue;
      last = tru.chainage_m;
      const Vec3 e = est.position_nav - tru.position_nav;
      nees_sum += e.dot(r.position_covariance_nav[n].ldlt().solve(e)) / 3.0;
      ++samples;
    }
  }
  const double mean = nees_sum / samples;
  // 95 % band of chi2(3N)/(3N) for N = runs (samples within a run are correlated, so
  // the band uses the number of runs).
  const double dof = 3.0 * runs;
  const double lo = 1.0 - 1.96 * std::sqrt(2.0 / dof), hi = 1.0 + 1.96 * std::sqrt(2.0 / dof);
  EXPECT_GT(mean, lo);
  EXPECT_LT(mean, hi);
  RecordProperty("mean_nees_per_dof", std::to_string(mean));
}

// A wheel on the left rail declared as on the track centre: where the track turns by
// 20 degrees or more the controls expose the lever arm; the estimate is within 3 sigma
// of the truth, far from the declared value, and named in the warnings.
TEST(Solver, WrongOdometerLeverArmIsEstimatedWhereTheTrackTurns) {
  SyntheticOptions o = fast();
  o.arc_curvature_per_m = 1.0 / 200.0;   // 100 m of arc: 29 degrees
  o.odometer_lever_arm_y_m = 0.75;
  o.declared_lever_arm_y_m = 0.0;
  o.target_pick_noise_m = 0.0005;
  o.control_at_m = {20.0, 70.0, 110.0, 150.0, 200.0, 240.0};
  const SyntheticSurvey s = make_synthetic_survey(o);
  testing::RecordingFeedback fb;
  const SolverResult r = solve_trajectory(s.config, s.data, s.observations, SolverOptions{}, fb);
  const EstimatedQuantity& y = r.statistics.odometer_lever_arm_y_m;
  ASSERT_TRUE(y.estimated);
  EXPECT_EQ(y.declared, 0.0);
  EXPECT_GT(y.sigma, 0.0);
  EXPECT_LT(y.sigma, 0.05);
  EXPECT_NEAR(y.value, 0.75, 3.0 * y.sigma);
  EXPECT_TRUE(y.significant());
  EXPECT_TRUE(fb.warned("odometer lever arm"));
  EXPECT_TRUE(r.rejected_controls.empty());
  EXPECT_LT(after(r, s).along.mean_abs, 0.005);
  // On a straight survey it is not observable and not estimated.
  o.arc_curvature_per_m = 0.0;
  const SyntheticSurvey straight = make_synthetic_survey(o);
  EXPECT_FALSE(solve_trajectory(straight.config, straight.data, straight.observations, SolverOptions{})
                   .statistics.odometer_lever_arm_y_m.estimated);
}

// The variance factor of a survey whose noise matches its declared sigmas lies in its
// chi-square bounds; every control has a normalised residual; the verdict is good.
TEST(Solver, AdjustmentStatisticsOfAConsistentSurvey) {
  SyntheticOptions o = fast();
  o.target_pick_noise_m = 0.001;
  o.control_at_m = {20.0, 70.0, 110.0, 150.0, 200.0, 240.0};
  const SyntheticSurvey s = make_synthetic_survey(o);
  const SolverResult r = solve_trajectory(s.config, s.data, s.observations, SolverOptions{});
  const AdjustmentStatistics& st = r.statistics;
  ASSERT_TRUE(st.available);
  EXPECT_GT(st.degrees_of_freedom, 10);
  EXPECT_LT(st.chi_square_lower, st.degrees_of_freedom);
  EXPECT_GT(st.chi_square_upper, st.degrees_of_freedom);
  EXPECT_GT(st.variance_factor, 0.0);
  EXPECT_LT(st.variance_factor, st.chi_square_upper / st.degrees_of_freedom);
  ASSERT_EQ(st.controls.size(), 6u);
  for (const ControlResidual& c : st.controls) {
    EXPECT_FALSE(c.rejected);
    EXPECT_LT(c.normalised, 4.0) << c.id;
    EXPECT_GT(c.dof, 0);
  }
  EXPECT_TRUE(st.good());
}

// Two bad controls are not two gross errors: the verdict is NOT GOOD, with a cause.
TEST(Solver, SeveralRejectedControlsMakeTheVerdictNotGood) {
  SyntheticOptions o = fast();
  o.arc_curvature_per_m = 1.0 / 200.0;
  o.odometer_lever_arm_y_m = 0.75;
  o.declared_lever_arm_y_m = 0.0;
  o.control_at_m = {20.0, 70.0, 110.0, 150.0, 200.0, 240.0};
  const SyntheticSurvey s = make_synthetic_survey(o);
  SolverOptions paper = with(Method::Paper);   // no lever-arm state: the model is wrong
  const SolverResult r = solve_trajectory(s.config, s.data, s.observations, paper);
  if (r.rejected_controls.size() > 1) {
    EXPECT_FALSE(r.statistics.good());
    ASSERT_FALSE(r.statistics.findings.empty());
    // The model's finding is bad (an unchecked section, named after it, is not).
    const auto bad = std::find_if(r.statistics.findings.begin(), r.statistics.findings.end(),
                                  [](const Finding& f) { return f.bad; });
    ASSERT_NE(bad, r.statistics.findings.end());
    EXPECT_NE(bad->cause, FindingCause::UncheckedControls);
  }
  // Either way the variance factor shows the wrong model.
  EXPECT_FALSE(r.statistics.good());
}

}  // namespace
}  // namespace tmls::nav

namespace tmls::nav {
namespace {

const ControlResidual* control(const AdjustmentStatistics& st, const std::string& id) {
  for (const ControlResidual& c : st.controls)
    if (c.id == id) return &c;
  return nullptr;
}

// A control far beyond the others is extrapolated: the others predict it only loosely
// across the track, and a typo below its minimal detectable bias would go unnoticed. It
// is named as unchecked with the section beyond the last checked control, while the
// close middle controls check each other. The MDB is what it says: a typo of exactly
// the MDB along an axis raises the control's leave-one-out statistic by lambda0.
TEST(Solver, EndControlsTheOthersCannotCheckAreNamed) {
  SyntheticOptions o = fast();
  o.control_at_m = {20.0, 60.0, 100.0, 250.0};
  const SyntheticSurvey s = make_synthetic_survey(o);
  testing::RecordingFeedback fb;
  const SolverOptions options;
  const SolverResult r = solve_trajectory(s.config, s.data, s.observations, options, fb);
  const AdjustmentStatistics& st = r.statistics;
  ASSERT_EQ(st.controls.size(), 4u);
  const ControlResidual* c2 = control(st, "C2");
  const ControlResidual* c4 = control(st, "C4");
  ASSERT_TRUE(c2 && c4);
  // 150 m beyond C3: the lateral MDB is several times the middle controls'.
  EXPECT_FALSE(c4->checked);
  EXPECT_GT(c4->mdb_lateral_m, 2.0 * options.mdb_limit_m);
  EXPECT_TRUE(c2->checked);
  EXPECT_LT(std::max({c2->mdb_lateral_m, c2->mdb_vertical_m, c2->mdb_along_m}), options.mdb_limit_m);
  EXPECT_GT(c2->mdb_lateral_m, 0.0);
  EXPECT_TRUE(fb.warned("control C4 at chainage"));
  EXPECT_TRUE(fb.warned(fmt::format("control C4 at chainage 249.9 m: a lateral error below {:.0f} mm", c4->mdb_lateral_m * 1e3)));
  EXPECT_TRUE(fb.warned("would go unnoticed (the other controls cannot check it to 30 mm): survey a control or check target "
                        "beyond it"));
  EXPECT_FALSE(fb.warned("control C2 at chainage"));
  ASSERT_FALSE(st.unchecked.empty());
  const UncheckedSection& end = st.unchecked.back();
  EXPECT_FALSE(end.at_start);
  EXPECT_EQ(end.checked_control, "C3");
  EXPECT_EQ(end.controls, std::vector<std::string>{"C4"});
  bool named = false;
  for (const Finding& f : st.findings)
    if (f.cause == FindingCause::UncheckedControls && f.words.find("after control C3") != std::string::npos) named = !f.bad;
  EXPECT_TRUE(named);
  EXPECT_TRUE(st.good());

  // A lateral typo of exactly C2's MDB: the leave-one-out residual moves by it, so the
  // statistic gains lambda0 = b^2 u' W u, up to the cross term 2 b' W nu0, which
  // Cauchy-Schwarz bounds by 2 sqrt(lambda0 chi2_0).
  SyntheticSurvey typo = s;
  const double lambda0 = detection_noncentrality(c2->dof, options);
  Vec3 left = Vec3::Zero();
  {
    std::size_t nearest = 0;
    Vec3 p = Vec3::Zero();
    for (const Target& t : s.data.targets)
      if (t.id == "C2") p = t.position_nav;
    for (std::size_t k = 0; k < s.truth.size(); ++k)
      if ((s.truth.position_nav[k] - p).head<2>().norm() < (s.truth.position_nav[nearest] - p).head<2>().norm()) nearest = k;
    const double heading = s.truth.attitude[nearest].heading;
    left = Vec3(-std::cos(heading), std::sin(heading), 0.0);
  }
  for (Target& t : typo.data.targets)
    if (t.id == "C2") t.position_nav += c2->mdb_lateral_m * left;
  const SolverResult rt = solve_trajectory(typo.config, typo.data, typo.observations, options);
  const ControlResidual* t2 = control(rt.statistics, "C2");
  ASSERT_NE(t2, nullptr);
  EXPECT_NEAR(t2->chi_square - c2->chi_square, lambda0, 2.0 * std::sqrt(lambda0 * c2->chi_square) + 0.05 * lambda0)
      << "lambda0 " << lambda0 << " chi2 without the typo " << c2->chi_square;
}

}  // namespace
}  // namespace tmls::nav
