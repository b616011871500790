// tmls copc RUN_DIR [-o FILE]: one COPC file (cloud-optimised LAZ) of the whole survey
// from an output folder's cloud tiles (docs/formats.md#copc). The work is in
// tmls/io/copc/copc_writer.hpp; this file parses the arguments and reports.
#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <string>

#include "commands.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/copc/copc_writer.hpp"

namespace tmls::cli {

void add_copc_command(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand(
      "copc", "Write one COPC file (cloud-optimised LAZ, an octree a browser or PDAL streams) of the whole survey "
              "from the cloud tiles of an output folder (docs/formats.md#copc)");
  struct Args {
    std::string run_dir, out;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("RUN_DIR", args->run_dir, "Output folder of `tmls process` (with cloud/)")->required();
  cmd->add_option("-o,--out", args->out, "The COPC file (default RUN_DIR/cloud.copc.laz)");
  cmd->callback([&ctx, args] {
    namespace fs = std::filesystem;
    if (!fs::is_directory(args->run_dir)) {
      throw InputError(args->run_dir, 0, "", "no such folder (an output folder of `tmls process`)");
    }
    const fs::path run_dir(args->run_dir);
    const fs::path out = args->out.empty() ? run_dir / "cloud.copc.laz" : fs::path(args->out);
    const auto tiles = copc::find_cloud_tiles(run_dir);
    // A .laz beside the tiles would be taken for a tile by the next run.
    std::error_code ec;
    const fs::path out_dir = fs::weakly_canonical(fs::absolute(out).parent_path(), ec);
    if (!ec && out_dir == fs::weakly_canonical(fs::absolute(run_dir / "cloud"), ec)) {
      throw InputError(out.string(), 0, "", "the COPC file cannot go into cloud/, among the tiles it is made of");
    }
    const copc::CopcSummary s = copc::write_copc(tiles, out, {}, ctx.fb());
    ctx.fb().info(fmt::format("{} points of {} tiles in {} octree nodes (levels 0 to {}, root spacing {:.3f} m) -> {} "
                              "({:.1f} MB)",
                              s.points, s.tiles, s.nodes, s.depth, s.cube.spacing(), out.string(), s.bytes / 1e6));
    ctx.exit_code = 0;
  });
}

}  // namespace tmls::cli
