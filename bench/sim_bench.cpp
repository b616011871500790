// Simulator throughput: scan points per second, one thread and the
// whole parallel scan writer (TBB, all cores) into a LAS file.
//   build-sim/bin/sim_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "tmls/sim/odometer.hpp"
#include "tmls/sim/scanner.hpp"
#include "tmls/sim/sensors.hpp"
#include "tmls/sim/simulator.hpp"

namespace {

using namespace tmls;
using namespace tmls::sim;

struct Setup {
  ScenarioConfig config = make_scenario("paper-260m", 1);
  TruthModel truth{config};
  Tunnel tunnel{config.tunnel, truth.alignment()};
  std::vector<MeasuredTarget> targets = place_and_measure_targets(config, truth, tunnel);
};

Setup& setup() {
  static Setup s;  // 55 profiles/s x 10000 beam positions, as the scenario
  return s;
}

// One thread: 8 profiles (a chunk) per iteration, in cruise.
void run_scan_chunks(benchmark::State& state, const ScanSimulator& scanner) {
  std::vector<LasPoint> points;
  std::uint64_t total = 0, first = 0;
  for (auto _ : state) {
    points.clear();
    scanner.simulate(first, 8, points);
    first = (first + 8) % (scanner.profile_count() - 8);
    total += points.size();
    benchmark::DoNotOptimize(points.data());
  }
  state.counters["points_per_s"] = benchmark::Counter(static_cast<double>(total), benchmark::Counter::kIsRate);
}

void BM_ScanChunkOneThread(benchmark::State& state) {
  Setup& s = setup();
  const ScanSimulator scanner(s.config, s.truth, s.tunnel, s.targets, {60.0, 260.0});
  run_scan_chunks(state, scanner);
}
BENCHMARK(BM_ScanChunkOneThread)->Unit(benchmark::kMillisecond);

// The whole scan writer: parallel simulation, LAS written in order. 20 s of scan.
void BM_ScanToLas(benchmark::State& state) {
  Setup& s = setup();
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("tmls-sim-bench-" + std::to_string(::getpid()) + ".las");
  std::uint64_t total = 0;
  for (auto _ : state) {
    total += write_scan_las(s.config, s.truth, s.tunnel, s.targets, {100.0, 120.0}, path, null_feedback());
  }
  std::filesystem::remove(path);
  state.counters["points_per_s"] = benchmark::Counter(static_cast<double>(total), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ScanToLas)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// The INS and odometer files of the whole paper-260m survey (327 s), ideal trolley
// (arg 0) and realistic (arg 1: wheel on a rail, slips, scale wander, crab, wander).
void BM_SensorFiles(benchmark::State& state) {
  ScenarioConfig c = make_scenario("paper-260m", 1);
  set_trolley_model(c, state.range(0) == 1 ? TrolleyModel::Realistic : TrolleyModel::Ideal);
  const TruthModel truth(c);
  const InjectedErrors e = draw_errors(c);
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("tmls-sim-bench-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const Span span{0.0, truth.motion().duration_s()};
  for (auto _ : state) {
    write_imu_csv(dir / "imu.csv", c, truth, e, span);
    write_odometer_csv(dir / "odometer.csv", dir / "odometer_truth.csv", c, truth, e, span);
  }
  std::filesystem::remove_all(dir);
  state.counters["survey_s_per_s"] =
      benchmark::Counter(span.end_s * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SensorFiles)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// Scan chunks with the realistic trolley (the crab enters every pose).
void BM_ScanChunkRealistic(benchmark::State& state) {
  static const ScenarioConfig c = [] {
    return make_scenario("paper-260m", 1);  // the built-in scenarios run the realistic trolley
  }();
  static const TruthModel truth(c);
  static const Tunnel tunnel(c.tunnel, truth.alignment());
  static const std::vector<MeasuredTarget> targets = place_and_measure_targets(c, truth, tunnel);
  const ScanSimulator scanner(c, truth, tunnel, targets, {60.0, 260.0});
  run_scan_chunks(state, scanner);
}
BENCHMARK(BM_ScanChunkRealistic)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
