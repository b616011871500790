// tmls simulate: a survey with exact truth (docs/simulator.md). The simulator is in
// tmls/sim/simulator.hpp; this file parses the arguments and prints the summary.
#include <fmt/format.h>

#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "commands.hpp"
#include "tmls/core/error.hpp"
#include "tmls/sim/simulator.hpp"

namespace tmls::cli {
namespace {

struct SimulateOptions {
  std::string scenario = "paper-260m";
  std::string out;
  std::optional<std::uint64_t> seed;
  std::string config_file;
  std::optional<double> profiles_per_s;
  std::optional<int> points_per_profile;
  std::optional<double> speed_m_s;
  std::optional<double> length_m;
  bool no_scan = false;
  bool no_target_observations = false;
  bool no_calibration_files = false;
  bool estimate_only = false;
};

}  // namespace

void add_simulate_command(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("simulate", "Simulate a survey (docs/formats.md#survey-folder) with its ground truth (docs/formats.md#simulator-truth): "
                                             "OUT/survey, OUT/truth, OUT/calibration");
  auto opt = std::make_shared<SimulateOptions>();
  cmd->add_option("--scenario", opt->scenario, "Built-in scenario: paper-260m, metro-2km, long-10km (each with the realistic trolley; --config scenarios/ideal-trolley.toml for the ideal one)")
      ->capture_default_str();
  cmd->add_option("--out", opt->out, "Output folder (gets survey/, truth/, calibration/)")->required();
  cmd->add_option("--seed", opt->seed, "Random seed (default 1, or the scenario file's)");
  cmd->add_option("--config", opt->config_file, "Scenario TOML file overriding any parameter (docs/simulator.md)");
  cmd->add_option("--profiles-per-s", opt->profiles_per_s, "Scanner profile rate (up to 55)");
  cmd->add_option("--points-per-profile", opt->points_per_profile, "Beam positions per 360 deg (up to 20000)");
  cmd->add_option("--speed", opt->speed_m_s, "Cruise speed, m/s (0.5, 1.0, 1.5)");
  cmd->add_option("--length", opt->length_m, "Distance travelled, m (must fit the alignment)");
  cmd->add_flag("--no-scan", opt->no_scan, "Write no scan.las (trajectory-level data only)");
  cmd->add_flag("--no-target-observations", opt->no_target_observations,
                "Write no target_observations.csv (the processing extracts targets from the scan)");
  cmd->add_flag("--no-calibration-files", opt->no_calibration_files, "Write no calibration files (docs/formats.md#calibration-files)");
  cmd->add_flag("--estimate", opt->estimate_only, "Print the expected output size and stop");
  cmd->callback([&ctx, opt] {
    sim::ScenarioConfig config = sim::make_scenario(opt->scenario, opt->seed.value_or(1));
    if (!opt->config_file.empty()) sim::apply_scenario_file(config, opt->config_file);
    if (opt->seed) config.seed = *opt->seed;
    if (opt->profiles_per_s) config.scan_profiles_per_s = *opt->profiles_per_s;
    if (opt->points_per_profile) config.scan_points_per_profile = *opt->points_per_profile;
    if (opt->speed_m_s) config.cruise_speed_m_s = *opt->speed_m_s;
    if (opt->length_m) config.motion.travel_length_m = *opt->length_m;
    if (opt->no_scan) config.write_scan = false;
    if (opt->no_target_observations) config.write_target_observations = false;
    if (opt->no_calibration_files) config.write_calibration_files = false;
    config.validate();
    if (opt->estimate_only) {
      const sim::OutputEstimate e = sim::estimate_output(config);
      std::printf("%s", fmt::format("scenario {}: {:.1f} s, {} scan points, {:.1f} MB\n", config.name, e.duration_s,
                                    e.scan_points, static_cast<double>(e.bytes) / (1 << 20))
                            .c_str());
      ctx.exit_code = 0;
      return;
    }
    const sim::SimulationSummary s = sim::simulate_survey(config, opt->out, ctx.fb());
    std::printf("%s", fmt::format("survey  {}\ntruth   {}\nlength  {:.3f} m\nduration {:.3f} s\nscan points {}\n",
                                  s.survey_dir.string(), s.truth_dir.string(), s.length_m, s.duration_s,
                                  s.scan_points)
                          .c_str());
    ctx.exit_code = 0;
  });
}

}  // namespace tmls::cli
