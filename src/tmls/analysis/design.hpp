#pragma once
// The design of a tunnel (docs/formats.md#sections, docs/analysis.md#design): a TOML file
//
//     [design]
//     radius_m = 2.7                 # design inner radius of the lining
//     axis_height_m = 1.75           # tunnel axis above the top of rail (track centre), vertical
//     alignment = "alignment.xml"    # optional: LandXML 1.2, relative to this file
//     alignment_name = ""            # optional: which <Alignment> (default the first)
//
// Without an alignment the design axis is axis_height_m above the measured track
// centre; with one, above the design track centre line (and its profile, when it has one).
#include <filesystem>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "tmls/analysis/landxml.hpp"
#include "tmls/analysis/section_frame.hpp"

namespace tmls::analysis {

struct Design {
  std::filesystem::path file;
  double radius_m = 0.0;
  double axis_height_m = 0.0;
  std::optional<DesignAlignment> alignment;
};

// InputError (file, line, key, what was expected) for a TOML error, a missing or
// wrong key, an unknown key, or a bad alignment file.
Design read_design_toml(const std::filesystem::path& path);

struct DesignAxis {
  Vec2 centre = Vec2::Zero();     // design axis in the section frame (across, up)
  double station_m = std::numeric_limits<double>::quiet_NaN();  // with an alignment
  double track_offset_m = 0.0;    // measured track centre left of the design's (0 without alignment)
  bool vertical_from_profile = false;
};

// nullopt when the section lies beyond the ends of the design alignment.
std::optional<DesignAxis> design_axis_at(const Design& design, const SectionFrame& frame);

// Radial deviation of p from the design circle, + outside (over-break), - inside (under-break).
inline double design_deviation(const Design& design, const DesignAxis& axis, const Vec2& p) {
  return (p - axis.centre).norm() - design.radius_m;
}

}  // namespace tmls::analysis
