#pragma once
// A small synthetic survey for the scan tests, independent of the simulator: a
// straight circular tunnel, a trolley at constant speed along a given heading, a
// profile scanner at lever arm (0, 0, h) with zero boresight, flat retro-reflective
// discs tangent to the wall, and optional distractors. Exact truth: target centres
// in n and in s at their crossing, and every point's noiseless position.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <unistd.h>

#include "tmls/core/angles.hpp"
#include "tmls/core/trajectory.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/survey.hpp"

namespace tmls::scan::testing {

struct WallDisc {
  std::string id;
  double along_m;      // chainage of its centre
  double angle_rad;    // around the tunnel axis: 0 = straight down, positive towards -y (as the scan angle)
  double diameter_m;
  std::uint16_t intensity = 60000;
};

struct SyntheticTunnel {
  double speed_m_s = 1.0;
  double length_m = 6.0;
  double heading_rad = deg_to_rad(30.0);
  Vec3 start_nav = Vec3(1000.0, 2000.0, 50.0);
  double profiles_per_s = 55.0;
  int points_per_profile = 5000;
  double tunnel_radius_m = 2.7;
  double axis_height_m = 1.8;      // tunnel axis above the track centre
  double lever_z_m = 0.9;
  double range_noise_m = 0.001;
  double time_offset_s = 0.25;     // survey = scanner + offset
  double angle_phase = 0.0;        // first beam angle offset, fraction of a step
  std::uint64_t seed = 7;
  std::vector<WallDisc> discs;

  double sweep_step_rad() const { return kTwoPi / points_per_profile; }

  Trajectory trajectory(double rate_hz = 200.0) const {
    Trajectory t;
    const double duration = length_m / speed_m_s;
    const int n = static_cast<int>(std::ceil(duration * rate_hz)) + 1;
    const Mat3 R = R_nav_from_attitude({heading_rad, 0.0, 0.0});
    for (int k = 0; k < n; ++k) {
      const double time = k / rate_hz;
      t.time_s.push_back(time);
      t.chainage_m.push_back(speed_m_s * time);
      t.position_nav.push_back(start_nav + R * Vec3(speed_m_s * time, 0.0, 0.0));
      t.attitude.push_back({heading_rad, 0.0, 0.0});
    }
    return t;
  }

  // Disc centre in b at chainage 0 (the body frame when the trolley is at the start).
  Vec3 disc_centre_body0(const WallDisc& d) const {
    return Vec3(d.along_m, -tunnel_radius_m * std::sin(d.angle_rad),
                axis_height_m - tunnel_radius_m * std::cos(d.angle_rad));
  }
  Vec3 disc_centre_nav(const WallDisc& d) const {
    return start_nav + R_nav_from_attitude({heading_rad, 0.0, 0.0}) * disc_centre_body0(d);
  }
  // SPEC 2 target observation truth: scanner time of the crossing and centre in s.
  double crossing_scanner_time(const WallDisc& d) const { return d.along_m / speed_m_s - time_offset_s; }
  Vec3 disc_centre_scanner(const WallDisc& d) const {
    const Vec3 c = disc_centre_body0(d);
    return Vec3(0.0, c.y(), c.z() - lever_z_m);
  }

  std::vector<Target> targets(TargetRole role = TargetRole::Control) const {
    std::vector<Target> out;
    for (const WallDisc& d : discs) out.push_back({d.id, disc_centre_nav(d), role, 0.002});
    return out;
  }

  // Writes the scan (scanner frame, scanner time, SPEC 2). Returns the point count;
  // `truth_nav` (optional) gets each point's noiseless position in n.
  std::uint64_t write_scan(const std::filesystem::path& path, std::vector<Vec3>* truth_nav = nullptr) const {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> noise(0.0, range_noise_m);
    LasWriterOptions opt;
    opt.offset_given = true;
    LasWriter writer(path, opt);
    const Mat3 R = R_nav_from_attitude({heading_rad, 0.0, 0.0});
    const int profiles = static_cast<int>(std::floor(length_m / speed_m_s * profiles_per_s));
    const double dt_point = 1.0 / (profiles_per_s * points_per_profile);
    std::vector<LasPoint> buffer;
    buffer.reserve(static_cast<std::size_t>(points_per_profile));
    std::uint64_t count = 0;
    for (int p = 0; p < profiles; ++p) {
      buffer.clear();
      for (int k = 0; k < points_per_profile; ++k) {
        const double t_survey = p / profiles_per_s + k * dt_point;
        const double s = speed_m_s * t_survey;  // distance travelled
        const double alpha = -kPi + (k + angle_phase) * sweep_step_rad();
        // SPEC 2 scan angle: 0 = down (-z), positive towards -y.
        const Vec3 dir(0.0, -std::sin(alpha), -std::cos(alpha));
        const Vec3 o(0.0, 0.0, lever_z_m);
        const Vec3 oa(0.0, o.y(), o.z() - axis_height_m);  // relative to the axis
        const double od = oa.dot(dir);
        double range = -od + std::sqrt(od * od - oa.squaredNorm() + tunnel_radius_m * tunnel_radius_m);
        std::uint16_t intensity = 20000;
        for (const WallDisc& d : discs) {
          const Vec3 c = disc_centre_body0(d) - Vec3(s, 0.0, 0.0);  // in b at this instant
          const Vec3 n = -Vec3(0.0, c.y(), c.z() - axis_height_m).normalized();
          const double denom = n.dot(dir);
          if (std::fabs(denom) < 1e-9) continue;
          const double r = n.dot(c - o) / denom;
          if (r <= 0.0 || r > range + 0.01) continue;
          if ((o + r * dir - c).norm() <= 0.5 * d.diameter_m) {
            range = r;
            intensity = d.intensity;
          }
        }
        const Vec3 p_body_true = o + range * dir;
        if (truth_nav) truth_nav->push_back(start_nav + R * (p_body_true + Vec3(s, 0.0, 0.0)));
        const double r_meas = range + noise(rng);
        LasPoint pt;
        const Vec3 p_s = r_meas * dir;
        pt.x = p_s.x();
        pt.y = p_s.y();
        pt.z = p_s.z();
        pt.gps_time = t_survey - time_offset_s;
        pt.intensity = intensity;
        pt.scan_angle_deg = static_cast<float>(rad_to_deg(alpha));
        buffer.push_back(pt);
      }
      writer.write(buffer);
      count += buffer.size();
    }
    writer.close();
    return count;
  }

  SurveyConfig config(const std::filesystem::path& scan_path) const {
    SurveyConfig c;
    c.files.scan = {scan_path};
    c.calibration.scanner_lever_arm_body = Vec3(0.0, 0.0, lever_z_m);
    c.calibration.scanner_time_offset_s = time_offset_s;
    c.targets.diameter_m = discs.empty() ? 0.15 : discs.front().diameter_m;
    c.targets.min_intensity = 50000;
    return c;
  }
};

// A fresh empty folder under the build tree for one test process (ctest -j runs the
// cases of one suite in parallel processes: the pid keeps their files apart).
inline std::filesystem::path test_dir(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::path(TMLS_BINARY_DIR) / "test-output" / "scan" / (name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Every point of a scan file, in file order.
inline std::vector<LasPoint> read_scan(const std::filesystem::path& path) {
  std::vector<LasPoint> all, part;
  LasReader reader(path);
  while (reader.read(part) > 0) all.insert(all.end(), part.begin(), part.end());
  return all;
}

// `points` as a tile-wise export writes them, out of time order: blocks of `block`
// points from the last to the first, alternately into `odd` and `even`.
inline void write_blocks_back_to_front(const std::vector<LasPoint>& points, std::size_t block,
                                       const std::filesystem::path& odd_path,
                                       const std::filesystem::path& even_path) {
  const std::size_t blocks = (points.size() + block - 1) / block;
  LasWriterOptions opt;
  opt.offset_given = true;
  LasWriter odd(odd_path, opt), even(even_path, opt);
  for (std::size_t k = blocks; k-- > 0;) {
    const std::size_t first = k * block, n = std::min(block, points.size() - first);
    (k % 2 ? odd : even).write(std::span(points).subspan(first, n));
  }
  odd.close();
  even.close();
}

}  // namespace tmls::scan::testing
