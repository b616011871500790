#pragma once
// The track centre line: horizontal straights, clothoid spirals and
// arcs, a vertical profile of grades with vertical curves, cant on curves.
// Parameterised by the 3D arc length s, so that dr/ds is exactly the forward axis of
// b without vibration (SPEC 1: forward = (sin h cos p, cos h cos p, sin p)).
#include <cstddef>
#include <vector>

#include "tmls/sim/simulator.hpp"

namespace tmls::sim {

struct AlignmentPoint {
  Vec3 position_nav = Vec3::Zero();  // track centre
  double heading = 0.0;              // SPEC 1, radians, [0, 2 pi)
  double pitch = 0.0;                // atan(grade)
  double roll = 0.0;                 // asin(cant / rail_head_distance), SPEC 1 sign
  double curvature = 0.0;            // d heading / ds, 1/m (> 0: curve to the right)
  double grade = 0.0;
  double cant_m = 0.0;               // signed like the roll
  Attitude attitude() const { return {heading, pitch, roll}; }
};

class Alignment {
 public:
  // Validates the metro limits (InputError naming the element).
  explicit Alignment(const AlignmentConfig& config);

  // s may lie outside [0, length()]: the end elements are extended.
  AlignmentPoint at(double s) const;
  Vec3 position(double s) const;
  double heading(double s) const;
  double length() const { return length_; }
  // Forward axis at s, the unit tangent (SPEC 1).
  Vec3 tangent(double s) const;

 private:
  struct HorizontalSegment {
    double s0 = 0.0, s1 = 0.0;
    double heading0 = 0.0, curvature0 = 0.0, curvature_rate = 0.0;
    double cant0 = 0.0, cant_rate = 0.0;
  };
  struct VerticalSegment {
    double s0 = 0.0, s1 = 0.0;
    double grade0 = 0.0, grade_rate = 0.0;
  };
  struct Node {
    double s = 0.0;
    Vec3 position_nav = Vec3::Zero();
  };
  const HorizontalSegment& horizontal_at(double s) const;
  const VerticalSegment& vertical_at(double s) const;
  double heading_unwrapped(double s) const;
  double grade_at(double s) const;
  Vec3 integrate(double s_from, double s_to) const;  // integral of the tangent, smooth interval

  AlignmentConfig config_;
  std::vector<HorizontalSegment> horizontal_;
  std::vector<VerticalSegment> vertical_;
  std::vector<Node> nodes_;
  double length_ = 0.0;
};

}  // namespace tmls::sim
