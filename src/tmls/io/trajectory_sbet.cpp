#include "tmls/io/trajectory_sbet.hpp"

#include <array>
#include <bit>
#include <cmath>
#include <cstring>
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

void write_trajectory_sbet(const std::filesystem::path& path, const Trajectory& tr, const Crs& crs) {
  AtomicFile file(path);
  const std::size_t n = tr.size();
  // Body (x forward, y left, z up; SPEC 1) into SBET body axes (x forward, y right, z down).
  const Vec3 flip(1.0, -1.0, -1.0);
  GridFactors factors;
  Vec3 factors_at = Vec3::Constant(std::numeric_limits<double>::infinity());
  std::vector<double> buffer;
  buffer.reserve(kSbetFields * 4096);
  auto R_of = [&](std::size_t k) { return R_nav_from_attitude(tr.attitude[k]); };
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3& p = tr.position_nav[k];
    if ((p - factors_at).head<2>().norm() > kRefreshFactorsM) {
      factors = crs.factors_at(p.x(), p.y());
      factors_at = p;
    }
    // Neighbours for the central differences (one-sided at the ends).
    const std::size_t a = k > 0 ? k - 1 : k, b = k + 1 < n ? k + 1 : k;
    Vec3 v_grid = Vec3::Zero(), accel_nav = Vec3::Zero(), rate_body = Vec3::Zero();
    if (b > a) {
      const double dt = tr.time_s[b] - tr.time_s[a];
      v_grid = (tr.position_nav[b] - tr.position_nav[a]) / dt;
      rate_body = small_rotation(R_of(k).transpose() * R_of(b) * (R_of(k).transpose() * R_of(a)).transpose()) / dt;
      if (k > 0 && k + 1 < n) {
        const double h0 = tr.time_s[k] - tr.time_s[a], h1 = tr.time_s[b] - tr.time_s[k];
        accel_nav = 2.0 * ((tr.position_nav[b] - p) / h1 - (p - tr.position_nav[a]) / h0) / (h0 + h1);
      }
    }
    // Grid into true (local level): turned by the convergence, horizontal lengths
    // divided by the scale.
    const Mat3 R_true_grid = rot_z(-factors.convergence_rad);  // clockwise by gamma seen from Up
    const Vec3 unscale(1.0 / factors.scale_factor, 1.0 / factors.scale_factor, 1.0);
    const Vec3 v_true = R_true_grid * v_grid.cwiseProduct(unscale);
    const Mat3 R_body_nav = R_of(k).transpose();
    // The body axes are in the grid frame: their accelerations need the scale only.
    const Vec3 accel_body = R_body_nav * accel_nav.cwiseProduct(unscale);
    const GeographicPoint g = crs.to_geographic(p.x(), p.y());
    const Attitude& att = tr.attitude[k];
    std::array<double, kSbetFields> r{};
    r[sbet::kTime] = tr.time_s[k];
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
  }
  if (!buffer.empty()) file.write(buffer.data(), buffer.size() * sizeof(double));
  file.commit();
}

}  // namespace tmls
