#include "tmls/sim/tunnel.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "tmls/core/error.hpp"

namespace tmls::sim {

Tunnel::Tunnel(const TunnelConfig& config, const Alignment& alignment, std::function<double(double)> chainage_of_s)
    : config_(config), alignment_(alignment), chainage_of_s_(std::move(chainage_of_s)) {
  for (const RingDeformation& d : config.deformations) {
    if (!(d.to_chainage_m > d.from_chainage_m)) throw InputError("tunnel: a deformation's to_chainage_m must be after from_chainage_m");
    if (!(std::abs(d.amplitude_m) < 0.2 * config.inner_radius_m)) throw InputError("tunnel: a deformation's amplitude must be below 0.2 R");
  }
  for (const Intrusion& i : config.intrusions) {
    if (!(i.to_chainage_m > i.from_chainage_m)) throw InputError("tunnel: an intrusion's to_chainage_m must be after from_chainage_m");
    if (!(i.to_angle_rad > i.from_angle_rad)) throw InputError("tunnel: an intrusion's to_angle_deg must be after from_angle_deg");
    if (!(i.depth_m > 0.0 && i.depth_m < 0.5 * config.inner_radius_m)) throw InputError("tunnel: an intrusion's depth_m must be in (0, R/2)");
  }
  if (!(config.inner_radius_m > 0.5)) throw InputError("tunnel: inner_radius_m must be > 0.5");
  const double bed_w = -(config.axis_height_m + config.bed_depth_m);
  if (!(std::abs(bed_w) < config.inner_radius_m)) {
    throw InputError("tunnel: the track bed (axis_height_m + bed_depth_m) must lie inside the tunnel");
  }
}

TunnelFrame Tunnel::frame(double s) const {
  TunnelFrame f;
  f.s = s;
  f.axis_nav = alignment_.position(s) + Vec3(0.0, 0.0, config_.axis_height_m);
  f.tangent = alignment_.tangent(s);
  f.left = Vec3::UnitZ().cross(f.tangent).normalized();
  f.up = f.tangent.cross(f.left);
  constexpr double h = 0.5;
  const Vec3 t_ahead = alignment_.tangent(s + h), t_behind = alignment_.tangent(s - h);
  const Vec3 k = (t_ahead - t_behind) / (2.0 * h);
  f.curvature_left = k.dot(f.left);
  f.curvature_up = k.dot(f.up);
  auto up_of = [](const Vec3& t) { return Vec3(t.cross(Vec3::UnitZ().cross(t).normalized())); };
  f.twist = ((up_of(t_ahead) - up_of(t_behind)) / (2.0 * h)).dot(f.left);
  return f;
}

Eigen::Matrix2d Tunnel::wall_matrix(double s, double grow_m) const {
  double a = config_.inner_radius_m + grow_m, b = a, angle = 0.0;
  const double c = chainage(s);
  for (const RingDeformation& d : config_.deformations) {
    if (c >= std::min(d.from_chainage_m, d.to_chainage_m) && c <= std::max(d.from_chainage_m, d.to_chainage_m)) {
      a += d.amplitude_m;
      b -= d.amplitude_m;
      angle = d.axis_angle_rad;
      break;
    }
  }
  // M = R(angle) diag(1/a^2, 1/b^2) R(angle)^T in (left, up).
  const double ca = std::cos(angle), sa = std::sin(angle);
  Eigen::Matrix2d Rot;
  Rot << ca, -sa, sa, ca;
  return Rot * Eigen::Vector2d(1.0 / (a * a), 1.0 / (b * b)).asDiagonal() * Rot.transpose();
}

const Intrusion* Tunnel::intrusion_at(double s, double angle_rad) const {
  if (config_.intrusions.empty()) return nullptr;
  const double c = chainage(s);
  double a = std::fmod(angle_rad, 2.0 * std::numbers::pi);
  if (a < 0.0) a += 2.0 * std::numbers::pi;
  for (const Intrusion& i : config_.intrusions) {
    if (c < std::min(i.from_chainage_m, i.to_chainage_m) || c > std::max(i.from_chainage_m, i.to_chainage_m)) continue;
    for (double k : {-2.0 * std::numbers::pi, 0.0, 2.0 * std::numbers::pi}) {
      if (a + k >= i.from_angle_rad && a + k <= i.to_angle_rad) return &i;
    }
  }
  return nullptr;
}

WallTarget Tunnel::place_target(const TargetPlacement& placement, double s) const {
  const TunnelFrame f = frame(s);
  const double w = placement.height_m - config_.axis_height_m;
  const double R = config_.inner_radius_m;
  if (std::abs(w) >= R - 0.1) throw InputError("target " + placement.id + ": height_m is not on the wall");
  const double v = std::sqrt(R * R - w * w) * (placement.side == TargetSide::Left ? 1.0 : -1.0);
  WallTarget t;
  t.placement = placement;
  t.s = s;
  t.centre_nav = f.axis_nav + v * f.left + w * f.up;
  return t;
}

RayHit Tunnel::cast(const TunnelFrame& f, const Vec3& origin_nav, const Vec3& direction_nav,
                    const std::vector<const WallTarget*>& targets, double target_radius_m) const {
  const Vec3 o_straight = f.to_local(origin_nav - f.axis_nav);
  Vec3 o = o_straight;
  const Vec3 d = f.to_local(direction_nav);
  RayHit hit;
  // Cylinder q^T M q = 1, q = (v, w), around the (locally straight) axis: M = I / R^2
  // for a round ring, an ellipse where deformed; the origin is inside.
  const Eigen::Matrix2d M_wall = wall_matrix(f.s);
  auto elliptic = [&](const Eigen::Matrix2d& M) {
    const Eigen::Vector2d oq(o.y(), o.z()), dq(d.y(), d.z());
    const double a = dq.dot(M * dq);
    const double b = dq.dot(M * oq);
    const double c = oq.dot(M * oq) - 1.0;
    if (a < 1e-12) return std::numeric_limits<double>::infinity();
    return (-b + std::sqrt(b * b - a * c)) / a;
  };
  auto cylinder = [&](double R) {
    return elliptic(R == config_.inner_radius_m ? M_wall : wall_matrix(f.s, R - config_.inner_radius_m));
  };
  double range = cylinder(config_.inner_radius_m);
  if (std::isfinite(range)) {
    // The axis bends by 0.5 k u^2 at u along the frame: move the origin the other way
    // (the cross-section tilts by k u, a second-order change of the distance).
    const double u = o.x() + range * d.x();
    o.y() -= 0.5 * f.curvature_left * u * u;
    o.z() -= 0.5 * f.curvature_up * u * u;
    range = cylinder(config_.inner_radius_m);
  }
  hit.surface = Surface::Wall;
  bool intruded = false;
  if (!config_.intrusions.empty() && std::isfinite(range)) {
    // The intrusion's face: the wall moved in radially by depth_m (its sides are not
    // modelled: a beam that would hit one passes to the face or the wall).
    const Intrusion* hit_here = nullptr;
    for (const Intrusion& in : config_.intrusions) {
      const double r_in = elliptic(wall_matrix(f.s, -in.depth_m));
      if (!std::isfinite(r_in)) continue;
      const Vec3 q = o + r_in * d;
      if (intrusion_at(f.s + q.x(), std::atan2(q.z(), q.y())) == &in && r_in < range) {
        range = r_in;
        hit_here = &in;
      }
    }
    intruded = hit_here != nullptr;
  }
  if (!intruded && config_.ring_length_m > 0.0 && std::isfinite(range)) {
    const double along = f.s + o.x() + range * d.x();
    const double phase = along / config_.ring_length_m;
    const double from_joint = std::abs(phase - std::round(phase)) * config_.ring_length_m;
    if (from_joint < 0.5 * config_.joint_width_m) {
      range = cylinder(config_.inner_radius_m + config_.joint_depth_m);
      hit.surface = Surface::Joint;
    }
  }
  const double bed_w = -(config_.axis_height_m + config_.bed_depth_m);
  if (d.z() < 0.0) {
    // The bed follows the axis too: at u along it is bent by 0.5 k_up u^2 and rolled by
    // twist u, so (w - 0.5 k_up u^2) + twist u v = bed_w, solved once from the straight hit.
    const Vec3& os = o_straight;
    const double range0 = (bed_w - os.z()) / d.z();
    const double u = os.x() + range0 * d.x(), v = os.y() + range0 * d.y();
    const double range_bed = (bed_w + 0.5 * f.curvature_up * u * u - f.twist * u * v - os.z()) / d.z();
    if (range_bed > 0.0 && range_bed < range) {
      range = range_bed;
      hit.surface = Surface::Bed;
    }
  }
  if (!std::isfinite(range)) {
    hit.surface = Surface::None;
    return hit;
  }
  hit.range_m = range;
  hit.point_nav = origin_nav + range * direction_nav;
  if (hit.surface == Surface::Bed) {
    hit.cos_incidence = std::abs(d.z());
  } else {
    const Vec3 p = o + range * d;
    hit.cos_incidence = std::abs(d.y() * p.y() + d.z() * p.z()) / std::hypot(p.y(), p.z());
    if (hit.surface == Surface::Wall) {
      const double r2 = target_radius_m * target_radius_m;
      for (const WallTarget* t : targets) {
        if ((hit.point_nav - t->centre_nav).squaredNorm() < r2) {
          hit.surface = Surface::Target;
          break;
        }
      }
    }
  }
  return hit;
}

}  // namespace tmls::sim
