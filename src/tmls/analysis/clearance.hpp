#pragma once
// Clearance of a section's points from the kinematic envelope rolled with the measured
// cant (docs/analysis.md#clearance). Every point of the section counts (lining or
// not: a cable or an intrusion is what clearance is about), except those below the
// envelope's lowest vertex in the track frame (the track bed and the rails).
#include <limits>
#include <span>
#include <vector>

#include "tmls/analysis/envelope.hpp"

namespace tmls::analysis {

struct ClearanceViolation {
  Vec2 section = Vec2::Zero();   // (across, up)
  Vec2 track = Vec2::Zero();     // (across, above rail), rolled with the cant
  double clearance_m = 0.0;      // < 0: inside the envelope by |clearance|
};

struct SectionClearance {
  std::size_t points = 0;        // points that count (above the envelope's bottom)
  double min_clearance_m = std::numeric_limits<double>::quiet_NaN();
  Vec2 where_section = Vec2::Zero();
  Vec2 where_track = Vec2::Zero();
  std::vector<ClearanceViolation> violations;  // in input order
};

// Signed clearance: distance to the envelope boundary, negative inside.
SectionClearance section_clearance(const SectionFrame& frame, std::span<const Vec2> points_section,
                                   const Envelope& envelope);

}  // namespace tmls::analysis
