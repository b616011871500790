#include "tmls/nav/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "tmls/core/pose_cursor.hpp"

namespace tmls::nav {

std::vector<DeviationSample> compute_deviations(const Trajectory& estimate, const Trajectory& reference) {
  TrajectoryView view(estimate);
  return compute_deviations(view, reference);
}

std::vector<DeviationSample> compute_deviations(TrajectorySource& estimate, const Trajectory& reference) {
  std::vector<DeviationSample> out;
  if (estimate.size() == 0 || reference.empty()) return out;
  const bool has_chainage = estimate.layout().chainage;
  PoseCursor cursor(estimate);
  for (std::size_t i = 0; i < reference.size(); ++i) {
    const double t = reference.time_s[i];
    if (!cursor.within(t)) continue;
    const Pose p = cursor.at(t);
    const Vec3 d = p.position_nav - reference.position_nav[i];
    // SPEC 1: the reference's horizontal axes, from its heading (clockwise from North).
    const double h = reference.attitude[i].heading;
    const Vec3 forward_h(std::sin(h), std::cos(h), 0.0);
    const Vec3 left_h(-std::cos(h), std::sin(h), 0.0);
    DeviationSample s;
    s.time_s = t;
    s.chainage_m = has_chainage ? p.chainage_m : std::numeric_limits<double>::quiet_NaN();
    s.lateral_m = d.dot(left_h);
    s.vertical_m = d.z();
    s.along_m = d.dot(forward_h);
    out.push_back(s);
  }
  return out;
}

DeviationStats summarize(const std::vector<DeviationSample>& samples) {
  DeviationStats st;
  st.count = samples.size();
  if (samples.empty()) return st;
  auto acc = [&](AxisStats& a, double v) {
    a.mean_abs += std::abs(v);
    a.max_abs = std::max(a.max_abs, std::abs(v));
    a.rms += v * v;
  };
  for (const DeviationSample& s : samples) {
    acc(st.lateral, s.lateral_m);
    acc(st.vertical, s.vertical_m);
    acc(st.along, s.along_m);
  }
  const double n = static_cast<double>(samples.size());
  for (AxisStats* a : {&st.lateral, &st.vertical, &st.along}) {
    a->mean_abs /= n;
    a->rms = std::sqrt(a->rms / n);
  }
  return st;
}

std::vector<DeviationSample> every_chainage_step(const std::vector<DeviationSample>& samples, double step_m) {
  std::vector<DeviationSample> out;
  if (samples.empty() || !(step_m > 0.0)) return out;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const DeviationSample& s : samples) {
    if (std::isnan(s.chainage_m)) continue;
    lo = std::min(lo, s.chainage_m);
    hi = std::max(hi, s.chainage_m);
  }
  if (!(lo <= hi)) return out;
  for (double c = std::ceil(lo / step_m) * step_m; c <= hi + 1e-9; c += step_m) {
    const DeviationSample* best = nullptr;
    double best_d = std::numeric_limits<double>::infinity();
    for (const DeviationSample& s : samples) {
      const double d = std::abs(s.chainage_m - c);
      if (d < best_d) {
        best_d = d;
        best = &s;
      }
    }
    if (best) out.push_back(*best);
  }
  return out;
}

}  // namespace tmls::nav

#include <fmt/format.h>

namespace tmls::nav {

Evaluation evaluate_trajectory(const Trajectory& corrected, const Trajectory* dead_reckoning,
                               const Trajectory& reference, double step_m) {
  TrajectoryView corrected_view(corrected);
  std::optional<TrajectoryView> dead_reckoning_view;
  if (dead_reckoning) dead_reckoning_view.emplace(*dead_reckoning);
  return evaluate_trajectory(corrected_view, dead_reckoning_view ? &*dead_reckoning_view : nullptr, reference, step_m);
}

Evaluation evaluate_trajectory(TrajectorySource& corrected, TrajectorySource* dead_reckoning,
                               const Trajectory& reference, double step_m) {
  Evaluation ev;
  ev.after = compute_deviations(corrected, reference);
  ev.after_stats = summarize(ev.after);
  if (dead_reckoning) {
    ev.has_before = true;
    ev.before = compute_deviations(*dead_reckoning, reference);
    ev.before_stats = summarize(ev.before);
  }
  for (const DeviationSample& a : every_chainage_step(ev.after, step_m)) {
    EvaluationRow row;
    row.chainage_m = std::round(a.chainage_m / step_m) * step_m;
    row.time_s = a.time_s;
    row.lateral_m = a.lateral_m;
    row.vertical_m = a.vertical_m;
    row.along_m = a.along_m;
    if (!ev.before.empty()) {
      auto it = std::lower_bound(ev.before.begin(), ev.before.end(), a.time_s,
                                 [](const DeviationSample& s, double t) { return s.time_s < t; });
      if (it == ev.before.end()) --it;
      row.lateral_before_m = it->lateral_m;
      row.vertical_before_m = it->vertical_m;
      row.along_before_m = it->along_m;
    }
    ev.table.push_back(row);
  }
  return ev;
}

std::string format_evaluation(const Evaluation& ev) {
  std::string s;
  const double mm = 1e3;
  if (ev.has_before) {
    s += "chainage_m  lateral_before_mm  vertical_before_mm  lateral_mm  vertical_mm  along_mm\n";
    for (const EvaluationRow& r : ev.table)
      s += fmt::format("{:10.1f}  {:17.2f}  {:18.2f}  {:10.2f}  {:11.2f}  {:8.2f}\n", r.chainage_m,
                       r.lateral_before_m * mm, r.vertical_before_m * mm, r.lateral_m * mm, r.vertical_m * mm,
                       r.along_m * mm);
  } else {
    s += "chainage_m  lateral_mm  vertical_mm  along_mm\n";
    for (const EvaluationRow& r : ev.table)
      s += fmt::format("{:10.1f}  {:10.2f}  {:11.2f}  {:8.2f}\n", r.chainage_m, r.lateral_m * mm, r.vertical_m * mm,
                       r.along_m * mm);
  }
  auto stats = [&](const char* name, const DeviationStats& d) {
    s += fmt::format("\n{} ({} epochs)          mean |.| mm   max |.| mm     RMS mm\n", name, d.count);
    for (auto [axis, a] : {std::pair<const char*, const AxisStats*>{"lateral ", &d.lateral},
                           {"vertical", &d.vertical},
                           {"along   ", &d.along}})
      s += fmt::format("  {}                {:10.2f}  {:11.2f}  {:9.2f}\n", axis, a->mean_abs * mm, a->max_abs * mm,
                       a->rms * mm);
  };
  if (ev.has_before) stats("before correction", ev.before_stats);
  stats(ev.has_before ? "after correction " : "trajectory", ev.after_stats);
  return s;
}

NormalisedErrorRms normalised_error_rms(const Trajectory& estimate, const Trajectory& reference,
                                        const std::vector<double>& time_s,
                                        const std::vector<Eigen::Matrix3d>& position_covariance_nav) {
  NormalisedErrorRms out;
  double sl = 0.0, sv = 0.0;
  std::size_t h1 = 0, h2 = 0;
  for (std::size_t k = 0; k < time_s.size() && k < position_covariance_nav.size(); ++k) {
    const Pose est = interpolate_pose(estimate, time_s[k], &h1);
    const Pose ref = interpolate_pose(reference, time_s[k], &h2);
    const double h = ref.attitude.heading;
    const Vec3 left(-std::cos(h), std::sin(h), 0.0);  // SPEC 1
    const Vec3 e = est.position_nav - ref.position_nav;
    const Eigen::Matrix3d& P = position_covariance_nav[k];
    const double vl = left.dot(P * left), vv = P(2, 2);
    if (!(vl > 0.0) || !(vv > 0.0)) continue;
    sl += e.dot(left) * e.dot(left) / vl;
    sv += e.z() * e.z() / vv;
    ++out.epochs;
  }
  if (out.epochs > 0) {
    out.lateral = std::sqrt(sl / out.epochs);
    out.vertical = std::sqrt(sv / out.epochs);
  }
  return out;
}

}  // namespace tmls::nav
