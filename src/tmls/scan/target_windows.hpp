#pragma once
// Where in the scan the targets are (docs/pointcloud.md "Reading only near the
// targets"): the scanner-time spans in which the trolley passes each surveyed target,
// planned from the coarse trajectory once some targets are matched, so that target
// extraction reads those spans and not the whole scan.
//
// The coarse trajectory (dead reckoning) starts at an arbitrary origin, so a target's
// place in it comes from the matched targets nearest to it (surveyed distance): the
// horizontal rigid transform fitted to up to `local_neighbours` of them
// (fit_horizontal, coarse centre -> surveyed centre) takes the target into the coarse
// frame, c = A^-1 q. An epoch k of the coarse trajectory is in the target's window
// when, in the coarse frame and horizontally,
//
//   |(c - p_k) . f_k| <= half_length_m + growth_per_m * d      (along the track)
//   |(c - p_k) x f_k| <= max_target_offset_m                    (across it)
//
// with p_k the track centre, f_k the horizontal forward direction at k and d the
// horizontal distance from the target to the nearest matched one (the dead
// reckoning drifts with the distance travelled from the targets that place it).
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "tmls/core/trajectory.hpp"
#include "tmls/io/sensor_data.hpp"
#include "tmls/scan/target_matching.hpp"

namespace tmls::scan {

struct TargetWindowOptions {
  bool enabled = true;  // false: target extraction reads the whole scan
  // Along the track, either side of a target: the disc is crossed in ~0.2 m; the rest
  // is room for the error of a target's place predicted from its matched neighbours
  // (decimetres close to them).
  double half_length_m = 3.0;
  // Added per metre from the nearest matched target: the dead reckoning drifts by
  // ~0.05 % of the distance (odometer scale 0.045 %, Han 2022 Table 4) plus the heading
  // error's ~0.1 % (0.06 deg) across a curve; three times that.
  double growth_per_m = 0.005;
  // Across the track: targets lie on the tunnel wall a few metres from the track
  // centre (up to ~7 m in a double-track tunnel); this also takes a target in a niche.
  double max_target_offset_m = 15.0;
  // Targets matched from the start of the scan before the windows are planned: with
  // three, pairs and the triangle they form fix the alignment (two alone fit every
  // pair of targets as far apart).
  int lead_in_matches = 3;
  // Two fitted centres suffice when the dead reckoning's heading is the INS's (its
  // frame the grid's but for its origin): of the pairs of targets as far apart as the
  // two centres (the matching's pair tolerance), one alone may lie in a direction
  // within this angle of theirs (pair_with_heading). The INS course is aligned to
  // 0.06 deg (0.10 at most) and holds 0.01 deg/h (Han 2022 Table 2); 0 = always
  // lead_in_matches. The windows so planned stand only if the final matching keeps
  // both and matches a third.
  double pair_max_rotation_deg = 1.0;
  int local_neighbours = 4;
  bool validate(std::string* error) const;
};

// A closed span of scanner time.
struct TimeSpan {
  double begin_s = 0.0;
  double end_s = 0.0;
};

// A target matched to a fitted centre: index into the targets, centre in the coarse frame.
struct MatchedTarget {
  std::size_t target = 0;
  Vec3 centre_coarse = Vec3::Zero();
};

// The windows of every target, merged, in time order, in scanner time
// (t_scanner = t_survey - scanner_time_offset_s, SPEC 2). `matched` must not be
// empty; `fallback` is the alignment used when the neighbours of a target lie within
// a metre of each other (no rotation to fit from them).
std::vector<TimeSpan> plan_target_windows(const Trajectory& coarse, double scanner_time_offset_s,
                                          const std::vector<Target>& targets, const std::vector<MatchedTarget>& matched,
                                          const HorizontalRigid& fallback, const TargetWindowOptions& options);

// The one ordered pair of targets that fits two centres (coarse frame, in time order)
// with the dead reckoning's heading taken as right (TargetWindowOptions::
// pair_max_rotation_deg): its horizontal distance within match.pair_tolerance_m +
// match.pair_tolerance_rel x the centres', its height difference within the same, the
// rotation about Up taking the centres' direction onto its own within the angle.
// Nothing when no pair or several fit, or the centres lie less than
// match.min_pair_distance_m apart.
std::optional<std::array<std::size_t, 2>> pair_with_heading(const std::vector<Target>& targets,
                                                            const Vec3& first_coarse, const Vec3& second_coarse,
                                                            const MatchOptions& match,
                                                            const TargetWindowOptions& options);

// Merges overlapping or touching spans (sorted by begin on return).
std::vector<TimeSpan> merge_spans(std::vector<TimeSpan> spans);

// Whether every span of `needed` lies inside one span of `read` (both merged).
bool spans_cover(const std::vector<TimeSpan>& read, const std::vector<TimeSpan>& needed);

}  // namespace tmls::scan
