#pragma once
// The circular shield tunnel around the alignment: axis
// `axis_height_m` above the track centre (along n up), a flat track bed, ring joints,
// and the wall targets; rings deformed into ellipses and local intrusions over chainage
// ranges (known truth for the section analysis). Ray casting for the profile scanner.
#include <functional>
#include <vector>

#include "tmls/sim/motion.hpp"

namespace tmls::sim {

// The tunnel cross-section at axis arc length s: origin on the axis, t = alignment
// tangent, left = horizontal left (up_n x t normalised), up = t x left.
struct TunnelFrame {
  double s = 0.0;
  Vec3 axis_nav = Vec3::Zero();
  Vec3 tangent = Vec3::UnitY();
  Vec3 left = -Vec3::UnitX();
  Vec3 up = Vec3::UnitZ();
  // d tangent / ds in (left, up) components, 1/m: the axis bends by 0.5 k u^2 at u along.
  double curvature_left = 0.0, curvature_up = 0.0;
  // d up / ds . left, 1/m: with left kept horizontal, the cross-section rolls along a
  // curve on a grade (about sin(pitch) / R), which tilts the track bed at u along.
  double twist = 0.0;
  // n vector into (along, left, up) components.
  Vec3 to_local(const Vec3& v_nav) const { return {tangent.dot(v_nav), left.dot(v_nav), up.dot(v_nav)}; }
};

enum class Surface : unsigned char { None, Wall, Joint, Bed, Target };

struct RayHit {
  Surface surface = Surface::None;
  double range_m = 0.0;
  double cos_incidence = 1.0;
  Vec3 point_nav = Vec3::Zero();
};

// A target on the wall, exact (truth).
struct WallTarget {
  TargetPlacement placement;
  double s = 0.0;               // alignment arc length of its cross-section
  Vec3 centre_nav = Vec3::Zero();
};

class Tunnel {
 public:
  // `chainage_of_s` places the deformations and intrusions (given in chainage); none =
  // chainage is s.
  Tunnel(const TunnelConfig& config, const Alignment& alignment, std::function<double(double)> chainage_of_s = {});
  TunnelFrame frame(double s) const;
  // The wall of the cross-section at s: (v, w)^T M (v, w) = 1 in (left, up) about the
  // axis (M = I / R^2 for the round ring), and the deformation's semi-axes.
  Eigen::Matrix2d wall_matrix(double s, double grow_m = 0.0) const;
  // The intrusion over the cross-section at s and angle (from left, ccw), or nullptr.
  const Intrusion* intrusion_at(double s, double angle_rad) const;
  WallTarget place_target(const TargetPlacement& placement, double s) const;
  // The first surface hit by the ray origin + range * direction (direction unit, n
  // frame). `frame` is the cross-section near the hit (within a few cm): the axis is
  // taken as a parabola there (straight, then bent by 0.5 k u^2 at the first hit's u),
  // error below 1e-6 m for radii >= 300 m and u below 0.2 m. `targets` are
  // tested for a hit inside their disc.
  RayHit cast(const TunnelFrame& frame, const Vec3& origin_nav, const Vec3& direction_nav,
              const std::vector<const WallTarget*>& targets, double target_radius_m) const;
  const TunnelConfig& config() const { return config_; }

 private:
  TunnelConfig config_;
  const Alignment& alignment_;
  std::function<double(double)> chainage_of_s_;
  double chainage(double s) const { return chainage_of_s_ ? chainage_of_s_(s) : s; }
};

}  // namespace tmls::sim
