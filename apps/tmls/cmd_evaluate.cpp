// tmls evaluate OUT --reference FILE | --truth DIR: lateral, vertical
// and along-track deviations (SPEC 1) of OUT/trajectory.csv, and of the dead
// reckoning OUT/diagnostics/dead_reckoning.csv when present, against a reference
// trajectory, every 25 m of chainage as Han 2022 Table 4, with mean |.|, max |.|, RMS.
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "commands.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/io/trajectory_csv.hpp"
#include "tmls/nav/evaluation.hpp"

namespace tmls::cli {

void add_evaluate_command(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand(
      "evaluate", "Deviations of a processed trajectory from a reference (docs/conventions.md), before and after correction");
  struct Args {
    std::string out, reference, truth;
    double step_m = 25.0;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("OUT", args->out, "Output folder of `tmls process` (trajectory.csv), or a trajectory.csv")->required();
  auto* ref = cmd->add_option("--reference", args->reference, "Reference trajectory (`reference` columns, docs/formats.md#csv-files)");
  auto* truth = cmd->add_option("--truth", args->truth, "A simulator's truth folder (truth/trajectory.csv, docs/formats.md#simulator-truth)");
  ref->excludes(truth);
  cmd->add_option("--step", args->step_m, "Table step in metres of chainage")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            double v = 0.0;
            const bool ok = CLI::detail::lexical_cast(text, v) && v > 0.0 && std::isfinite(v);
            return ok ? std::string() : text + " is not a positive number of metres";
          },
          "POSITIVE"));
  cmd->callback([&ctx, args] {
    namespace fs = std::filesystem;
    if (args->reference.empty() && args->truth.empty())
      throw InputError("tmls evaluate: give --reference FILE or --truth DIR");
    fs::path out = args->out;
    fs::path trajectory_path = fs::is_directory(out) ? out / "trajectory.csv" : out;
    fs::path folder = fs::is_directory(out) ? out : out.parent_path();
    if (!fs::exists(trajectory_path)) throw InputError(trajectory_path.string(), 0, "", "no such file");
    const fs::path reference_path = args->truth.empty() ? fs::path(args->reference) : fs::path(args->truth) / "trajectory.csv";
    if (!fs::exists(reference_path)) throw InputError(reference_path.string(), 0, "", "no such file");
    const Trajectory corrected = read_trajectory_csv(trajectory_path);
    const Trajectory reference = read_reference_csv(reference_path);
    std::unique_ptr<Trajectory> before;
    const fs::path dr_path = folder / "diagnostics" / "dead_reckoning.csv";
    if (fs::exists(dr_path)) before = std::make_unique<Trajectory>(read_trajectory_csv(dr_path));
    const nav::Evaluation ev = nav::evaluate_trajectory(corrected, before.get(), reference, args->step_m);
    if (ev.after.empty())
      throw InputError(reference_path.string(), 0, "", "no reference epoch inside the trajectory's time span");
    const std::string text = nav::format_evaluation(ev);
    std::fwrite(text.data(), 1, text.size(), stdout);
    ctx.exit_code = 0;
  });
}

}  // namespace tmls::cli
