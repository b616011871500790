// tmls: tunnel mobile laser scanning without GNSS. See README.md.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include "commands.hpp"
#include "tmls/core/error.hpp"

int main(int argc, char** argv) {
  using namespace tmls::cli;
  CLI::App app{"TMLS: georeferenced tunnel point clouds from a rail trolley without GNSS"};
  app.require_subcommand(1);
  // Global options (--quiet, --version) are accepted anywhere on the command line:
  // an option a subcommand does not know falls through to the app. Set before the
  // subcommands are added, which inherit it.
  app.fallthrough();
  app.set_version_flag("--version", "tmls 0.1.0");
  Context ctx;
  app.add_flag("-q,--quiet", ctx.quiet, "No progress and no warnings on stderr");
  app.parse_complete_callback([&] { ctx.feedback = std::make_unique<TerminalFeedback>(ctx.quiet); });

  add_info_command(app, ctx);
  add_simulate_command(app, ctx);
  add_process_command(app, ctx);
  add_calibrate_command(app, ctx);
  add_evaluate_command(app, ctx);
  add_demo_command(app, ctx);
  add_sections_command(app, ctx);
  add_compare_command(app, ctx);
  add_copc_command(app, ctx);

  // The first word that is not an option names the command: an unknown one is named
  // as such (CLI11 would only say "arguments were not expected").
  for (int k = 1; k < argc; ++k) {
    const std::string word = argv[k];
    if (word.starts_with("-")) continue;
    std::string names;
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
      names += (names.empty() ? "" : ", ") + sub->get_name();
      known = known || sub->check_name(word);
    }
    if (!known) {
      std::fprintf(stderr, "error: unknown command '%s'; the commands are %s (tmls --help)\n", word.c_str(),
                   names.c_str());
      return 2;
    }
    break;
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; usage errors are bad input (2).
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const tmls::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const tmls::OutputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    // A folder that cannot be created or read: the user's to fix, not an internal error.
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "internal error: %s\n", e.what());
    return 1;
  }
  return ctx.exit_code;
}
