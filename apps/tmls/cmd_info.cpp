// tmls info SURVEY: what a survey holds (docs/formats.md#tmls-info). The analysis is in
// tmls/io/survey_summary.hpp; this file only parses the arguments and prints.
#include <fmt/format.h>

#include <cstdio>
#include <string>

#include "commands.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/io/survey_summary.hpp"

namespace tmls::cli {

void add_info_command(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("info", "Print what a survey holds: sensor rates, time spans, gaps, static "
                                         "spans, targets, scan points and profiles");
  auto survey = std::make_shared<std::string>();
  cmd->add_option("SURVEY", *survey, "Survey folder or its survey.toml")->required();
  cmd->callback([&ctx, survey] {
    const SurveyConfig config = read_survey_config(*survey, ctx.fb());
    const SurveySummary summary = summarize_survey(config, ctx.fb());
    const std::string text = format_survey_summary(summary);
    std::fwrite(text.data(), 1, text.size(), stdout);
    ctx.exit_code = 0;
  });
}

}  // namespace tmls::cli
