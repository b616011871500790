#include "tmls/analysis/clearance.hpp"

namespace tmls::analysis {

SectionClearance section_clearance(const SectionFrame& frame, std::span<const Vec2> points, const Envelope& envelope) {
  SectionClearance out;
  const double bottom = envelope.min_above_rail_m();
  for (const Vec2& p : points) {
    const Vec2 t = frame.section_to_track(p);
    if (t.y() < bottom) continue;
    ++out.points;
    const bool inside = envelope.contains(t);
    const double d = envelope.boundary_distance(t);
    const double c = inside ? -d : d;
    if (!(out.min_clearance_m <= c)) {
      out.min_clearance_m = c;
      out.where_section = p;
      out.where_track = t;
    }
    if (inside) out.violations.push_back({p, t, c});
  }
  return out;
}

}  // namespace tmls::analysis
