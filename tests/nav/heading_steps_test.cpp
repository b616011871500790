// INS heading steps (docs/estimator.md section 13): the detector on synthetic heading
// series, their removal from the dead reckoning against the error model's heading
// column, and the solver on a synthetic survey with a step.
#include "tmls/nav/heading_steps.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "tmls/core/angles.hpp"
#include "tmls/core/chainage.hpp"
#include "tmls/nav/error_model.hpp"
#include "tmls/nav/evaluation.hpp"
#include "tmls/nav/solver.hpp"
#include "tmls/nav/synthetic.hpp"

namespace tmls::nav {
namespace {

// A heading series as an INS gives it: a trolley at `speed` on a curve of
// `curvature`, white noise, a 23 Hz jitter of 0.002 deg and the given steps
// (time, size) from that time on. The odometer runs at `speed` (100 Hz).
struct Series {
  ImuSeries imu;
  OdometerSeries odometer;
};
// A copy of `imu` with each epoch passed through edit(j, attitude); false drops it.
template <class Edit>
ImuSeries edited(const ImuSeries& imu, Edit edit) {
  ImuSeries out;
  for (std::size_t j = 0; j < imu.size(); ++j) {
    Attitude a = imu.attitude_nav_imu(j);
    if (edit(j, a)) out.push_back(imu.time_s[j], a);
  }
  return out;
}

Series heading_series(double duration_s, double speed, double curvature, double noise_deg,
                      const std::vector<std::pair<double, double>>& steps, std::uint64_t seed = 1) {
  Series s;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  const double h0 = deg_to_rad(359.5);  // across the 0/360 wrap while turning right
  for (int k = 0; k * 0.005 <= duration_s; ++k) {
    const double t = k * 0.005;
    double h = h0 + speed * curvature * t + deg_to_rad(0.002) * std::sin(kTwoPi * 23.0 * t + 0.3) +
               deg_to_rad(noise_deg) * n(rng);
    for (const auto& [ts, size] : steps)
      if (t >= ts) h += size;
    s.imu.push_back(t, Attitude{wrap_two_pi(h), 0.0, 0.0});
  }
  for (int k = 0; k * 0.01 <= duration_s; ++k) {
    s.odometer.time_s.push_back(k * 0.01);
    s.odometer.distance_m.push_back(speed * k * 0.01);
  }
  return s;
}

constexpr double kArw = 5.817764173314432e-06;  // 0.02 deg/sqrt(h)

std::vector<HeadingStep> find(const Series& s, const HeadingStepBounds& b = {}) {
  return find_heading_steps(s.imu, s.odometer, 0.0, 1.0, kArw * kArw, b);
}

TEST(HeadingSteps, StepsInACurveAreFoundAtTheirSampleWithTheirSize) {
  // R 300 m at 1 m/s: 0.0010 deg per sample; steps of +0.1 and -0.05 deg.
  const double up = deg_to_rad(0.1), down = deg_to_rad(-0.05);
  const Series s = heading_series(60.0, 1.0, 1.0 / 300.0, 0.001, {{20.0025, up}, {41.0025, down}});
  const std::vector<HeadingStep> steps = find(s);
  ASSERT_EQ(steps.size(), 2u);
  EXPECT_NEAR(steps[0].time_s, 20.005, 1e-9);  // the first sample at or after the step
  EXPECT_NEAR(steps[1].time_s, 41.005, 1e-9);
  EXPECT_EQ(s.imu.time_s[steps[0].epoch], steps[0].time_s);
  for (const auto& [st, truth] : {std::pair{steps[0], up}, std::pair{steps[1], down}}) {
    EXPECT_NEAR(st.size_rad, truth, 3.0 * st.sigma_rad);
    // measured to a few thousandths of a degree: the jitter and noise averaged over 0.5 s
    EXPECT_LT(st.sigma_rad, deg_to_rad(0.002));
    EXPECT_GT(st.sigma_rad, 0.0);
    EXPECT_GT(st.bound_rad, HeadingStepBounds{}.min_step_rad);
  }
}

TEST(HeadingSteps, NoiseTurnsSpikesAndGapsAreNoSteps) {
  // The same INS without a step over several seeds, on the tightest curve allowed.
  for (std::uint64_t seed = 1; seed <= 4; ++seed)
    EXPECT_TRUE(find(heading_series(120.0, 1.0, 1.0 / 50.0, 0.002, {}, seed)).empty()) << seed;
  // An INS ten times noisier (0.01 deg white per sample, differences of 0.014 deg):
  // the allowance of eq. 13.1 follows its own scatter, so nothing is named; a step of
  // 0.3 deg on it still is.
  for (std::uint64_t seed = 1; seed <= 4; ++seed)
    EXPECT_TRUE(find(heading_series(120.0, 1.0, 1.0 / 300.0, 0.01, {}, seed)).empty()) << seed;
  const std::vector<HeadingStep> noisy = find(heading_series(120.0, 1.0, 1.0 / 300.0, 0.01, {{60.0025, deg_to_rad(0.3)}}));
  ASSERT_EQ(noisy.size(), 1u);
  EXPECT_NEAR(noisy[0].time_s, 60.005, 1e-9);
  EXPECT_NEAR(noisy[0].size_rad, deg_to_rad(0.3), 3.0 * noisy[0].sigma_rad);
  EXPECT_GT(noisy[0].bound_rad, 6.0 * deg_to_rad(0.01));
  // A one-sample spike of 0.1 deg: two opposite jumps, no step.
  Series spike = heading_series(30.0, 1.0, 1.0 / 300.0, 0.001, {});
  spike.imu = edited(spike.imu, [](std::size_t j, Attitude& a) {
    if (j == 3000) a.heading = wrap_two_pi(a.heading + deg_to_rad(0.1));
    return true;
  });
  EXPECT_TRUE(find(spike).empty());
  // A gap of 0.6 s while turning on R 50 m at 2 m/s: 1.4 deg between two samples, but
  // no more than the trolley turns in that time (eq. 13.1).
  Series gap = heading_series(30.0, 2.0, 1.0 / 50.0, 0.001, {});
  gap.imu = edited(gap.imu, [](std::size_t j, Attitude&) { return j < 2000 || j >= 2120; });
  EXPECT_TRUE(find(gap).empty());
  // ... and with a curvature bound of 0 the turn across the gap is beyond it: eq. 13.1
  // lets the candidate through, and eq. 13.2 (a common turn rate either side) still
  // measures no step.
  HeadingStepBounds straight;
  straight.max_curvature_per_m = 0.0;
  EXPECT_TRUE(find(gap, straight).empty());
}

TEST(HeadingSteps, AStepBelowTheMinimumIsNotNamedAndOneOverAFewSamplesIsOne) {
  EXPECT_TRUE(find(heading_series(30.0, 1.0, 0.0, 0.001, {{15.0025, deg_to_rad(0.015)}})).empty());
  // A re-alignment over three samples (0.04 deg each): one step of 0.12 deg at its first.
  const Series s = heading_series(
      30.0, 1.0, 0.0, 0.001, {{15.0025, deg_to_rad(0.04)}, {15.0075, deg_to_rad(0.04)}, {15.0125, deg_to_rad(0.04)}});
  const std::vector<HeadingStep> steps = find(s);
  ASSERT_EQ(steps.size(), 1u);
  EXPECT_NEAR(steps[0].time_s, 15.005, 1e-9);
  EXPECT_NEAR(steps[0].size_rad, deg_to_rad(0.12), 3.0 * steps[0].sigma_rad);
}

TEST(HeadingSteps, BoundsValidate) {
  HeadingStepBounds b;
  EXPECT_TRUE(b.validate(nullptr));
  b.window_s = 0.0;
  const char* err = nullptr;
  EXPECT_FALSE(b.validate(&err));
  EXPECT_NE(err, nullptr);
  SolverOptions o;
  o.heading_steps.min_step_rad = -1.0;
  std::string e;
  EXPECT_FALSE(o.validate(&e));
  EXPECT_NE(e.find("heading step"), std::string::npos);
}

// A synthetic survey whose INS heading steps by `size` from epoch `at` on.
SyntheticSurvey with_step(std::size_t at, double size) {
  SyntheticOptions o;
  o.attitude_noise_rad = deg_to_rad(0.001);
  o.arw_rad_sqrt_s = kArw;
  SyntheticSurvey s = make_synthetic_survey(o);
  s.data.imu = edited(s.data.imu, [&](std::size_t j, Attitude& a) {
    if (j >= at) a.heading = wrap_two_pi(a.heading + size);
    return true;
  });
  return s;
}

// Removing a step from the INS heading (DeadReckoningStream::set_heading_corrections)
// gives the dead reckoning of the INS without it, and the step's effect on the
// position is the error model's heading column from the step on (error_model.hpp),
// to first order: the linearisation the re-opened heading state relies on.
TEST(HeadingSteps, RemovedFromTheDeadReckoningAndLinearisedByTheHeadingColumn) {
  const SyntheticSurvey plain = with_step(0, 0.0);
  const std::size_t at = plain.data.imu.size() / 2;
  const double size = deg_to_rad(0.1);
  const SyntheticSurvey stepped = with_step(at, size);
  DeadReckoningStream a(plain.data.imu, plain.data.odometer, Mat3::Identity(), 1.0);
  DeadReckoningStream b(stepped.data.imu, stepped.data.odometer, Mat3::Identity(), 1.0);
  DeadReckoningStream c(stepped.data.imu, stepped.data.odometer, Mat3::Identity(), 1.0);
  c.set_heading_corrections({{at, size}});
  BlockIntegrator block;
  while (a.next()) {
    ASSERT_TRUE(b.next());
    ASSERT_TRUE(c.next());
    EXPECT_LT((a.current().position_nav - c.current().position_nav).norm(), 1e-9);
    EXPECT_NEAR(wrap_pi(a.current().attitude.heading - c.current().attitude.heading), 0.0, 1e-12);
    if (a.current().index == at)
      block.reset(a.current());
    else if (a.current().index > at)
      block.step(a.previous(), a.current());
  }
  ASSERT_GT(block.sums().distance_abs_m, 50.0);
  // The stepped dead reckoning minus the plain one is J_pos_heading * size from the
  // step on, less the second-order term (a rotation by the step: relative size / 2)
  // and half a 5 mm trapezoid step at the step's sample.
  const Vec3 diff = b.current().position_nav - a.current().position_nav;
  const Vec3 predicted = block.sums().J_pos_heading * size;
  EXPECT_GT(diff.norm(), 0.05);
  EXPECT_LT((diff - predicted).norm(), size * diff.norm());
  EXPECT_GT((diff - predicted).norm(), 0.1 * size * diff.norm());  // the second order is there
}

// The solver on a synthetic survey with a 0.1 deg step between the second and third
// control: the default method names it at its sample, rejects no control and stays
// within 1 mm of the same survey without the step; the paper's method names it too.
TEST(HeadingSteps, SolverNamesAndModelsAStepBetweenControls) {
  const SyntheticSurvey plain = with_step(0, 0.0);
  // The middle of the arc lies between the controls at 100 m and 180 m.
  std::size_t at = 0;
  for (std::size_t j = 0; j < plain.truth.size(); ++j)
    if (plain.truth.chainage_m[j] >= 140.0) {
      at = j;
      break;
    }
  ASSERT_GT(at, 0u);
  const SyntheticSurvey s = with_step(at, deg_to_rad(0.1));
  const SolverResult r0 = solve_trajectory(plain.config, plain.data, plain.observations, SolverOptions{});
  EXPECT_TRUE(r0.statistics.steps.empty());
  const SolverResult r = solve_trajectory(s.config, s.data, s.observations, SolverOptions{});
  ASSERT_EQ(r.statistics.steps.size(), 1u);
  const DetectedStep& st = r.statistics.steps.front();
  EXPECT_EQ(st.kind, DetectedStep::Kind::HeadingStep);
  EXPECT_EQ(st.time_s, s.data.imu.time_s[at]);
  EXPECT_NEAR(st.chainage_m, 140.0, 0.2);  // dead-reckoning chainage: the odometer scale error is 0.45 per mille
  EXPECT_NEAR(st.size, deg_to_rad(0.1), 3.0 * st.sigma);
  EXPECT_TRUE(r.rejected_controls.empty());
  bool named = false;
  for (const std::string& w : r.warnings)
    named = named || (w.find("INS heading step") != std::string::npos &&
                      w.find(format_chainage(st.chainage_m)) != std::string::npos);
  EXPECT_TRUE(named);
  const DeviationStats d0 = summarize(compute_deviations(r0.trajectory, plain.truth));
  const DeviationStats d = summarize(compute_deviations(r.trajectory, s.truth));
  EXPECT_LE(d.lateral.max_abs, d0.lateral.max_abs + 0.001);
  EXPECT_LE(d.lateral.mean_abs, d0.lateral.mean_abs + 0.0005);
  SolverOptions paper;
  paper.method = Method::Paper;
  const SolverResult rp = solve_trajectory(s.config, s.data, s.observations, paper);
  ASSERT_EQ(rp.statistics.steps.size(), 1u);
  EXPECT_EQ(rp.statistics.steps.front().time_s, st.time_s);
  // Without the model the step shows: the paper's lateral error is far larger.
  const DeviationStats dp = summarize(compute_deviations(rp.trajectory, s.truth));
  EXPECT_GT(dp.lateral.max_abs, 5.0 * d.lateral.max_abs);
}

}  // namespace
}  // namespace tmls::nav
