#include "tmls/core/pose_cursor.hpp"

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace tmls {

PoseCursor::PoseCursor(TrajectorySource& source)
    : source_(source), chainage_(source.layout().chainage), last_query_s_(-std::numeric_limits<double>::infinity()) {
  if (!source_.next(first_)) throw std::invalid_argument("PoseCursor: the trajectory has no epoch");
  a_ = first_;
  has_b_ = source_.next(b_);
  ended_ = !has_b_;
}

void PoseCursor::advance_to(double t) {
  if (t < last_query_s_) throw std::logic_error("PoseCursor: the times must not decrease");
  last_query_s_ = t;
  while (!ended_ && b_.time_s <= t) {
    TrajectoryEpoch next;
    if (!source_.next(next)) {
      ended_ = true;
      break;
    }
    a_ = b_;
    b_ = next;
  }
}

bool PoseCursor::within(double t) {
  if (t < first_.time_s) return false;
  advance_to(t);
  return !ended_ || t <= (has_b_ ? b_.time_s : first_.time_s);
}

Pose PoseCursor::at(double t) {
  // interpolate_pose: the first epoch at or before its time, the last at or after its
  // time, else between the epochs i and i+1 with time_s[i] <= t < time_s[i+1].
  if (!has_b_ || t <= first_.time_s) {
    if (t < last_query_s_) throw std::logic_error("PoseCursor: the times must not decrease");
    last_query_s_ = t;
    return pose_at_epoch(t, first_.chainage_m, first_.position_nav, first_.attitude, chainage_);
  }
  advance_to(t);
  if (ended_ && b_.time_s <= t) return pose_at_epoch(t, b_.chainage_m, b_.position_nav, b_.attitude, chainage_);
  return pose_between(t, a_.time_s, b_.time_s, a_.chainage_m, b_.chainage_m, a_.position_nav, b_.position_nav,
                      a_.attitude, b_.attitude, chainage_);
}

std::vector<Pose> poses_at(TrajectorySource& source, const std::vector<double>& time_s) {
  std::vector<std::size_t> order(time_s.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return time_s[a] < time_s[b]; });
  std::vector<Pose> out(time_s.size());
  if (time_s.empty()) return out;
  PoseCursor cursor(source);
  for (std::size_t k : order) out[k] = cursor.at(time_s[k]);
  return out;
}

}  // namespace tmls
