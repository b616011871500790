// tmls sections OUT [--every M | --at CHAINAGES] [--thickness M] [--design FILE]
// [--envelope FILE]: cross-sections of a processed survey with their circle and
// ellipse, the design deviation and the envelope clearance (docs/analysis.md), written
// to OUT/sections (docs/formats.md#sections).
#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>

#include "commands.hpp"
#include "tmls/analysis/sections.hpp"
#include "tmls/core/chainage.hpp"
#include "tmls/core/error.hpp"
#include "tmls/report/html_report.hpp"

namespace tmls::cli {

namespace {

std::vector<double> parse_chainage_list(const std::string& text) {
  std::vector<double> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find(',', start), text.size());
    std::string item = text.substr(start, end - start);
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (item.empty()) throw InputError("", 0, "--at", fmt::format("expected chainages separated by commas, found '{}'", text));
    try {
      out.push_back(parse_chainage(item));
    } catch (const InputError&) {
      throw InputError("", 0, "--at", fmt::format("expected a chainage (K0+123.4 or metres), found '{}'", item));
    }
    start = end + 1;
  }
  return out;
}

}  // namespace

void add_sections_command(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("sections",
                                 "Cross-sections of a processed survey: circle and ellipse fits, diameters, design deviation, "
                                 "envelope clearance (docs/analysis.md; files: docs/formats.md#sections)");
  struct Args {
    std::string out, at, design, envelope;
    double every_m = 5.0, thickness_m = 0.10;
    bool no_report = false;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("OUT", args->out, "Output folder of `tmls process` (trajectory.csv, cloud/)")->required();
  auto* every = cmd->add_option("--every", args->every_m, "A section every M metres of chainage (default 5)")->check(CLI::PositiveNumber);
  auto* at = cmd->add_option("--at", args->at, "Sections at these chainages, comma separated (K0+120,K0+135.5 or metres)");
  every->excludes(at);
  cmd->add_option("--thickness", args->thickness_m, "Thickness of a section along the track, m (default 0.10)")->check(CLI::PositiveNumber);
  cmd->add_option("--design", args->design, "Design file (TOML: radius, axis height, optional LandXML alignment)");
  cmd->add_option("--envelope", args->envelope, "Kinematic envelope polygon, CSV across_m, above_rail_m (track frame)");
  cmd->add_flag("--no-report", args->no_report, "Do not rewrite OUT/report.html with the sections");
  cmd->callback([&ctx, args, at] {
    namespace fs = std::filesystem;
    const auto t0 = std::chrono::steady_clock::now();
    analysis::SectionsOptions o;
    o.out_dir = args->out;
    if (!fs::is_directory(o.out_dir)) throw InputError(args->out, 0, "", "no such folder (the output folder of `tmls process`)");
    if (at->count() > 0) {
      o.at_m = parse_chainage_list(args->at);
    } else {
      o.every_m = args->every_m;
    }
    o.thickness_m = args->thickness_m;
    o.design_file = args->design;
    o.envelope_file = args->envelope;
    const analysis::SectionsRun run = analysis::compute_sections(o, ctx.fb());
    analysis::write_sections(o.out_dir, run, o);
    std::size_t ok = 0, violations = 0;
    for (const auto& s : run.sections) {
      ok += s.fit.status == analysis::SectionStatus::Ok;
      if (s.clearance) violations += s.clearance->violations.size();
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ctx.fb().info(fmt::format("{} sections ({} fitted, {} refused) in {:.2f} s -> {}", run.sections.size(), ok,
                              run.sections.size() - ok, seconds, (o.out_dir / "sections").string()));
    if (run.envelope) ctx.fb().info(fmt::format("clearance: {} points inside the envelope", violations));
    if (!args->no_report && fs::exists(o.out_dir / "report.json")) {
      const auto r = report::write_html_report(o.out_dir, report::ReportOptions{}, ctx.fb());
      ctx.fb().info(fmt::format("report: {}", r.html.string()));
    }
    ctx.exit_code = 0;
  });
}

}  // namespace tmls::cli
