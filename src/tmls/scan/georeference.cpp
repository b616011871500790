#include "tmls/scan/georeference.hpp"

#include <algorithm>
#include <cmath>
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

Georeferencer::Georeferencer(const Trajectory& trajectory, const Calibration& calibration,
                             double start_chainage_m, int chainage_direction)
    : trajectory_(trajectory),
      R_body_scanner_(R_parent_from_mounting(calibration.scanner_boresight)),
      lever_arm_body_(calibration.scanner_lever_arm_body),
      time_offset_s_(calibration.scanner_time_offset_s),
      direction_(chainage_direction >= 0 ? 1 : -1) {
  if (trajectory.empty()) throw std::invalid_argument("georeferencing needs a trajectory with at least one epoch");
  if (trajectory.has_chainage()) {
    chainage_m_ = &trajectory.chainage_m;
  } else {
    own_chainage_m_ = path_chainage(trajectory, start_chainage_m, direction_);
    chainage_m_ = &own_chainage_m_;
  }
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
  const std::size_t i = find_interval(tr.time_s, t, hint);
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
                                              double time_offset_s, int direction, const auto& epoch_pose) {
  const double t_first = tr.time_s.front();
  const double t_last = tr.time_s.back();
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
    return transform_runs<U, T, D>(points, cursor, options, trajectory_, time_offset_s_, direction_, pose_of);
  };
  auto with_drop = [&]<bool U, bool T>() {
    return options.drop_outside ? run.template operator()<U, T, true>() : run.template operator()<U, T, false>();
  };
  if (want_unrolled) {
    return want_tiles ? with_drop.template operator()<true, true>() : with_drop.template operator()<true, false>();
  }
  return want_tiles ? with_drop.template operator()<false, true>() : with_drop.template operator()<false, false>();
}

}  // namespace tmls::scan
