// Accuracy against the simulator's truth: several seeds, both
// methods and the dead reckoning alone. Slow: the AddressSanitizer run skips it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "tmls/io/survey.hpp"
#include "tmls/nav/evaluation.hpp"
#include "tmls/nav/solver.hpp"
#include "tmls/sim/simulator.hpp"

namespace tmls::nav {
namespace {

namespace fs = std::filesystem;

struct SimRun {
  SurveyConfig config;
  SurveyData data;
  Trajectory truth;
};

SimRun simulate(const std::string& scenario, std::uint64_t seed) {
  const fs::path out = fs::path(TMLS_BINARY_DIR) / "nav_accuracy" / (scenario + "-" + std::to_string(seed));
  sim::ScenarioConfig c = sim::make_scenario(scenario, seed);
  c.write_scan = false;
  c.write_target_observations = true;
  c.write_calibration_files = false;
  const sim::SimulationSummary sum = sim::simulate_survey(c, out);
  SimRun r;
  r.config = read_survey_config(sum.survey_dir);
  r.data = read_survey_data(r.config);
  r.truth = read_reference_csv(sum.truth_dir / "trajectory.csv");
  fs::remove_all(out);  // hundreds of MB for metro-2km
  return r;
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

void print(const char* scenario, std::uint64_t seed, const char* method, const DeviationStats& d) {
  std::printf("%-11s seed %2llu %-14s lateral mean %7.2f max %7.2f  vertical mean %7.2f max %7.2f mm\n", scenario,
              static_cast<unsigned long long>(seed), method, d.lateral.mean_abs * 1e3, d.lateral.max_abs * 1e3,
              d.vertical.mean_abs * 1e3, d.vertical.max_abs * 1e3);
}

TEST(AccuracySlow, Paper260mBothMethodsWithin3mmMeanAnd10mmMax) {
  double nees_default = 0.0;
  for (std::uint64_t seed : {1, 2, 3, 4}) {
    const SimRun s = simulate("paper-260m", seed);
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
