#pragma once
// A kinematic envelope: a closed polygon in the track frame (across_m + to the left,
// above_rail_m up from the top-of-rail plane: b's y and z, rolling with the cant),
// read from a CSV file `across_m, above_rail_m`, one vertex per row, in order round
// the polygon (docs/formats.md#sections).
#include <filesystem>
#include <vector>

#include "tmls/analysis/section_frame.hpp"

namespace tmls::analysis {

struct Envelope {
  std::vector<Vec2> vertices;   // track frame (across, above rail), m
  double min_above_rail_m() const;
  bool contains(const Vec2& p_track) const;           // even-odd rule
  // Distance to the polygon's boundary and the nearest boundary point.
  double boundary_distance(const Vec2& p_track, Vec2* nearest = nullptr) const;
};

// InputError (file, line, column) for a bad number, fewer than 3 vertices, two
// vertices repeated in a row, crossing edges, or a zero area.
Envelope read_envelope_csv(const std::filesystem::path& path);

}  // namespace tmls::analysis
