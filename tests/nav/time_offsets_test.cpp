// Sensor time offsets from the data (docs/estimator.md section 14): the fit of the
// odometer's delay on synthetic series with exact truth, and on the simulator's
// surveys through the solver (estimate, sigma, warning).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "tmls/io/survey.hpp"
#include "tmls/nav/solver.hpp"
#include "tmls/nav/time_offsets.hpp"
#include "tmls/sim/simulator.hpp"
#include "simulated_survey.hpp"

namespace tmls::nav {
namespace {

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;

// A trolley that starts at t0, cruises at V and stops at t1, each ramp a cosine in
// speed over `ramp_s` (the simulator's motion).
struct StartStop {
  double t0 = 20.0, t1 = 80.0, V = 1.0, ramp_s = 6.7;
  double ramp_distance(double u) const {  // distance u seconds into a start ramp
    u = std::clamp(u, 0.0, ramp_s);
    return 0.5 * V * (u - ramp_s / kPi * std::sin(kPi * u / ramp_s));
  }
  double distance(double t) const {
    const double full = ramp_distance(ramp_s);
    if (t <= t0) return 0.0;
    if (t <= t0 + ramp_s) return ramp_distance(t - t0);
    if (t <= t1) return full + V * (t - t0 - ramp_s);
    const double cruise = full + V * (t1 - t0 - ramp_s);
    return cruise + (V * std::min(t - t1, ramp_s) - ramp_distance(t - t1));
  }
  double acceleration(double t) const {
    const double A = 0.5 * V * kPi / ramp_s;
    if (t > t0 && t < t0 + ramp_s) return A * std::sin(kPi * (t - t0) / ramp_s);
    if (t > t1 && t < t1 + ramp_s) return -A * std::sin(kPi * (t - t1) / ramp_s);
    return 0.0;
  }
};

struct SyntheticSurvey {
  SpecificForceSeries force;
  std::vector<double> odo_t, odo_d;
  double distance(double t) const {  // linear between the odometer samples
    if (t <= odo_t.front()) return odo_d.front();
    if (t >= odo_t.back()) return odo_d.back();
    const auto i = static_cast<std::size_t>(std::upper_bound(odo_t.begin(), odo_t.end(), t) - odo_t.begin()) - 1;
    return odo_d[i] + (t - odo_t[i]) / (odo_t[i + 1] - odo_t[i]) * (odo_d[i + 1] - odo_d[i]);
  }
};

// The odometer reads the distance at t + offset (100 Hz, 0.3 mm ticks); the
// inclinometer (50 Hz) gives the acceleration through a first-order response of
// time constant T, plus a bias and white noise. slip: a cosine step of the odometer.
SyntheticSurvey make_synthetic(const StartStop& m, double offset_s, double T, double noise_m_s2, std::uint64_t seed,
                               double slip_time_s = -1.0, double slip_m = 0.0) {
  SyntheticSurvey s;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k <= 10000; ++k) {
    const double t = 0.01 * k;
    double d = m.distance(t + offset_s);
    if (slip_m != 0.0) {
      const double u = std::clamp((t - slip_time_s) / 0.2, 0.0, 1.0);
      d += slip_m * 0.5 * (1.0 - std::cos(kPi * u));
    }
    s.odo_t.push_back(t);
    s.odo_d.push_back(3e-4 * std::round(d / 3e-4));
  }
  // The response integrated exactly enough (0.1 ms steps).
  double x = 0.0, t = 0.0;
  for (int k = 0; k <= 5000; ++k) {
    const double t_out = 0.02 * k;
    while (t < t_out - 1e-12) {
      const double dt = std::min(1e-4, t_out - t);
      x += (m.acceleration(t + dt) - x) * (1.0 - std::exp(-dt / T));
      t += dt;
    }
    s.force.time_s.push_back(t_out);
    s.force.force_m_s2.push_back(0.97 * x + 0.003 + noise_m_s2 * n(rng));
  }
  return s;
}

// The inclinometer's 0.01 deg noise as a specific force (m/s^2).
constexpr double kInclinometerNoise = 9.80665 * 1.7453292519943295e-4;

// Over a dozen noise draws and offsets from -30 to +30 ms: every fit observable, every
// error within 4 sigma, the rms of error / sigma below 2.5 (the jackknife's sigma is
// itself noisy from one draw to the next, docs/estimator.md section 14), sigmas of a few
// ms, and the inclinometer's time constant found.
TEST(TimeOffsets, OdometerDelayIsFoundWithinItsSigmaOnSyntheticStartsAndStops) {
  const StartStop m;
  double z2 = 0.0, sigma_sum = 0.0, T_sum = 0.0;
  const int draws = 12;
  for (int seed = 1; seed <= draws; ++seed) {
    const double truth = 0.01 * (seed % 7) - 0.03;
    const SyntheticSurvey s = make_synthetic(m, truth, 0.3, kInclinometerNoise, static_cast<std::uint64_t>(seed));
    const OdometerDelayFit f = fit_odometer_delay(s.force, [&](double t) { return s.distance(t); }, TimeOffsetOptions{});
    std::printf("synthetic offset %+.1f ms: %+.2f +- %.2f ms, T %.1f +- %.1f ms, gain %.3f, %zu windows\n",
                truth * 1e3, f.offset_s * 1e3, f.sigma_s * 1e3, f.time_constant_s * 1e3, f.time_constant_sigma_s * 1e3,
                f.gain, f.windows);
    ASSERT_TRUE(f.observable) << f.reason;
    EXPECT_EQ(f.windows, 2u);
    ASSERT_GT(f.sigma_s, 0.0);
    EXPECT_NEAR(f.offset_s, truth, 4.0 * f.sigma_s) << seed;
    EXPECT_NEAR(f.gain, 0.97, 0.05);
    const double z = (f.offset_s - truth) / f.sigma_s;
    z2 += z * z;
    sigma_sum += f.sigma_s;
    T_sum += f.time_constant_s;
  }
  const double rms_z = std::sqrt(z2 / draws);
  std::printf("rms error/sigma %.2f, mean sigma %.2f ms, mean T %.1f ms\n", rms_z, sigma_sum / draws * 1e3,
              T_sum / draws * 1e3);
  EXPECT_LT(rms_z, 2.5);
  EXPECT_LT(sigma_sum / draws, 0.008);
  EXPECT_NEAR(T_sum / draws, 0.3, 0.01);
}

TEST(TimeOffsets, OdometerDelayFitIsRobustToAWheelSlipInTheStart) {
  const StartStop m;
  const SyntheticSurvey s = make_synthetic(m, 0.04, 0.3, kInclinometerNoise, 8, m.t0 + 2.0, 0.02);
  const OdometerDelayFit f = fit_odometer_delay(s.force, [&](double t) { return s.distance(t); }, TimeOffsetOptions{});
  std::printf("with a 20 mm spin: %+.2f +- %.2f ms\n", f.offset_s * 1e3, f.sigma_s * 1e3);
  ASSERT_TRUE(f.observable) << f.reason;
  EXPECT_NEAR(f.offset_s, 0.04, 3.0 * f.sigma_s);
}

TEST(TimeOffsets, WithoutStartsOrStopsTheOdometerDelayIsNotObservable) {
  StartStop m;
  m.t0 = -100.0;  // cruising throughout
  m.t1 = 1000.0;
  const SyntheticSurvey s = make_synthetic(m, 0.05, 0.3, kInclinometerNoise, 9);
  const OdometerDelayFit f = fit_odometer_delay(s.force, [&](double t) { return s.distance(t); }, TimeOffsetOptions{});
  EXPECT_FALSE(f.observable);
  EXPECT_EQ(f.windows, 0u);
  EXPECT_NE(f.reason.find("no start or stop"), std::string::npos);
}

TEST(TimeOffsets, OptionsValidate) {
  TimeOffsetOptions o;
  std::string err;
  EXPECT_TRUE(o.validate(&err));
  o.max_sigma_s = 0.0;
  EXPECT_FALSE(o.validate(&err));
  EXPECT_NE(err.find("max_sigma_s"), std::string::npos);
}

// A simulated survey (paper-260m, the realistic or the ideal trolley), scratch folder per test.
struct OffsetRun {
  SurveyConfig config;
  SurveyData data;
  double latency_s = 0.0;
  double odometer_error_s = 0.0;  // effective true (stamp offset less latency) - declared odometer offset
};

OffsetRun simulate(std::uint64_t seed, const std::function<void(sim::ScenarioConfig&)>& tweak, bool realistic = true) {
  sim::ScenarioConfig c = sim::make_scenario("paper-260m", seed);
  sim::set_trolley_model(c, realistic ? sim::TrolleyModel::Realistic : sim::TrolleyModel::Ideal);
  tweak(c);
  c.reference.enabled = false;
  testing::SimulatedSurvey s = testing::simulate_for_test(c, "nav_time_offsets", std::to_string(seed));
  OffsetRun r;
  r.config = std::move(s.config);
  r.data = std::move(s.data);
  r.latency_s = c.odometer.latency_s;
  r.odometer_error_s = c.calibration.odometer_time_offset_s - c.odometer.latency_s - r.config.calibration.odometer_time_offset_s;
  return r;
}

bool warns(const SolverResult& r, const std::string& what) {
  for (const std::string& w : r.warnings)
    if (w.find(what) != std::string::npos) return true;
  return false;
}

// The odometer's stamps lag by 50 ms and survey.toml declares 0: the estimate (the
// stamp offset less the reading's latency, what survey.toml should hold) lies within
// 3 sigma of the truth and the warning names the key; declared right, no warning.
TEST(TimeOffsetSlow, OdometerTimeOffsetFromTheStartsAndStopsOfASimulatedSurvey) {
  const double truth_offset = 0.05;
  for (std::uint64_t seed : {1, 2, 3}) {
    const OffsetRun wrong = simulate(seed, [&](sim::ScenarioConfig& c) {
      c.calibration.odometer_time_offset_s = truth_offset;
      c.calibration.declared_odometer_time_offset_s = 0.0;
    });
    const double truth = truth_offset - wrong.latency_s;
    const SolverResult r = solve_trajectory(wrong.config, wrong.data, wrong.data.target_observations, SolverOptions{});
    const EstimatedQuantity& q = r.statistics.odometer_time_offset_s;
    std::printf("seed %llu odometer time offset %.2f +- %.2f ms (truth %.2f ms, declared %.2f ms)\n",
                static_cast<unsigned long long>(seed), q.value * 1e3, q.sigma * 1e3, truth * 1e3, q.declared * 1e3);
    ASSERT_TRUE(q.estimated);
    EXPECT_EQ(q.declared, 0.0);
    EXPECT_NEAR(q.value, truth, 3.0 * q.sigma);
    EXPECT_LT(q.sigma, 0.01);
    EXPECT_TRUE(q.significant());
    EXPECT_TRUE(warns(r, "odometer_time_offset_s"));

    const OffsetRun right = simulate(seed, [&](sim::ScenarioConfig& c) {
      c.calibration.odometer_time_offset_s = truth_offset;
      c.calibration.declared_odometer_time_offset_s = truth;
    });
    const SolverResult r2 = solve_trajectory(right.config, right.data, right.data.target_observations, SolverOptions{});
    const EstimatedQuantity& q2 = r2.statistics.odometer_time_offset_s;
    std::printf("seed %llu declared right: %.2f +- %.2f ms\n", static_cast<unsigned long long>(seed), q2.value * 1e3,
                q2.sigma * 1e3);
    ASSERT_TRUE(q2.estimated);
    EXPECT_FALSE(q2.significant());
    EXPECT_FALSE(warns(r2, "odometer_time_offset_s"));
  }
}

// A survey's estimate finds the windows from the inclinometer's epochs first and forms
// the specific force only within the triangle's reach of them: the same fit, to the
// bit, as the whole series (docs/estimator.md section 14).
TEST(TimeOffsetSlow, OdometerTimeOffsetFromTheWindowsAloneIsTheWholeSeriesFit) {
  const OffsetRun run = simulate(1, [&](sim::ScenarioConfig& c) {
    c.calibration.odometer_time_offset_s = 0.05;
    c.calibration.declared_odometer_time_offset_s = 0.0;
  });
  const TimeOffsetOptions options;
  OdometerDelayFit windowed;
  const EstimatedQuantity q = estimate_odometer_time_offset(run.config, run.data, options, &windowed);
  const SpecificForceSeries force = along_track_specific_force(run.config, run.data);
  const OdometerDelayFit whole = fit_odometer_delay(force, odometer_distance(run.config, run.data), options);
  ASSERT_TRUE(whole.observable) << whole.reason;
  EXPECT_TRUE(q.estimated);
  EXPECT_EQ(windowed.observable, whole.observable);
  EXPECT_EQ(windowed.reason, whole.reason);
  EXPECT_EQ(windowed.offset_s, whole.offset_s);
  EXPECT_EQ(windowed.sigma_s, whole.sigma_s);
  EXPECT_EQ(windowed.time_constant_s, whole.time_constant_s);
  EXPECT_EQ(windowed.time_constant_sigma_s, whole.time_constant_sigma_s);
  EXPECT_EQ(windowed.gain, whole.gain);
  EXPECT_EQ(windowed.residual_rms_m_s2, whole.residual_rms_m_s2);
  EXPECT_EQ(windowed.jackknife_blocks, whole.jackknife_blocks);
  EXPECT_EQ(windowed.windows, whole.windows);
  EXPECT_EQ(windowed.samples, whole.samples);
  // The fit reads a small part of the survey.
  EXPECT_LT(windowed.samples * 4, force.time_s.size());
}

// The scanner's offset declared 40 ms late on a survey whose speed changes by 25 %
// between its eight controls (the check targets made controls too; the ideal trolley,
// whose along-track errors do not follow the speed): found within 3 sigma from the
// controls against speed and named; declared right, estimated without a warning; at the
// usual 3 % the speeds are too alike and it is not estimated. The controls see the
// scanner's offset relative to the odometer's (docs/estimator.md section 14), so the
// truth here is the scanner's less the odometer's error (its 4 ms latency).
TEST(TimeOffsetSlow, ScannerTimeOffsetFromTheControlsAgainstSpeed) {
  auto varied = [](sim::ScenarioConfig& c) {
    c.motion.speed_variation = 0.25;
    for (sim::TargetPlacement& t : c.targets) t.control = true;
  };
  for (std::uint64_t seed : {1, 2, 3}) {
    double true_offset = 0.0;
    const OffsetRun wrong = simulate(
        seed,
        [&](sim::ScenarioConfig& c) {
          varied(c);
          true_offset = c.calibration.scanner_time_offset_s;
          c.calibration.declared_scanner_time_offset_s = true_offset + 0.04;
        },
        false);
    const double truth = true_offset - wrong.odometer_error_s;
    const SolverResult r = solve_trajectory(wrong.config, wrong.data, wrong.data.target_observations, SolverOptions{});
    const EstimatedQuantity& q = r.statistics.scanner_time_offset_s;
    std::printf("seed %llu scanner time offset %.2f +- %.2f ms (truth %.2f ms, declared %.2f ms), %zu rejected\n",
                static_cast<unsigned long long>(seed), q.value * 1e3, q.sigma * 1e3, truth * 1e3, q.declared * 1e3,
                r.rejected_controls.size());
    ASSERT_TRUE(q.estimated);
    EXPECT_NEAR(q.value, truth, 3.0 * q.sigma);
    EXPECT_LT(q.sigma, 0.015);  // 5 ms with all eight controls; the wrong offset gets one or two rejected
    EXPECT_TRUE(q.significant());
    EXPECT_TRUE(warns(r, "scanner_time_offset_s"));

    const OffsetRun right = simulate(
        seed,
        [&](sim::ScenarioConfig& c) {
          varied(c);
          c.calibration.declared_scanner_time_offset_s = c.calibration.scanner_time_offset_s;
        },
        false);
    const SolverResult r2 = solve_trajectory(right.config, right.data, right.data.target_observations, SolverOptions{});
    const EstimatedQuantity& q2 = r2.statistics.scanner_time_offset_s;
    std::printf("seed %llu declared right: %.2f +- %.2f ms\n", static_cast<unsigned long long>(seed), q2.value * 1e3,
                q2.sigma * 1e3);
    ASSERT_TRUE(q2.estimated);
    EXPECT_FALSE(q2.significant());
    EXPECT_FALSE(warns(r2, "scanner_time_offset_s"));
  }
  const OffsetRun usual = simulate(
      1, [](sim::ScenarioConfig& c) { c.calibration.declared_scanner_time_offset_s = c.calibration.scanner_time_offset_s + 0.04; },
      false);
  const SolverResult r = solve_trajectory(usual.config, usual.data, usual.data.target_observations, SolverOptions{});
  const EstimatedQuantity& q = r.statistics.scanner_time_offset_s;
  EXPECT_FALSE(q.estimated);
  EXPECT_EQ(q.value, q.declared);
  EXPECT_FALSE(warns(r, "scanner_time_offset_s"));
}

}  // namespace
}  // namespace tmls::nav
