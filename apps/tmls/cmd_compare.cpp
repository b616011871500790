// tmls compare OUT_A OUT_B [--out DIR]: change between two surveys of one tunnel at the
// chainages sectioned in both (docs/analysis.md#change-between-surveys): compare.csv,
// compare_map.csv and compare.html (docs/formats.md#compare).
#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <string>

#include "commands.hpp"
#include "tmls/analysis/compare.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/staged_folder.hpp"
#include "tmls/report/compare_page.hpp"

namespace tmls::cli {

void add_compare_command(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("compare",
                                 "Change between two surveys of one tunnel: diameters, axis shift and radial change at the "
                                 "sections of both (run `tmls sections` on each first; docs/formats.md#compare)");
  struct Args {
    std::string a, b, out;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("OUT_A", args->a, "Output folder of the earlier survey (with sections/)")->required();
  cmd->add_option("OUT_B", args->b, "Output folder of the later survey (with sections/)")->required();
  cmd->add_option("--out", args->out, "Folder for compare.csv, compare_map.csv, compare.html (default OUT_B/compare)");
  cmd->callback([&ctx, args] {
    namespace fs = std::filesystem;
    for (const std::string& d : {args->a, args->b}) {
      if (!fs::is_directory(d)) throw InputError(d, 0, "", "no such folder (an output folder of `tmls process`)");
    }
    const fs::path out = args->out.empty() ? fs::path(args->b) / "compare" : fs::path(args->out);
    const auto changes = analysis::compare_surveys(args->a, args->b);
    StagedFolder folder(out, "compare.csv");
    analysis::write_compare_csv(folder.path(), changes, args->a, args->b);
    report::write_compare_html(folder.path());
    folder.commit();
    std::size_t ok = 0;
    for (const auto& c : changes) ok += c.ok();
    ctx.fb().info(fmt::format("{} sections compared ({} in A) -> {}", ok, changes.size(), out.string()));
    ctx.exit_code = 0;
  });
}

}  // namespace tmls::cli
