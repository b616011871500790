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
// own Cursor. It looks the poses up in a whole trajectory, or in a window of one
// (TrajectoryWindow) that covers the times it is asked for.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "tmls/core/trajectory.hpp"
#include "tmls/core/trajectory_stream.hpp"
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

  // Whether a window's first and last epoch are the whole trajectory's.
  struct WindowEnds {
    bool first = true;
    bool last = true;
  };
  // Over a window of a longer trajectory (TrajectoryWindow::cover): consecutive epochs
  // of it, with their chainage (std::invalid_argument without). The time span that
  // bounds "outside" ends only where the window's end is the trajectory's. Asked for
  // times the window covers, it gives what a Georeferencer over the whole trajectory
  // gives, bit for bit: the same interval, the same two epochs.
  Georeferencer(const Trajectory& window, const Calibration& calibration, int chainage_direction, WindowEnds ends);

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
  // What both constructors share: the trajectory (std::invalid_argument with
  // `empty_message` when it has no epoch), the scanner's mounting and the direction.
  Georeferencer(const Trajectory& trajectory, const Calibration& calibration, int chainage_direction,
                const char* empty_message);
  ScannerPose epoch_pose(std::size_t k) const;

  const Trajectory& trajectory_;
  double inside_from_s_ = 0.0, inside_to_s_ = 0.0;  // survey time: outside before / after (+-inf: not a window's end)
  Mat3 R_body_scanner_;
  Vec3 lever_arm_body_;
  double time_offset_s_;
  int direction_;
  std::vector<double> own_chainage_m_;   // used when the trajectory has none
  const std::vector<double>* chainage_m_ = nullptr;
};

// The epochs of a trajectory stream (core/trajectory_stream.hpp), read once in time
// order and handed out as windows for a Georeferencer, so that the point stage holds
// the epochs around its batches instead of the whole trajectory (docs/architecture.md
// "Memory"). The window of the survey times [t_min, t_max] runs from the epoch that
// find_interval gives for t_min to the first epoch after t_max (or the last): every
// time between them falls in the interval it falls in on the whole trajectory. The
// epochs before t_max's interval are let go, so a window may not begin before the
// previous window's t_max's interval: cover() says when it would (the times went back).
class TrajectoryWindow {
 public:
  // The chainage: the stream's, or else path_chainage()'s from `start_chainage_m` with
  // `chainage_direction`, summed as the epochs are read. The source must hold at least
  // one epoch (std::invalid_argument) and outlive the window.
  TrajectoryWindow(TrajectorySource& source, double start_chainage_m, int chainage_direction);

  // The window of [t_min, t_max] (t_min <= t_max, neither NaN) into `window` (time,
  // chainage, position and attitude replaced; no sigma) and `ends`; false, and nothing
  // changed, when it would begin before the epochs still held.
  bool cover(double t_min, double t_max, Trajectory& window, Georeferencer::WindowEnds& ends);

  std::size_t size() const { return size_; }           // epochs in the whole stream
  std::size_t held() const { return held_.size() - begin_; }  // epochs held now

 private:
  void read_block();
  TrajectorySource& source_;
  std::size_t size_;
  bool own_chainage_;
  double start_chainage_m_;
  int direction_;
  double path_m_ = 0.0;  // path_chainage's running sum
  Vec3 previous_position_nav_ = Vec3::Zero();
  std::vector<TrajectoryEpoch> held_;  // held_[begin_ + k] is epoch first_index_ + k
  std::size_t begin_ = 0;
  std::size_t first_index_ = 0;
  std::size_t read_ = 0;  // epochs read from the source
  std::vector<TrajectoryEpoch> block_;
};

// Signed 3D path length of the track centre (SPEC 1): each step counts positive when
// it goes along the body's forward axis, negative when backing up; times direction,
// plus start.
std::vector<double> path_chainage(const Trajectory& trajectory, double start_chainage_m, int chainage_direction);

}  // namespace tmls::scan
