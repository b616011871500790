// Speed and memory of the trajectory estimator.
//
//   nav_bench --benchmark_filter=Solve2km200Hz          2 km at 200 Hz, target < 0.5 s
//   /usr/bin/time -v nav_bench --benchmark_filter=Solve10km2000Hz/
//                                                       20 M epochs, target < 1 GB peak RSS
//   /usr/bin/time -v nav_bench --benchmark_filter=Solve10km2000HzEveryEpoch
//                                                       the same, the trajectory at every epoch
//                                                       streamed to spill files as tmls process does
//
// The survey is the in-memory synthetic one (tmls/nav/synthetic.hpp): an arc, a
// grade, control pairs every 150 m, the [sensors] error levels; no file reading.
#include <benchmark/benchmark.h>

#include <vector>

#include "tmls/core/angles.hpp"
#include "tmls/io/trajectory_spill.hpp"
#include "tmls/nav/solver.hpp"
#include "tmls/nav/synthetic.hpp"

namespace {

using namespace tmls;
using namespace tmls::nav;

SyntheticOptions long_survey(double length_m, double imu_rate_hz) {
  SyntheticOptions o;
  o.length_m = length_m;
  o.imu_rate_hz = imu_rate_hz;
  o.static_s = 30.0;
  o.arc_start_m = 300.0;
  o.arc_length_m = 400.0;
  o.arc_curvature_per_m = 1.0 / 500.0;
  o.arw_rad_sqrt_s = deg_to_rad(0.02) / 60.0;
  o.attitude_noise_rad = 1.7e-5;
  o.control_pairs = true;
  o.control_at_m.clear();
  for (double s = 5.0; s < length_m; s += 150.0) o.control_at_m.push_back(s);
  o.check_at_m.clear();
  o.keep_truth = false;
  return o;
}

void Solve2km200Hz(benchmark::State& state) {
  const SyntheticSurvey s = make_synthetic_survey(long_survey(2000.0, 200.0));
  for (auto _ : state) {
    SolverResult r = solve_trajectory(s.config, s.data, s.observations, SolverOptions{});
    benchmark::DoNotOptimize(r.trajectory.position_nav.data());
  }
  state.counters["epochs"] = static_cast<double>(s.data.imu.size());
  state.counters["epochs_per_s"] =
      benchmark::Counter(static_cast<double>(s.data.imu.size()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(Solve2km200Hz)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void Solve2km200HzPaper(benchmark::State& state) {
  const SyntheticSurvey s = make_synthetic_survey(long_survey(2000.0, 200.0));
  SolverOptions o;
  o.method = Method::Paper;
  for (auto _ : state) {
    SolverResult r = solve_trajectory(s.config, s.data, s.observations, o);
    benchmark::DoNotOptimize(r.trajectory.position_nav.data());
  }
}
BENCHMARK(Solve2km200HzPaper)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// 10 km at 2000 Hz: 20 M IMU epochs (640 MB of input in ImuSeries alone). The
// trajectory is written at 100 Hz (SolverOptions::output_rate_hz); the filter runs
// on its 0.25 s node grid and streams the epochs twice.
void Solve10km2000Hz(benchmark::State& state) {
  SyntheticOptions opt = long_survey(10000.0, 2000.0);
  opt.speed_m_s = 1.0;
  const SyntheticSurvey s = make_synthetic_survey(opt);
  SolverOptions o;
  o.output_rate_hz = 100.0;
  for (auto _ : state) {
    SolverResult r = solve_trajectory(s.config, s.data, s.observations, o);
    benchmark::DoNotOptimize(r.trajectory.position_nav.data());
  }
  state.counters["epochs"] = static_cast<double>(s.data.imu.size());
}
BENCHMARK(Solve10km2000Hz)->Unit(benchmark::kSecond)->Iterations(1);

// The same survey with the trajectory and the dead reckoning at every IMU epoch, pushed
// to spill files in $TMPDIR (nav::SolverSinks, io/trajectory_spill.hpp) instead of held.
void Solve10km2000HzEveryEpoch(benchmark::State& state) {
  SyntheticOptions opt = long_survey(10000.0, 2000.0);
  opt.speed_m_s = 1.0;
  const SyntheticSurvey s = make_synthetic_survey(opt);
  for (auto _ : state) {
    TrajectorySpill trajectory, dead_reckoning;
    SolverResult r = solve_trajectory(s.config, s.data, s.observations, SolverOptions{}, null_feedback(),
                                      SolverSinks{&trajectory, &dead_reckoning});
    trajectory.finish();
    dead_reckoning.finish();
    benchmark::DoNotOptimize(trajectory.size());
    state.counters["trajectory_epochs"] = static_cast<double>(trajectory.size());
  }
  state.counters["epochs"] = static_cast<double>(s.data.imu.size());
}
BENCHMARK(Solve10km2000HzEveryEpoch)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
