#include "tmls/core/trajectory_stream.hpp"

#include <algorithm>
#include <stdexcept>

namespace tmls {

void TrajectoryCollector::start(const TrajectoryLayout& layout, std::size_t size_hint) {
  layout_ = layout;
  if (size_hint > 0) {
    trajectory_.time_s.reserve(size_hint);
    trajectory_.position_nav.reserve(size_hint);
    trajectory_.attitude.reserve(size_hint);
    if (layout.chainage) trajectory_.chainage_m.reserve(size_hint);
    if (layout.sigma) trajectory_.sigma_nav.reserve(size_hint);
  }
}

void TrajectoryCollector::push(const TrajectoryEpoch& e) {
  trajectory_.time_s.push_back(e.time_s);
  if (layout_.chainage) trajectory_.chainage_m.push_back(e.chainage_m);
  trajectory_.position_nav.push_back(e.position_nav);
  trajectory_.attitude.push_back(e.attitude);
  if (layout_.sigma) trajectory_.sigma_nav.push_back(e.sigma_nav);
}

TrajectoryView::TrajectoryView(const Trajectory& trajectory, std::size_t decimation)
    : trajectory_(trajectory), decimation_(std::max<std::size_t>(1, decimation)) {
  const std::size_t n = trajectory.size();
  if (trajectory.position_nav.size() != n || trajectory.attitude.size() != n ||
      (trajectory.has_chainage() && trajectory.chainage_m.size() != n) ||
      (trajectory.has_sigma() && trajectory.sigma_nav.size() != n)) {
    throw std::invalid_argument("TrajectoryView: trajectory arrays of different lengths");
  }
  rows_ = n == 0 ? 0 : (n - 1) / decimation_ + 1 + ((n - 1) % decimation_ != 0 ? 1 : 0);
}

TrajectoryLayout TrajectoryView::layout() const {
  return TrajectoryLayout{trajectory_.has_chainage(), trajectory_.has_sigma()};
}

std::size_t TrajectoryView::read(TrajectoryEpoch* out, std::size_t max) {
  const std::size_t n = std::min(max, rows_ - next_row_);
  for (std::size_t k = 0; k < n; ++k, ++next_row_)
    out[k] = epoch_of(trajectory_, std::min(next_row_ * decimation_, trajectory_.size() - 1));
  return n;
}

TrajectoryEpoch epoch_of(const Trajectory& t, std::size_t i) {
  TrajectoryEpoch e;
  e.time_s = t.time_s[i];
  if (t.has_chainage()) e.chainage_m = t.chainage_m[i];
  e.position_nav = t.position_nav[i];
  e.attitude = t.attitude[i];
  if (t.has_sigma()) e.sigma_nav = t.sigma_nav[i];
  return e;
}

Trajectory collect(TrajectorySource& source) {
  Trajectory t;
  TrajectoryCollector sink(t);
  sink.start(source.layout(), source.size());
  TrajectoryEpoch e;
  while (source.next(e)) sink.push(e);
  return t;
}

}  // namespace tmls
