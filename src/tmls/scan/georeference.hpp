#pragma once
// The per-point georeferencing kernel (SPEC 1, Han 2022 eq. 33, docs/pointcloud.md):
//
//   p_nav = r_nav(t) + R_nav_body(t) (lever_arm_body + R_body_scanner p_scanner)
//   t     = t_scanner + scanner_time_offset_s                       (SPEC 2)
//
// written per trajectory epoch k as a scanner pose
//
//   R_nav_scanner_k = R_nav_body_k R_body_scanner,  o_nav_k = r_nav_k + R_nav_body_k lever_arm_body
//
// so that each point costs one interpolation of (R, o) between the two epochs around
// its own time and one 3x3 product. Interpolating R elementwise instead of the angles
// differs from interpolate_pose (angle by angle) by O(d_angle^2 / 8) x range, with
// d_angle the attitude change over one epoch step: under a micrometre for trolley
// motion at IMU rates (tested against georeference_point).
// A Georeferencer is read-only after construction: threads share one, each with its
// own Cursor.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "tmls/core/trajectory.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/survey.hpp"

namespace tmls::scan {

// Pose of the scanner at one instant, plus what the cloud needs besides position.
struct ScannerPose {
  Mat3 R_nav_scanner = Mat3::Identity();
  Vec3 origin_nav = Vec3::Zero();       // scanner origin in n
  Mat3 R_level_scanner = Mat3::Identity();  // scanner into the level track frame (b without roll)
  Vec3 origin_level = Vec3::Zero();     // scanner origin in the level track frame (track centre = 0)
  double chainage_m = 0.0;
};

class Georeferencer {
 public:
  // `trajectory` must outlive the Georeferencer. Without chainage in the trajectory
  // (a reference / truth trajectory) it is computed as the signed 3D path length
  // (SPEC 1) from `start_chainage_m` with `chainage_direction`.
  Georeferencer(const Trajectory& trajectory, const Calibration& calibration, double start_chainage_m = 0.0,
                int chainage_direction = 1);

  // Walking state through time-ordered points: the interval, its two end poses, and
  // their difference d = p1 - p0 element by element, which every point of the interval
  // interpolates with (p0 + w d: the same doubles as p0 + w (p1 - p0) at each point).
  struct Cursor {
    std::size_t interval = static_cast<std::size_t>(-1);
    ScannerPose p0, p1, d;
    double t0 = 0.0, t1 = 0.0, inv_dt = 0.0;  // the interval [t0, t1)
  };

  // Pose of the scanner at scanner time `t_scanner` (offset applied here). Outside
  // the trajectory span: the end epoch (as interpolate_pose).
  ScannerPose pose_at(double t_scanner, Cursor& cursor) const;
  ScannerPose pose_at(double t_scanner) const {
    Cursor c;
    return pose_at(t_scanner, c);
  }

  // One point: p_nav, and the chainage of the trolley at the point's time.
  Vec3 to_nav(double t_scanner, const Vec3& p_scanner, Cursor& cursor, double* chainage_m = nullptr) const;

  // In place over a block of LAS points (scanner frame, scanner time) -> n frame,
  // survey time, chainage_m set. `unrolled` (optional, same size): the unrolled
  // coordinates (x = chainage + along-track offset, y = left, z = up in the level
  // track frame). Returns the number of points whose time lies outside the trajectory.
  std::size_t transform(std::span<LasPoint> points, Cursor& cursor, std::span<Vec3> unrolled = {}) const;
  // Consecutive points of one tile (scan::tile_index of their chainage): those from the
  // previous run's end (0 for the first run) up to `end`.
  struct TileRun {
    std::int64_t index = 0;
    std::size_t end = 0;
  };
  // What transform() gives besides the placed points; each part optional.
  struct TransformOptions {
    std::span<Vec3> unrolled;                   // as above (same size as the points)
    double tile_length_m = 0.0;                 // with tile_runs: the tiles' length
    std::vector<TileRun>* tile_runs = nullptr;  // replaced by the points' runs of one tile, each
                                                // as long as it can be (adjacent runs differ)
    bool drop_outside = false;                  // drop the points outside the trajectory's time span
  };
  struct TransformResult {
    std::size_t outside = 0;  // points outside the trajectory's time span (dropped or not)
    std::size_t kept = 0;     // the placed points, in order, are points[0, kept) (and
                              // their unrolled coordinates unrolled[0, kept))
  };
  // The same, with the tile of each point found once for the points of an interval
  // whose chainage lies in one tile at both ends (the interpolated chainage is
  // monotonic in the weight), and the points outside dropped where they are met.
  TransformResult transform(std::span<LasPoint> points, Cursor& cursor, const TransformOptions& options) const;

  double time_offset_s() const { return time_offset_s_; }
  double start_time_scanner_s() const;  // trajectory span in scanner time
  double end_time_scanner_s() const;
  int chainage_direction() const { return direction_; }

 private:
  ScannerPose epoch_pose(std::size_t k) const;

  const Trajectory& trajectory_;
  Mat3 R_body_scanner_;
  Vec3 lever_arm_body_;
  double time_offset_s_;
  int direction_;
  std::vector<double> own_chainage_m_;   // used when the trajectory has none
  const std::vector<double>* chainage_m_ = nullptr;
};

// Signed 3D path length of the track centre (SPEC 1): each step counts positive when
// it goes along the body's forward axis, negative when backing up; times direction,
// plus start.
std::vector<double> path_chainage(const Trajectory& trajectory, double start_chainage_m, int chainage_direction);

}  // namespace tmls::scan
