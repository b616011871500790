#pragma once
// Matching found target centres to the ids of targets.csv (
// docs/pointcloud.md "Matching"). The scan carries no ids, and the coarse (dead
// reckoning) trajectory that places the centres may start at an arbitrary origin and
// heading, and drifts. So:
//   1. hypotheses of a horizontal rigid transform (rotation about Up + a 3D shift)
//      from pairs of centres close in the sequence along the track, paired with
//      target pairs of the same horizontal distance and height difference; plus the
//      identity (a coarse trajectory already in control coordinates);
//   2. the best few by inliers near their seed are each grown along the sequence,
//      forward and backward, every centre matched with a transform fitted to the
//      last matched neighbours (so drift is followed);
//   3. the grown solution with most matches wins (then the smaller mean distance,
//      then the smaller rotation: the INS heading is normally nearly right).
// A centre matches a target when it lies within `gate_m` of it, unambiguously
// (the second nearest at least gate/2 farther). Two centres on one target within
// `same_crossing_s`: the nearer one keeps it.
#include <cmath>
#include <vector>

#include "tmls/core/rotation.hpp"
#include "tmls/io/sensor_data.hpp"

namespace tmls::scan {

struct MatchOptions {
  double gate_m = 0.5;            // horizontal and vertical match radius after alignment
  double pair_tolerance_m = 0.2;  // + pair_tolerance_rel * distance: pair-distance agreement
  double pair_tolerance_rel = 0.01;
  double min_pair_distance_m = 1.0;
  int pair_window = 4;            // centres i, i+1..i+pair_window form hypotheses
  int score_window = 20;          // hypotheses scored on centres within this many of their seed
  int local_neighbours = 4;       // matched neighbours in a local transform
  int hypotheses_grown = 6;
  double same_crossing_s = 10.0;
};

// p_control = R_z(rotation) p_coarse + translation (rotation counter-clockwise seen from Up).
struct HorizontalRigid {
  double rotation_rad = 0.0;
  Vec3 translation = Vec3::Zero();
  Vec3 apply(const Vec3& p) const;
};

// The distance of a and b in plan (east, north), heights ignored.
inline double horizontal_distance(const Vec3& a, const Vec3& b) { return std::hypot(a.x() - b.x(), a.y() - b.y()); }

// The transform taking points a onto b (a rotation about Up and a 3D shift), least
// squares (2D Kabsch on the centred horizontal parts, the mean height difference).
// One pair: the shift alone.
HorizontalRigid fit_horizontal(const std::vector<Vec3>& a, const std::vector<Vec3>& b);

struct MatchResult {
  std::vector<int> target_of;     // per centre: index into targets, -1 = none
  std::vector<double> distance_m; // per centre: distance to its target after alignment (NaN: none)
  HorizontalRigid seed;           // the alignment the winning solution started from
  int matched = 0;
};

// centres: in the coarse trajectory's frame, in time order (times parallel).
MatchResult match_targets(const std::vector<Vec3>& centres_coarse, const std::vector<double>& times_s,
                          const std::vector<Target>& targets, const MatchOptions& options = {});

}  // namespace tmls::scan
