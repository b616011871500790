#pragma once
// A design alignment from a LandXML 1.2 file (docs/analysis.md#design), parsed with
// pugixml: the horizontal geometry of one <Alignment> (<CoordGeom> with <Line>,
// <Curve> and <Spiral> spiType="clothoid") and, optionally, its vertical <Profile>
// (<ProfAlign> with <PVI> and <ParaCurve> vertices). LandXML writes points as
// "northing easting [elevation]"; inside, positions are (E, N) and headings clockwise
// from grid North (SPEC 1), curvature + to the right (heading growing).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tmls/analysis/section_frame.hpp"

namespace tmls::analysis {

struct HorizontalElement {
  enum class Kind { Line, Curve, Spiral };
  Kind kind = Kind::Line;
  double start_distance_m = 0.0;   // from the alignment's start
  double length_m = 0.0;
  Vec2 start_en = Vec2::Zero();
  double start_heading_rad = 0.0;
  double start_curvature = 0.0;    // 1/m, + to the right
  double end_curvature = 0.0;
  std::size_t line = 0;            // in the file, for messages
};

struct ProfileVertex {
  double station_m = 0.0;
  double elevation_m = 0.0;
  double curve_length_m = 0.0;     // ParaCurve length centred on the vertex; 0 = PVI
};

struct AlignmentPoint {
  Vec2 en = Vec2::Zero();
  double heading_rad = 0.0;
};

struct Projection {
  double station_m = 0.0;
  double offset_m = 0.0;           // + to the left of the alignment
  double distance_m = 0.0;         // from the alignment's start
};

class DesignAlignment {
 public:
  std::string name;
  double start_station_m = 0.0;    // staStart
  std::vector<HorizontalElement> elements;
  std::vector<ProfileVertex> profile;   // empty: no vertical design

  double length_m() const;
  // At distance d from the start (clamped to the alignment).
  AlignmentPoint at(double distance_m) const;
  // The foot of the perpendicular from (E, N); nullopt when it falls outside the alignment.
  std::optional<Projection> project(const Vec2& en) const;
  bool has_profile() const { return !profile.empty(); }
  // Design elevation at a station: grades between the vertices, parabolas across the
  // ParaCurves. Requires a profile.
  double elevation(double station_m) const;

  // After elements and profile are filled: the sampled table for project().
  void prepare();

 private:
  std::vector<Vec2> samples_;      // every sample_step_ m
  double sample_step_ = 1.0;
};

// The first <Alignment> (or the one named `name`). InputError with file, line and
// what was expected for malformed XML, a missing attribute or point, an unknown
// element, a spiral other than a clothoid, elements that do not join (> 5 mm), a
// profile whose stations do not rise.
DesignAlignment read_landxml_alignment(const std::filesystem::path& path, const std::string& name = "");

}  // namespace tmls::analysis
