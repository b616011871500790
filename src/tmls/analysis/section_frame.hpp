#pragma once
// The frame of a cross-section at chainage c (docs/analysis.md#section-frame):
// origin at the track centre on the trajectory at c; `across` horizontal and
// perpendicular to the trajectory's heading, + to the left; `up` vertical (n up);
// `along` = up x across, horizontal forward. Section coordinates are (across, up).
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "tmls/core/trajectory.hpp"

namespace tmls::analysis {

using Vec2 = Eigen::Vector2d;

struct SectionFrame {
  double chainage_m = 0.0;
  double time_s = 0.0;               // first time the trajectory passes chainage_m
  Vec3 origin_nav = Vec3::Zero();    // track centre, n
  double heading_rad = 0.0;          // of b, grid (SPEC 1)
  double pitch_rad = 0.0;
  double roll_rad = 0.0;             // measured cant: roll = asin(cant / 1.5 m) (SPEC 1)
  Vec3 along_nav = Vec3::UnitY();    // (sin heading, cos heading, 0)
  Vec3 across_nav = -Vec3::UnitX();  // (-cos heading, sin heading, 0)

  // n point -> (along, across, up) in metres.
  Vec3 to_section(const Vec3& p_nav) const {
    const Vec3 d = p_nav - origin_nav;
    return {along_nav.dot(d), across_nav.dot(d), d.z()};
  }
  // Track frame (across_m, above_rail_m: b's y and z, rolling with the cant) ->
  // section (across, up): left_b = cos(roll) across + sin(roll) up (SPEC 1 test vector
  // for roll 5 deg: the left side is up).
  Vec2 track_to_section(const Vec2& track) const;
  Vec2 section_to_track(const Vec2& section) const;
};

// The chainage span [first, last] that a trajectory covers (min and max of chainage_m).
struct ChainageSpan {
  double min_m = 0.0, max_m = 0.0;
  bool contains(double c) const { return c >= min_m && c <= max_m; }
};
ChainageSpan chainage_span(const Trajectory& trajectory);

// The frame at chainage c: the first epoch pair whose chainages bracket c, linear
// between them. std::nullopt when c is outside the trajectory's chainage.
std::optional<SectionFrame> section_frame_at(const Trajectory& trajectory, double chainage_m);

// Chainages every `step_m` from the first multiple of step inside the span to the last.
std::vector<double> chainages_every(const ChainageSpan& span, double step_m);

}  // namespace tmls::analysis
