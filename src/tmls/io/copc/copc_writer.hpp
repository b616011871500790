#pragma once
// One COPC file (Cloud Optimized Point Cloud 1.0) for a whole survey, built from the
// cloud tiles of an output folder (docs/formats.md#copc): LAS 1.4, point format 6
// with the tiles' chainage extra bytes and WKT, LASzip layered chunks of variable
// size, one chunk per octree node, the "copc" info VLR first and the hierarchy EVLR
// last. A browser or PDAL reads the nodes it needs by range requests.
//
// Streaming: the tiles are read once; the octree's upper levels are decided as the
// points pass, the rest are spilled to a scratch file beside the output by node and
// each node's subtree is built from there, in memory once it holds no more than
// `memory_points` points. Memory stays bounded whatever the survey's length. The same
// tiles give the same bytes.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "tmls/core/feedback.hpp"
#include "tmls/io/copc/copc_octree.hpp"

namespace tmls::copc {

struct CopcOptions {
  // A node reached by at most this many points keeps them all (a leaf); a node reached
  // by more keeps one point per cell of its 128^3 grid and passes the rest down.
  std::size_t max_node_points = 100000;
  // A subtree of at most this many points is built in memory (38 bytes a point, about
  // twice that at its peak); a larger one is split by a pass over the scratch file.
  std::size_t memory_points = std::size_t{1} << 20;
  // Levels one pass over the scratch file decides (8^levels nodes at most below it).
  int pass_levels = 3;

  bool is_valid(std::string* error = nullptr) const;
};

struct CopcSummary {
  std::size_t tiles = 0;
  std::uint64_t points = 0;
  std::size_t nodes = 0;        // hierarchy entries, each with points
  int depth = 0;                // deepest level with points
  std::size_t passes = 0;       // passes over the scratch file (0: built in memory)
  std::uint64_t scratch_bytes = 0;  // written to the scratch file
  std::uint64_t bytes = 0;      // size of the file written
  OctreeCube cube;
};

// The tiles of an output folder: the .las and .laz files in RUN_DIR/cloud, in name
// order. InputError when there is no cloud/ folder, no tile in it, or one tile in
// both forms.
std::vector<std::filesystem::path> find_cloud_tiles(const std::filesystem::path& run_dir);

// Writes `out` atomically. InputError naming the tile when one cannot be read, the
// tiles disagree (WKT, chainage extra bytes, GPS time encoding), a point lies outside
// its tile's header bounds or more than 214 km from the cloud's centre, or there is
// no point at all; OutputError when `out` (or the scratch file) cannot be written.
CopcSummary write_copc(std::span<const std::filesystem::path> tiles, const std::filesystem::path& out,
                       const CopcOptions& options = {}, Feedback& feedback = null_feedback());

}  // namespace tmls::copc
