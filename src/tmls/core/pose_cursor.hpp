#pragma once
// Poses at rising times from a trajectory stream (core/trajectory_stream.hpp) read
// once: the same poses as interpolate_pose (core/trajectory.hpp) on the whole
// trajectory, with two epochs (and the first) held instead of all of them.
#include <cstddef>
#include <vector>

#include "tmls/core/trajectory.hpp"
#include "tmls/core/trajectory_stream.hpp"

namespace tmls {

class PoseCursor {
 public:
  // The source must hold at least one epoch (std::invalid_argument otherwise).
  explicit PoseCursor(TrajectorySource& source);
  // interpolate_pose(trajectory, t); t must not fall below the time of the call before
  // (std::logic_error).
  Pose at(double t);

  // Whether t lies within the trajectory's span (first epoch <= t <= last), read as far
  // as at(t) would read; the same rule on the times as at().
  bool within(double t);
  double first_time_s() const { return first_.time_s; }

 private:
  TrajectorySource& source_;
  bool chainage_ = true;
  TrajectoryEpoch first_, a_, b_;
  bool has_b_ = false;  // b_ follows a_ in the stream
  bool ended_ = false;  // b_ (or first_ without b_) is the last epoch
  // Reads on until b_ is later than t or the last epoch.
  void advance_to(double t);
  double last_query_s_;
};

// interpolate_pose(trajectory, t) at each of `time_s` (in any order), from one pass
// over the source.
std::vector<Pose> poses_at(TrajectorySource& source, const std::vector<double>& time_s);

}  // namespace tmls
