#include "tmls/scan/georeference.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "tmls/scan/cloud.hpp"

namespace tmls::scan {

std::vector<double> path_chainage(const Trajectory& trajectory, double start_chainage_m, int chainage_direction) {
  std::vector<double> chainage(trajectory.size());
  double s = 0.0;
  for (std::size_t k = 0; k < trajectory.size(); ++k) {
    if (k > 0) {
      const Vec3 step = trajectory.position_nav[k] - trajectory.position_nav[k - 1];
      const Vec3 forward = forward_axis(R_nav_from_attitude(trajectory.attitude[k]));
      // SPEC 1: signed, falls while backing up.
      s += step.dot(forward) >= 0.0 ? step.norm() : -step.norm();
    }
    chainage[k] = start_chainage_m + chainage_direction * s;
  }
  return chainage;
}

Georeferencer::Georeferencer(const Trajectory& trajectory, const Calibration& calibration, int chainage_direction,
                             const char* empty_message)
    : trajectory_(trajectory),
      R_body_scanner_(R_parent_from_mounting(calibration.scanner_boresight)),
      lever_arm_body_(calibration.scanner_lever_arm_body),
      time_offset_s_(calibration.scanner_time_offset_s),
      direction_(chainage_direction >= 0 ? 1 : -1) {
  if (trajectory.empty()) throw std::invalid_argument(empty_message);
}

Georeferencer::Georeferencer(const Trajectory& trajectory, const Calibration& calibration,
                             double start_chainage_m, int chainage_direction)
    : Georeferencer(trajectory, calibration, chainage_direction,
                    "georeferencing needs a trajectory with at least one epoch") {
  inside_from_s_ = trajectory.time_s.front();
  inside_to_s_ = trajectory.time_s.back();
  if (trajectory.has_chainage()) {
    chainage_m_ = &trajectory.chainage_m;
  } else {
    own_chainage_m_ = path_chainage(trajectory, start_chainage_m, direction_);
    chainage_m_ = &own_chainage_m_;
  }
}

Georeferencer::Georeferencer(const Trajectory& window, const Calibration& calibration, int chainage_direction,
                             WindowEnds ends)
    : Georeferencer(window, calibration, chainage_direction, "georeferencing needs a window with at least one epoch") {
  if (window.chainage_m.size() != window.size()) throw std::invalid_argument("a trajectory window needs its chainage");
  constexpr double inf = std::numeric_limits<double>::infinity();
  inside_from_s_ = ends.first ? window.time_s.front() : -inf;
  inside_to_s_ = ends.last ? window.time_s.back() : inf;
  chainage_m_ = &window.chainage_m;
}

double Georeferencer::start_time_scanner_s() const { return trajectory_.time_s.front() - time_offset_s_; }
double Georeferencer::end_time_scanner_s() const { return trajectory_.time_s.back() - time_offset_s_; }

ScannerPose Georeferencer::epoch_pose(std::size_t k) const {
  const Attitude& att = trajectory_.attitude[k];
  const Mat3 R_nav_body = R_nav_from_attitude(att);
  // Level track frame: b with the roll taken out (C_L^n = R_z(-h) R_z(90) R_y(-p)),
  // so p_level = R_x(roll) p_body: a cross-section that does not turn with cant.
  const Mat3 R_level_body = rot_x(att.roll);
  ScannerPose pose;
  pose.R_nav_scanner = R_nav_body * R_body_scanner_;
  pose.origin_nav = trajectory_.position_nav[k] + R_nav_body * lever_arm_body_;
  pose.R_level_scanner = R_level_body * R_body_scanner_;
  pose.origin_level = R_level_body * lever_arm_body_;
  pose.chainage_m = (*chainage_m_)[k];
  return pose;
}

namespace {

// d = b - a, element by element.
void pose_difference(const ScannerPose& a, const ScannerPose& b, ScannerPose& d) {
  d.R_nav_scanner = b.R_nav_scanner - a.R_nav_scanner;
  d.origin_nav = b.origin_nav - a.origin_nav;
  d.R_level_scanner = b.R_level_scanner - a.R_level_scanner;
  d.origin_level = b.origin_level - a.origin_level;
  d.chainage_m = b.chainage_m - a.chainage_m;
}

// Makes `c` hold the interval around survey time t; returns the weight of p1.
inline double locate(const Trajectory& tr, double t, Georeferencer::Cursor& c,
                     const auto& epoch_pose) {
  // Still inside the interval: find_interval would return it from this hint.
  if (t >= c.t0 && t < c.t1) return std::clamp((t - c.t0) * c.inv_dt, 0.0, 1.0);
  const std::size_t n = tr.size();
  if (n == 1) {
    if (c.interval != 0) {
      c.interval = 0;
      c.p0 = c.p1 = epoch_pose(0);
      pose_difference(c.p0, c.p1, c.d);
      c.t0 = c.t1 = tr.time_s[0];  // an empty interval: every point comes here
      c.inv_dt = 0.0;
    }
    return 0.0;
  }
  const std::size_t hint = c.interval == static_cast<std::size_t>(-1) ? 0 : c.interval;
  // At most n - 2 also for a NaN time (find_interval gives n - 1 then): its pose is NaN.
  const std::size_t i = std::min(find_interval(tr.time_s, t, hint), n - 2);
  if (i != c.interval) {
    if (c.interval != static_cast<std::size_t>(-1) && i == c.interval + 1) {
      c.p0 = c.p1;  // the usual step forward: one new epoch pose
    } else {
      c.p0 = epoch_pose(i);
    }
    c.p1 = epoch_pose(i + 1);
    pose_difference(c.p0, c.p1, c.d);
    c.interval = i;
    c.t0 = tr.time_s[i];
    c.t1 = tr.time_s[i + 1];
    c.inv_dt = 1.0 / (tr.time_s[i + 1] - tr.time_s[i]);
  }
  // Clamped: outside the span the end epoch, as interpolate_pose.
  return std::clamp((t - c.t0) * c.inv_dt, 0.0, 1.0);
}

// The interpolation of one interval, (a, d = b - a) of the nav and level maps and
// the chainage, copied out of the cursor for the loop over its points (locals: the
// stores to the points cannot alias them).
struct IntervalMap {
  double R[9], dR[9];  // column-major as Mat3
  double o[3], d_o[3];
  double L[9], dL[9];
  double l[3], d_l[3];
  double c, d_c;
  double t0, t1, inv_dt;

  explicit IntervalMap(const Georeferencer::Cursor& cur) {
    for (int k = 0; k < 9; ++k) {
      R[k] = cur.p0.R_nav_scanner.data()[k];
      dR[k] = cur.d.R_nav_scanner.data()[k];
      L[k] = cur.p0.R_level_scanner.data()[k];
      dL[k] = cur.d.R_level_scanner.data()[k];
    }
    for (int k = 0; k < 3; ++k) {
      o[k] = cur.p0.origin_nav[k];
      d_o[k] = cur.d.origin_nav[k];
      l[k] = cur.p0.origin_level[k];
      d_l[k] = cur.d.origin_level[k];
    }
    c = cur.p0.chainage_m;
    d_c = cur.d.chainage_m;
    t0 = cur.t0;
    t1 = cur.t1;
    inv_dt = cur.inv_dt;
  }
};

// out = (o_a + w d_o) + (R_a + w d_R) (x, y, z), d = b - a: the operations of the
// Mat3/Vec3 expression in to_nav(), in Eigen's order, so the same doubles
// (georeference_test pins it): each element of R on its own; rows 0 and 1 of the
// product as Eigen's packets sum them, (r0 x + r1 y) + r2 z; row 2, outside the packet,
// as its unrolled sum, r0 x + (r1 y + r2 z).
// Inlined into the point loops, whose registers hold its operands (a call per point
// costs as much as the arithmetic).
[[gnu::always_inline]] inline void interpolated_map(const double* R, const double* dR, const double* o, const double* d_o, double w,
                             double x, double y, double z, double out[3]) {
  auto element = [&](int i, int k) { return R[3 * k + i] + w * dR[3 * k + i]; };
  for (int i = 0; i < 2; ++i) {
    out[i] = (o[i] + w * d_o[i]) + ((element(i, 0) * x + element(i, 1) * y) + element(i, 2) * z);
  }
  out[2] = (o[2] + w * d_o[2]) + (element(2, 0) * x + (element(2, 1) * y + element(2, 2) * z));
}

}  // namespace

ScannerPose Georeferencer::pose_at(double t_scanner, Cursor& cursor) const {
  const double t = t_scanner + time_offset_s_;
  const double w = locate(trajectory_, t, cursor, [this](std::size_t k) { return epoch_pose(k); });
  const ScannerPose& a = cursor.p0;
  const ScannerPose& d = cursor.d;
  ScannerPose p;
  p.R_nav_scanner = a.R_nav_scanner + w * d.R_nav_scanner;
  p.origin_nav = a.origin_nav + w * d.origin_nav;
  p.R_level_scanner = a.R_level_scanner + w * d.R_level_scanner;
  p.origin_level = a.origin_level + w * d.origin_level;
  p.chainage_m = a.chainage_m + w * d.chainage_m;
  return p;
}

Vec3 Georeferencer::to_nav(double t_scanner, const Vec3& p_scanner, Cursor& cursor, double* chainage_m) const {
  const double t = t_scanner + time_offset_s_;
  const double w = locate(trajectory_, t, cursor, [this](std::size_t k) { return epoch_pose(k); });
  const ScannerPose& a = cursor.p0;
  const ScannerPose& d = cursor.d;
  if (chainage_m) *chainage_m = a.chainage_m + w * d.chainage_m;
  const Mat3 R = a.R_nav_scanner + w * d.R_nav_scanner;
  return a.origin_nav + w * d.origin_nav + R * p_scanner;
}

namespace {

// transform() over the points: each run of points inside one trajectory interval with
// its IntervalMap in locals; locate() (and the outside test) only where a run begins,
// since a point inside [t0, t1) lies inside the trajectory. Point j is placed at k
// (k = j unless Drop has dropped some before it).
template <bool Unrolled, bool Tiles, bool Drop>
Georeferencer::TransformResult transform_runs(std::span<LasPoint> points, Georeferencer::Cursor& cursor,
                                              const Georeferencer::TransformOptions& options, const Trajectory& tr,
                                              double t_first, double t_last, double time_offset_s, int direction,
                                              const auto& epoch_pose) {
  const std::size_t n = points.size();
  const std::span<Vec3> unrolled = options.unrolled;
  const double tile_length_m = options.tile_length_m;
  std::vector<Georeferencer::TileRun>* runs = options.tile_runs;
  if constexpr (Tiles) runs->clear();
  // Extends the last run when it is of the same tile.
  auto add_run = [runs](std::int64_t index, std::size_t end) {
    if (!runs->empty() && runs->back().index == index) {
      runs->back().end = end;
    } else {
      runs->push_back({index, end});
    }
  };
  std::size_t outside = 0;
  std::size_t k = 0;
  for (std::size_t j = 0; j < n;) {
    double t = points[j].gps_time + time_offset_s;
    if (t < t_first || t > t_last) {
      ++outside;
      if constexpr (Drop) {
        ++j;
        continue;
      }
    }
    double w = locate(tr, t, cursor, epoch_pose);
    const IntervalMap m(cursor);
    // Tiles: the chainage c + w d_c lies between its values at w = 0 and w = 1
    // (rounding is monotonic), and so does its tile.
    std::int64_t run_tile = 0;
    bool one_tile = false;
    if constexpr (Tiles) {
      run_tile = tile_index(m.c, tile_length_m);
      one_tile = tile_index(m.c + m.d_c, tile_length_m) == run_tile;
    }
    for (;;) {
      const LasPoint& in = points[j];
      // SPEC 1 / Han 2022 eq. 33: p_n = o_n(t) + R_nav_scanner(t) p_s.
      double p_nav[3];
      interpolated_map(m.R, m.dR, m.o, m.d_o, w, in.x, in.y, in.z, p_nav);
      const double chainage = m.c + w * m.d_c;
      if constexpr (Unrolled) {
        double p_level[3];
        interpolated_map(m.L, m.dL, m.l, m.d_l, w, in.x, in.y, in.z, p_level);
        unrolled[k] = Vec3(chainage + direction * p_level[0], p_level[1], p_level[2]);
      }
      if constexpr (Tiles) {
        if (!one_tile) add_run(tile_index(chainage, tile_length_m), k + 1);
      }
      if constexpr (Drop) {
        if (k != j) points[k] = in;
      }
      LasPoint& pt = points[k];
      pt.x = p_nav[0];
      pt.y = p_nav[1];
      pt.z = p_nav[2];
      pt.gps_time = t;  // SPEC 3: GPS time in survey time
      pt.chainage_m = chainage;
      ++k;
      if (++j == n) break;
      t = points[j].gps_time + time_offset_s;
      if (!(t >= m.t0 && t < m.t1)) break;
      // locate()'s weight: t >= t0 makes it >= +0, so only its clamp to 1 can act.
      w = std::min((t - m.t0) * m.inv_dt, 1.0);
    }
    if constexpr (Tiles) {
      if (one_tile) add_run(run_tile, k);
    }
  }
  return {outside, k};
}

}  // namespace

std::size_t Georeferencer::transform(std::span<LasPoint> points, Cursor& cursor, std::span<Vec3> unrolled) const {
  TransformOptions options;
  options.unrolled = unrolled;
  return transform(points, cursor, options).outside;
}

Georeferencer::TransformResult Georeferencer::transform(std::span<LasPoint> points, Cursor& cursor,
                                                        const TransformOptions& options) const {
  const bool want_unrolled = !options.unrolled.empty();
  const bool want_tiles = options.tile_runs != nullptr;
  if (want_unrolled && options.unrolled.size() != points.size()) {
    throw std::invalid_argument("Georeferencer::transform: unrolled span of the wrong size");
  }
  auto pose_of = [this](std::size_t k) { return epoch_pose(k); };
  auto run = [&]<bool U, bool T, bool D>() {
    return transform_runs<U, T, D>(points, cursor, options, trajectory_, inside_from_s_, inside_to_s_,
                                   time_offset_s_, direction_, pose_of);
  };
  auto with_drop = [&]<bool U, bool T>() {
    return options.drop_outside ? run.template operator()<U, T, true>() : run.template operator()<U, T, false>();
  };
  if (want_unrolled) {
    return want_tiles ? with_drop.template operator()<true, true>() : with_drop.template operator()<true, false>();
  }
  return want_tiles ? with_drop.template operator()<false, true>() : with_drop.template operator()<false, false>();
}

TrajectoryWindow::TrajectoryWindow(TrajectorySource& source, double start_chainage_m, int chainage_direction)
    : source_(source),
      size_(source.size()),
      own_chainage_(!source.layout().chainage),
      start_chainage_m_(start_chainage_m),
      direction_(chainage_direction >= 0 ? 1 : -1) {
  if (size_ == 0) throw std::invalid_argument("a trajectory window needs a trajectory with at least one epoch");
}

void TrajectoryWindow::read_block() {
  // Let go of what lies before begin_ once it is most of what is held.
  if (begin_ > 0 && begin_ >= held_.size() / 2) {
    held_.erase(held_.begin(), held_.begin() + static_cast<std::ptrdiff_t>(begin_));
    begin_ = 0;
  }
  block_.resize(4096);
  const std::size_t n = source_.read(block_.data(), block_.size());
  if (n == 0 || read_ + n > size_) {
    throw std::runtime_error(fmt::format("the trajectory stream gave {} of its {} epochs", read_ + n, size_));
  }
  for (std::size_t k = 0; k < n; ++k) {
    TrajectoryEpoch& e = block_[k];
    if (own_chainage_) {
      // path_chainage(), one step at a time: the same sums.
      if (read_ + k > 0) {
        const Vec3 step = e.position_nav - previous_position_nav_;
        const Vec3 forward = forward_axis(R_nav_from_attitude(e.attitude));
        path_m_ += step.dot(forward) >= 0.0 ? step.norm() : -step.norm();
      }
      previous_position_nav_ = e.position_nav;
      e.chainage_m = start_chainage_m_ + direction_ * path_m_;
    }
    held_.push_back(e);
  }
  read_ += n;
}

bool TrajectoryWindow::cover(double t_min, double t_max, Trajectory& window, Georeferencer::WindowEnds& ends) {
  // Read on until an epoch lies after t_max or the stream has ended.
  while (read_ < size_ && (held() == 0 || !(held_.back().time_s > t_max))) read_block();
  const auto first = held_.begin() + static_cast<std::ptrdiff_t>(begin_);
  const auto later = [](double t, const TrajectoryEpoch& e) { return t < e.time_s; };
  // find_interval's interval for a time: the last epoch at or before it (the first
  // epoch before the first), at most the last but one.
  auto interval = [&](double t) {
    std::size_t i = static_cast<std::size_t>(std::upper_bound(first, held_.end(), t, later) - first);
    i = i > 0 ? i - 1 : 0;
    if (size_ >= 2 && first_index_ + i > size_ - 2) i = size_ - 2 - first_index_;
    return i;
  };
  if (t_min < first->time_s && first_index_ > 0) return false;
  const std::size_t i = interval(t_min);
  std::size_t j = static_cast<std::size_t>(std::upper_bound(first, held_.end(), t_max, later) - first);
  j = std::min(j, held() - 1);                      // the first epoch after t_max, or the last
  j = std::max(j, std::min(i + 1, held() - 1));  // two epochs at least, unless there is one
  window.time_s.clear();
  window.chainage_m.clear();
  window.position_nav.clear();
  window.attitude.clear();
  window.sigma_nav.clear();
  for (std::size_t k = i; k <= j; ++k) {
    const TrajectoryEpoch& e = first[static_cast<std::ptrdiff_t>(k)];
    window.time_s.push_back(e.time_s);
    window.chainage_m.push_back(e.chainage_m);
    window.position_nav.push_back(e.position_nav);
    window.attitude.push_back(e.attitude);
  }
  ends.first = first_index_ + i == 0;
  ends.last = first_index_ + j == size_ - 1;
  // What comes before t_max's interval is not needed again.
  const std::size_t keep = interval(t_max);
  begin_ += keep;
  first_index_ += keep;
  return true;
}

}  // namespace tmls::scan
