#include "tmls/io/trajectory_sbet.hpp"

#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "tmls/core/angles.hpp"
#include "tmls/io/atomic_file.hpp"

static_assert(std::endian::native == std::endian::little, "SBET output assumes a little-endian host");

namespace tmls {
namespace {

constexpr double kRefreshFactorsM = 10.0;

// Axis rotation vector of a small rotation matrix R = exp([w]x) (first order).
Vec3 small_rotation(const Mat3& R) {
  return 0.5 * Vec3(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
}

}  // namespace

void write_trajectory_sbet(const std::filesystem::path& path, const Trajectory& trajectory, const Crs& crs) {
  TrajectoryView view(trajectory);
  write_trajectory_sbet(path, view, crs);
}

void write_trajectory_sbet(const std::filesystem::path& path, TrajectorySource& source, const Crs& crs) {
  AtomicFile file(path);
  // Body (x forward, y left, z up; SPEC 1) into SBET body axes (x forward, y right, z down).
  const Vec3 flip(1.0, -1.0, -1.0);
  GridFactors factors;
  Vec3 factors_at = Vec3::Constant(std::numeric_limits<double>::infinity());
  std::vector<double> buffer;
  buffer.reserve(kSbetFields * 4096);
  // Epochs k-1, k and k+1 (the one-sided neighbour at the ends is k itself).
  TrajectoryEpoch before, here, after;
  bool has_here = source.next(here), has_before = false;
  while (has_here) {
    const bool has_after = source.next(after);
    const TrajectoryEpoch& ea = has_before ? before : here;
    const TrajectoryEpoch& eb = has_after ? after : here;
    const Vec3& p = here.position_nav;
    if ((p - factors_at).head<2>().norm() > kRefreshFactorsM) {
      factors = crs.factors_at(p.x(), p.y());
      factors_at = p;
    }
    // Central differences (one-sided at the ends).
    Vec3 v_grid = Vec3::Zero(), accel_nav = Vec3::Zero(), rate_body = Vec3::Zero();
    const Mat3 R_k = R_nav_from_attitude(here.attitude);
    if (has_before || has_after) {
      const double dt = eb.time_s - ea.time_s;
      v_grid = (eb.position_nav - ea.position_nav) / dt;
      const Mat3 R_a = R_nav_from_attitude(ea.attitude), R_b = R_nav_from_attitude(eb.attitude);
      rate_body = small_rotation(R_k.transpose() * R_b * (R_k.transpose() * R_a).transpose()) / dt;
      if (has_before && has_after) {
        const double h0 = here.time_s - ea.time_s, h1 = eb.time_s - here.time_s;
        accel_nav = 2.0 * ((eb.position_nav - p) / h1 - (p - ea.position_nav) / h0) / (h0 + h1);
      }
    }
    // Grid into true (local level): turned by the convergence, horizontal lengths
    // divided by the scale.
    const Mat3 R_true_grid = rot_z(-factors.convergence_rad);  // clockwise by gamma seen from Up
    const Vec3 unscale(1.0 / factors.scale_factor, 1.0 / factors.scale_factor, 1.0);
    const Vec3 v_true = R_true_grid * v_grid.cwiseProduct(unscale);
    const Mat3 R_body_nav = R_k.transpose();
    // The body axes are in the grid frame: their accelerations need the scale only.
    const Vec3 accel_body = R_body_nav * accel_nav.cwiseProduct(unscale);
    const GeographicPoint g = crs.to_geographic(p.x(), p.y());
    const Attitude& att = here.attitude;
    std::array<double, kSbetFields> r{};
    r[sbet::kTime] = here.time_s;
    r[sbet::kLatitude] = g.latitude_rad;
    r[sbet::kLongitude] = g.longitude_rad;
    r[sbet::kAltitude] = p.z();
    r[sbet::kVelocityX] = v_true.x();
    r[sbet::kVelocityY] = v_true.y();
    r[sbet::kVelocityZ] = v_true.z();
    r[sbet::kRoll] = att.roll;
    r[sbet::kPitch] = att.pitch;
    r[sbet::kHeading] = wrap_two_pi(att.heading + factors.convergence_rad);  // true = grid + gamma (SPEC 1)
    r[sbet::kWander] = 0.0;
    for (int i = 0; i < 3; ++i) {
      r[sbet::kAccelX + i] = flip[i] * accel_body[i];
      r[sbet::kRateX + i] = flip[i] * rate_body[i];
    }
    buffer.insert(buffer.end(), r.begin(), r.end());
    if (buffer.size() >= kSbetFields * 4096) {
      file.write(buffer.data(), buffer.size() * sizeof(double));
      buffer.clear();
    }
    before = here;
    has_before = true;
    here = after;
    has_here = has_after;
  }
  if (!buffer.empty()) file.write(buffer.data(), buffer.size() * sizeof(double));
  file.commit();
}

}  // namespace tmls
