#pragma once
// Cutting cross-sections out of the chainage tiles of a processed survey (SPEC 3
// `cloud/`), streaming: each tile is read in chunks through io's point reader and only
// the points within half the thickness of a section plane are kept
// (docs/analysis.md#cutting). Tiles are read in parallel; the points of a section
// come out in tile order, then file order, so the result does not depend on timing.
#include <filesystem>
#include <vector>

#include "tmls/analysis/section_frame.hpp"

namespace tmls::analysis {

struct CutOptions {
  double thickness_m = 0.10;
  // A point is tested against the sections whose chainage is within this of the
  // point's own (the trolley's chainage at its time, SPEC 3) plus half the thickness:
  // it covers the scanner's lever arm and boresight many times over.
  double chainage_margin_m = 0.5;
  std::size_t chunk_points = 1 << 18;
};

struct Tile {
  std::filesystem::path path;
  double start_chainage_m = 0.0;
  double end_chainage_m = 0.0;   // the next tile's start; +inf for the last
};

// The tiles of OUT/cloud, in chainage order, named by their start chainage
// (K0+050.las). InputError when there are none.
std::vector<Tile> list_tiles(const std::filesystem::path& out_dir);

struct CutSection {
  std::vector<Vec2> points;   // (across, up), m
  std::vector<float> along_m; // distance from the plane, m
};

// `frames` sorted by chainage. Returns one CutSection per frame.
std::vector<CutSection> cut_sections(const std::vector<Tile>& tiles, const std::vector<SectionFrame>& frames,
                                     const CutOptions& options = {});

}  // namespace tmls::analysis
