#pragma once
// The subcommands of `tmls`, one file each (cmd_<name>.cpp). Each adds itself to the
// CLI11 app; its callback runs the work and sets ctx.exit_code.
// Exit codes: 0 ok, 1 internal error, 2 bad input (tmls::InputError) or an output that
// cannot be written (tmls::OutputError, naming the path and the reason).
#include <CLI/CLI.hpp>

#include <memory>

#include "terminal_feedback.hpp"

namespace tmls::cli {

struct Context {
  bool quiet = false;
  int exit_code = 0;
  // Created after parsing (it depends on --quiet).
  std::unique_ptr<TerminalFeedback> feedback;
  TerminalFeedback& fb() { return *feedback; }
};

void add_info_command(CLI::App& app, Context& ctx);
void add_simulate_command(CLI::App& app, Context& ctx);
void add_process_command(CLI::App& app, Context& ctx);
void add_calibrate_command(CLI::App& app, Context& ctx);
void add_evaluate_command(CLI::App& app, Context& ctx);
void add_demo_command(CLI::App& app, Context& ctx);
void add_sections_command(CLI::App& app, Context& ctx);
void add_compare_command(CLI::App& app, Context& ctx);
void add_copc_command(CLI::App& app, Context& ctx);

// For subcommands that are not built yet: says so on stderr, exit code 1.

}  // namespace tmls::cli
