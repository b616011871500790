#include "tmls/analysis/section_cutter.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "tmls/core/chainage.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/las.hpp"

namespace tmls::analysis {

namespace fs = std::filesystem;

std::vector<Tile> list_tiles(const fs::path& out_dir) {
  const fs::path cloud = out_dir / "cloud";
  if (!fs::is_directory(cloud)) throw InputError(cloud.string(), 0, "", "no such folder (the tiles of `tmls process`)");
  std::vector<Tile> tiles;
  for (const auto& entry : fs::directory_iterator(cloud)) {
    const std::string ext = entry.path().extension().string();
    if (!entry.is_regular_file() || (ext != ".las" && ext != ".laz")) continue;  // LAS or LAZ tiles
    const std::string stem = entry.path().stem().string();
    double start = 0.0;
    try {
      start = parse_chainage(stem);
    } catch (const std::exception&) {
      continue;  // not a tile (e.g. a temporary file)
    }
    tiles.push_back({entry.path(), start, std::numeric_limits<double>::infinity()});
  }
  if (tiles.empty()) throw InputError(cloud.string(), 0, "", "no tiles (K...+....las) in the folder");
  std::sort(tiles.begin(), tiles.end(), [](const Tile& a, const Tile& b) { return a.start_chainage_m < b.start_chainage_m; });
  for (std::size_t i = 0; i + 1 < tiles.size(); ++i) tiles[i].end_chainage_m = tiles[i + 1].start_chainage_m;
  return tiles;
}

std::vector<CutSection> cut_sections(const std::vector<Tile>& tiles, const std::vector<SectionFrame>& frames,
                                     const CutOptions& options) {
  std::vector<double> ch;
  ch.reserve(frames.size());
  for (const auto& f : frames) ch.push_back(f.chainage_m);
  const double reach = options.chainage_margin_m + 0.5 * options.thickness_m;
  const double half = 0.5 * options.thickness_m;

  // The tiles that can hold a point of some section.
  std::vector<std::size_t> wanted;
  for (std::size_t t = 0; t < tiles.size(); ++t) {
    const auto lo = std::lower_bound(ch.begin(), ch.end(), tiles[t].start_chainage_m - reach);
    if (lo != ch.end() && *lo < tiles[t].end_chainage_m + reach) wanted.push_back(t);
  }

  // Per wanted tile, per section.
  std::vector<std::vector<CutSection>> per_tile(wanted.size(), std::vector<CutSection>(frames.size()));
  tbb::parallel_for(std::size_t{0}, wanted.size(), [&](std::size_t w) {
    const Tile& tile = tiles[wanted[w]];
    auto& out = per_tile[w];
    LasReader reader(tile.path);
    if (!reader.header().has_chainage) {
      throw InputError(tile.path.string(), 0, "chainage", "the tile has no chainage extra bytes (SPEC 3)");
    }
    std::vector<LasPoint> chunk;
    while (reader.read(chunk, options.chunk_points) > 0) {
      for (const LasPoint& p : chunk) {
        const double c = p.chainage_m;
        if (!std::isfinite(c)) continue;
        auto it = std::lower_bound(ch.begin(), ch.end(), c - reach);
        for (; it != ch.end() && *it <= c + reach; ++it) {
          const std::size_t k = static_cast<std::size_t>(it - ch.begin());
          const Vec3 s = frames[k].to_section(Vec3(p.x, p.y, p.z));
          if (std::abs(s.x()) > half) continue;
          out[k].points.emplace_back(s.y(), s.z());
          out[k].along_m.push_back(static_cast<float>(s.x()));
        }
      }
    }
  });

  std::vector<CutSection> result(frames.size());
  for (std::size_t k = 0; k < frames.size(); ++k) {
    std::size_t n = 0;
    for (const auto& t : per_tile) n += t[k].points.size();
    result[k].points.reserve(n);
    result[k].along_m.reserve(n);
    for (const auto& t : per_tile) {
      result[k].points.insert(result[k].points.end(), t[k].points.begin(), t[k].points.end());
      result[k].along_m.insert(result[k].along_m.end(), t[k].along_m.begin(), t[k].along_m.end());
    }
  }
  return result;
}

}  // namespace tmls::analysis
