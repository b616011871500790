// `tmls demo`: simulate paper-260m with a lighter scan, process it, print
// a short summary and where the report is. `make demo` runs it into demo-out/.
#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "tmls/pipeline/process.hpp"
#include "tmls/sim/simulator.hpp"

namespace tmls::cli {

namespace {

struct DemoArgs {
  std::string out = "demo-out";
  std::string scenario = "paper-260m";
  std::uint64_t seed = 1;
  // Lighter than the scenario's scanner (55 /s x 10000), dense enough along the track
  // (about 7 profiles across a 0.15 m target at 1 m/s) for the targets to be found in
  // the scan: the demo runs the whole chain, extraction included.
  double profiles_per_s = 50.0;
  int points_per_profile = 800;
  bool full_scan = false;
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void print_demo_summary(const sim::SimulationSummary& sim, double sim_s, const pipeline::ProcessSummary& s, double process_s) {
  fmt::print("\nTMLS demo: {:.1f} m of tunnel, {:.0f} s of survey, {} scan points\n", s.length_m, s.duration_s, sim.scan_points);
  fmt::print("  simulated in {:.1f} s, processed in {:.1f} s\n", sim_s, process_s);
  if (s.has_reference) {
    fmt::print("trajectory against the reference (after correction):\n");
    fmt::print("  lateral  mean {:6.1f} mm   max {:6.1f} mm\n", 1e3 * s.lateral_mean_abs_m, 1e3 * s.lateral_max_abs_m);
    fmt::print("  vertical mean {:6.1f} mm   max {:6.1f} mm\n", 1e3 * s.vertical_mean_abs_m, 1e3 * s.vertical_max_abs_m);
  }
  fmt::print("control targets: {} used, {} rejected\n", s.controls_used.size(), s.controls_rejected.size());
  for (const auto& r : s.controls_rejected) fmt::print("  rejected {}: {}\n", r.id, r.reason);
  if (s.checks_found > 0) {
    fmt::print("check targets: {} of {} found, mean horizontal {:.1f} mm, mean vertical {:.1f} mm\n", s.checks_found,
               s.checks_total, 1e3 * s.check_horizontal_mean_m, 1e3 * s.check_vertical_mean_m);
  } else {
    fmt::print("check targets: none of {} found: accuracy not proven\n", s.checks_total);
  }
  fmt::print("points: {} in, {} out\n", s.points_in, s.points_out);
  for (const auto& st : s.stages) {
    if (st.items_per_s > 0) {
      fmt::print("  {:<24} {:7.2f} s  {:8.2f} M items/s\n", st.name, st.seconds, st.items_per_s / 1e6);
    } else {
      fmt::print("  {:<24} {:7.2f} s\n", st.name, st.seconds);
    }
  }
  for (const auto& w : s.warnings) fmt::print("warning: {}\n", w);
  if (!s.report_html.empty()) {
    fmt::print("\nreport: {}\n", std::filesystem::absolute(s.report_html).string());
  }
}

}  // namespace

void add_demo_command(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<DemoArgs>();
  auto* cmd = app.add_subcommand("demo", "Simulate paper-260m, process it and write the report (docs/report.md)");
  cmd->add_option("-o,--out", args->out, "Output folder: OUT/sim (survey and truth) and OUT/output")->capture_default_str();
  cmd->add_option("--scenario", args->scenario, "Built-in scenario")->capture_default_str();
  cmd->add_option("--seed", args->seed, "Random seed of the simulation")->capture_default_str();
  cmd->add_option("--profiles-per-s", args->profiles_per_s, "Scanner profiles per second (lighter than real)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--points-per-profile", args->points_per_profile, "Beam positions per profile")
      ->check(CLI::Range(100, 100000))
      ->capture_default_str();
  cmd->add_flag("--full-scan", args->full_scan, "Keep the scenario's full scanner rate (slow: hundreds of millions of points)");
  cmd->callback([args, &ctx] {
    namespace fs = std::filesystem;
    sim::ScenarioConfig config = sim::make_scenario(args->scenario, args->seed);
    if (!args->full_scan) {
      config.scan_profiles_per_s = args->profiles_per_s;
      config.scan_points_per_profile = args->points_per_profile;
    }
    // No manual picks: the targets are extracted from the scan (docs/pointcloud.md).
    config.write_target_observations = false;
    const fs::path out = fs::absolute(args->out).lexically_normal();
    auto t0 = std::chrono::steady_clock::now();
    if (!ctx.quiet) fmt::print("simulating {} into {} ...\n", args->scenario, (out / "sim").string());
    std::fflush(stdout);
    const sim::SimulationSummary simulated = sim::simulate_survey(config, out / "sim", ctx.fb());
    const double sim_s = seconds_since(t0);

    pipeline::ProcessOptions options;
    options.survey = simulated.survey_dir;
    options.out_dir = out / "output";
    t0 = std::chrono::steady_clock::now();
    if (!ctx.quiet) fmt::print("processing into {} ...\n", options.out_dir.string());
    std::fflush(stdout);
    const pipeline::ProcessSummary summary = pipeline::run_process(options, ctx.fb());
    const double process_s = seconds_since(t0);
    if (!ctx.quiet) print_demo_summary(simulated, sim_s, summary, process_s);
    ctx.exit_code = 0;
  });
}

}  // namespace tmls::cli
