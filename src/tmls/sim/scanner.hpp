#pragma once
// The Z+F 5016 class profile scanner: the beam turns in the s-frame
// y-z plane, every point at its own time, points in the scanner frame (SPEC 1, 2).
//
//   beam direction in s at scan angle a: d_s = (0, -sin a, -cos a)
//   (a = 0 straight down, positive toward -y; a profile begins at a = -180 deg,
//   straight up, where the angle wraps round; the 360 - FOV gap is centred on a = 0)
//   profile k of scan point j: scanner time = scan_begin + k / rate + j / (rate N)
//
// Poses: the true pose is evaluated on a grid of `pose_interval_s` and interpolated
// linearly in between (that is how any reader interpolates truth/trajectory.csv).
#include <cstdint>
#include <vector>

#include "tmls/io/las.hpp"
#include "tmls/sim/sensors.hpp"

namespace tmls::sim {

class ScanSimulator {
 public:
  ScanSimulator(const ScenarioConfig& config, const TruthModel& truth, const Tunnel& tunnel,
                const std::vector<MeasuredTarget>& targets, Span scan_span_survey_time);

  std::uint64_t profile_count() const { return profiles_; }
  // Valid beam positions per profile (inside the field of view).
  std::uint64_t beams_per_profile() const { return beams_.size(); }
  // Appends the points of profiles [first, first + count) to `out` (thread safe).
  void simulate(std::uint64_t first_profile, std::uint64_t count, std::vector<LasPoint>& out) const;
  double scan_begin_scanner_time() const { return scan_begin_scanner_s_; }
  double point_interval_s() const { return point_dt_; }

  // A ray from the true pose at survey time t, for tests: the exact hit (before noise).
  RayHit cast_true(double t_survey, double scan_angle_rad) const;

 private:
  struct Beam {
    int index = 0;            // position in the profile (time order)
    double angle_rad = 0.0;   // scan angle
    Vec3 direction_scanner = Vec3::Zero();
    Vec3 direction_rate = Vec3::Zero();  // d direction / d angle, for the angle noise
  };
  const ScenarioConfig& config_;
  const TruthModel& truth_;
  const Tunnel& tunnel_;
  std::vector<const WallTarget*> targets_;  // sorted by s
  std::vector<Beam> beams_;
  Mat3 R_body_scanner_;
  double scan_begin_scanner_s_ = 0.0;
  double profile_dt_ = 0.0, point_dt_ = 0.0;
  double pose_dt_ = 0.001;
  std::uint64_t profiles_ = 0;
};

// The LAS options of scan.las: scanner-frame coordinates, 0.1 mm, offset 0.
LasWriterOptions scan_writer_options();

// Simulates the scan over `span` (survey time) and writes it to `path`: chunks of
// profiles simulated in parallel (TBB) and written in order, a bounded number in
// flight, so memory stays flat whatever the length. Returns the points written.
std::uint64_t write_scan_las(const ScenarioConfig& config, const TruthModel& truth, const Tunnel& tunnel,
                             const std::vector<MeasuredTarget>& targets, Span span, const std::filesystem::path& path,
                             Feedback& feedback);

}  // namespace tmls::sim
