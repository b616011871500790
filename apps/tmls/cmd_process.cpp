#include <fmt/format.h>

#include <cmath>

#include "commands.hpp"
#include "tmls/core/error.hpp"
#include "tmls/pipeline/process.hpp"

namespace tmls::cli {

namespace {

// Lowest --trajectory-rate other than 0 (every IMU epoch).
constexpr double kMinTrajectoryRate_Hz = 10.0;

struct ProcessArgs {
  std::string survey;
  std::string out;
  std::string method = "default";
  std::string smoothing = "zero-phase";
  int window = 0;
  double trajectory_rate_hz = 0.0;
  bool no_roll = false;
  bool no_cloud = false;
  bool no_html = false;
  bool unrolled = false;
  bool unreferenced = false;
  bool whole_scan = false;
  std::string format = "las";
  double tile_m = 50.0;
  int survey_number = 1;
};

void print_summary(const pipeline::ProcessSummary& s) {
  fmt::print("processed {:.1f} m in {:.1f} s of survey time\n", s.length_m, s.duration_s);
  fmt::print("controls used: {}", s.controls_used.size());
  for (const auto& id : s.controls_used) fmt::print(" {}", id);
  fmt::print("\n");
  for (const auto& r : s.controls_rejected) fmt::print("control rejected: {} ({})\n", r.id, r.reason);
  if (s.checks_found > 0) {
    fmt::print("check targets: {}/{} found, mean horizontal {:.1f} mm, mean vertical {:.1f} mm\n", s.checks_found,
               s.checks_total, 1e3 * s.check_horizontal_mean_m, 1e3 * s.check_vertical_mean_m);
  } else {
    fmt::print("check targets: {}/{} found\n", s.checks_found, s.checks_total);
  }
  if (s.has_reference) {
    fmt::print("against the reference: lateral mean {:.1f} mm max {:.1f} mm, vertical mean {:.1f} mm max {:.1f} mm\n",
               1e3 * s.lateral_mean_abs_m, 1e3 * s.lateral_max_abs_m, 1e3 * s.vertical_mean_abs_m,
               1e3 * s.vertical_max_abs_m);
  }
  fmt::print("points: {} in, {} out\n", s.points_in, s.points_out);
  for (const auto& st : s.stages) {
    if (st.items_per_s > 0) {
      fmt::print("  {:<24} {:8.3f} s  {:10.3f} M/s\n", st.name, st.seconds, st.items_per_s / 1e6);
    } else {
      fmt::print("  {:<24} {:8.3f} s\n", st.name, st.seconds);
    }
  }
  fmt::print("output: {}\n", s.out_dir.string());
  if (!s.report_html.empty()) fmt::print("report: {}\n", s.report_html.string());
}

}  // namespace

void add_process_command(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<ProcessArgs>();
  auto* cmd = app.add_subcommand("process", "Survey -> trajectory, point cloud tiles, targets, report (docs/formats.md#output-folder)");
  cmd->add_option("survey", args->survey, "Survey folder or its survey.toml")->required();
  cmd->add_option("-o,--out", args->out, "Output folder")->required();
  cmd->add_option("--method", args->method, "Estimator: default or paper (Han 2022)")
      ->check(CLI::IsMember({"default", "paper"}))
      ->capture_default_str();
  cmd->add_option("--smoothing", args->smoothing, "Attitude smoothing: zero-phase, causal (the paper's) or none")
      ->check(CLI::IsMember({"zero-phase", "causal", "none"}))
      ->capture_default_str();
  cmd->add_option("--smoothing-window", args->window, "Smoothing window in IMU samples (0 = from the IMU rate)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--trajectory-rate", args->trajectory_rate_hz,
                  "Rate of trajectory.csv and the dead reckoning, Hz: 0 = every IMU epoch, else at least "
                  "10; the cloud is georeferenced from it (docs/formats.md#trajectory-csv)")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            // The cloud's poses are interpolated linearly between the trajectory's rows;
            // 10 Hz keeps a row every 0.1 to 0.15 m at a trolley's walking speed.
            double v = 0.0;
            const bool ok = CLI::detail::lexical_cast(text, v) && std::isfinite(v) &&
                            (v == 0.0 || v >= kMinTrajectoryRate_Hz);
            return ok ? std::string()
                      : text + " is not a rate of 10 Hz or more (0 = every IMU epoch): the cloud is georeferenced "
                               "from the trajectory's rows";
          },
          "0|>=10"))
      ->capture_default_str();
  cmd->add_flag("--no-roll-correction", args->no_roll, "Leave the roll as the INS gives it");
  cmd->add_option("--tile-length", args->tile_m, "Tile length along the chainage, m")->capture_default_str();
  cmd->add_flag("--unrolled", args->unrolled, "Also write the unrolled cloud (x = chainage)");
  cmd->add_option("--format", args->format, "Tile format: las, or laz (LASzip-compressed, docs/formats.md#laz)")
      ->check(CLI::IsMember({"las", "laz"}))
      ->capture_default_str();
  cmd->add_flag("--no-cloud", args->no_cloud, "Trajectory and targets only");
  cmd->add_flag("--no-html", args->no_html, "Do not write report.html");
  cmd->add_flag("--unreferenced", args->unreferenced,
                "Accept fewer than 2 usable control targets: the output is then dead-reckoned from the first "
                "pose, not tied to the grid (refused otherwise)");
  cmd->add_flag("--extract-from-whole-scan", args->whole_scan,
                "Target extraction reads the whole scan, not only the spans near the surveyed targets "
                "(docs/pointcloud.md#reading-only-near-the-targets)");
  cmd->add_option("--survey-number", args->survey_number, "LAS point source id")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  cmd->callback([args, &ctx] {
    pipeline::ProcessOptions o;
    o.survey = args->survey;
    o.out_dir = args->out;
    o.solver.method = args->method == "paper" ? nav::Method::Paper : nav::Method::Default;
    o.solver.smoothing = args->smoothing == "causal"  ? nav::SolverOptions::Smoothing::Causal
                         : args->smoothing == "none" ? nav::SolverOptions::Smoothing::None
                                                     : nav::SolverOptions::Smoothing::ZeroPhase;
    o.solver.smoothing_window = args->window;
    o.solver.output_rate_hz = args->trajectory_rate_hz;
    o.solver.correct_roll = !args->no_roll;
    o.tile_length_m = args->tile_m;
    o.unrolled = args->unrolled;
    o.laz = args->format == "laz";
    o.write_cloud = !args->no_cloud;
    o.write_html = !args->no_html;
    o.unreferenced = args->unreferenced;
    o.extract_from_whole_scan = args->whole_scan;
    o.survey_number = static_cast<std::uint16_t>(args->survey_number);
    const pipeline::ProcessSummary s = pipeline::run_process(o, ctx.fb());
    if (!ctx.quiet) print_summary(s);
    ctx.exit_code = 0;
  });
}

}  // namespace tmls::cli
