// Speed of `tmls sections` (docs/analysis.md#speed):
//   sections_bench prepare DIR [POINTS_PER_PROFILE]   simulate paper-260m (1800 beams per
//                                                     turn: 24 M points) and process it into DIR/out
//   sections_bench run DIR [EVERY_M] [THICKNESS_M]    sections every EVERY_M (1) over DIR/out:
//                                                     cut + fit + all files, best of 3
//   sections_bench                                    Google Benchmark: fit_lining on one section
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <random>

#include "tmls/analysis/sections.hpp"
#include "tmls/pipeline/process.hpp"
#include "tmls/sim/simulator.hpp"

namespace {

namespace fs = std::filesystem;
using namespace tmls;

int prepare(const fs::path& dir, int points_per_profile) {
  sim::ScenarioConfig c = sim::make_scenario("paper-260m", 1);
  c.scan_points_per_profile = points_per_profile;
  c.write_calibration_files = false;
  const sim::SimulationSummary s = sim::simulate_survey(c, dir);
  pipeline::ProcessOptions p;
  p.survey = s.survey_dir;
  p.out_dir = dir / "out";
  p.write_html = false;
  const pipeline::ProcessSummary r = pipeline::run_process(p);
  fmt::print("prepared {}: {} points in the tiles of {}\n", dir.string(), r.points_out, p.out_dir.string());
  return 0;
}

int run(const fs::path& dir, double every_m, double thickness_m) {
  analysis::SectionsOptions o;
  o.out_dir = dir / "out";
  o.every_m = every_m;
  o.thickness_m = thickness_m;
  double best = INFINITY, best_cut = 0.0;
  std::size_t sections = 0, ok = 0, points = 0;
  for (int rep = 0; rep < 3; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    const analysis::SectionsRun r = analysis::compute_sections(o);
    const auto t1 = std::chrono::steady_clock::now();
    analysis::write_sections(o.out_dir, r, o);
    const auto t2 = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(t2 - t0).count();
    if (s < best) {
      best = s;
      best_cut = std::chrono::duration<double>(t1 - t0).count();
    }
    sections = r.sections.size();
    ok = points = 0;
    for (const auto& x : r.sections) {
      ok += x.fit.status == analysis::SectionStatus::Ok;
      points += x.cut.points.size();
    }
  }
  std::uint64_t tile_points = 0;
  for (const auto& t : analysis::list_tiles(o.out_dir)) tile_points += (fs::file_size(t.path) - 375 - 54 - 192) / 38;
  fmt::print("sections {} fitted {} section_points {} tile_points ~{} seconds {:.3f} (compute {:.3f}, files {:.3f})\n", sections, ok,
             points, tile_points, best, best_cut, best - best_cut);
  return 0;
}

void BM_FitLining(benchmark::State& state) {
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0.0, 0.0005);
  std::vector<analysis::Vec2> pts;
  for (int i = 0; i < 9000; ++i) {
    const double t = -0.3 + (std::numbers::pi + 0.6) * i / 9000.0;
    pts.push_back(analysis::Vec2(0.0, 1.75) + (2.7 + g(rng)) * analysis::Vec2(std::cos(t), std::sin(t)));
  }
  for (int i = 0; i < 1000; ++i) pts.emplace_back(-2.0 + 4.0 * i / 1000.0, -0.25);
  for (auto _ : state) benchmark::DoNotOptimize(analysis::fit_lining(pts));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(pts.size()));
}
BENCHMARK(BM_FitLining)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc >= 3 && std::string(argv[1]) == "prepare") return prepare(argv[2], argc >= 4 ? std::atoi(argv[3]) : 1800);
    if (argc >= 3 && std::string(argv[1]) == "run") {
      return run(argv[2], argc >= 4 ? std::atof(argv[3]) : 1.0, argc >= 5 ? std::atof(argv[4]) : 0.10);
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "sections_bench: {}\n", e.what());
    return 1;
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
