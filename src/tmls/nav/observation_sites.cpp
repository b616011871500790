#include "tmls/nav/observation_sites.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/format.h>

#include "tmls/core/trajectory.hpp"
#include "tmls/io/static_spans.hpp"

namespace tmls::nav {

std::string Site::label() const {
  switch (kind) {
    case SiteKind::Control: return id;
    case SiteKind::Fix: return fmt::format("fix at t = {:.3f} s", time_s);
    case SiteKind::StaticPitch: return fmt::format("static pitch at t = {:.1f} s", time_s);
    case SiteKind::MovingPitch: return fmt::format("pitch in motion at t = {:.1f} s", time_s);
  }
  return id;
}

ObservationSites collect_sites(const SurveyConfig& config, const SurveyData& data, const OdometerSeries& odometer,
                               const std::vector<TargetObservation>& observations, double target_pick_sigma_m,
                               const InclinometerMotionOptions& motion,
                               const std::function<void(const std::string&)>& warn) {
  ObservationSites out;
  const ImuSeries& imu = data.imu;
  const double t_first = imu.time_s.front(), t_last = imu.time_s.back();
  const Mat3 R_body_scanner = R_parent_from_mounting(config.calibration.scanner_boresight);
  std::map<std::string, const Target*> targets;
  for (const Target& t : data.targets) targets[t.id] = &t;
  std::map<std::string, std::string> rejected;  // id -> reason, once per id
  for (const TargetObservation& ob : observations) {
    auto it = targets.find(ob.id);
    if (it == targets.end()) {
      rejected.emplace(ob.id, "no surveyed target with this id");
      continue;
    }
    if (it->second->role == TargetRole::Check) continue;  // check targets never enter the estimation
    Site s;
    s.kind = SiteKind::Control;
    s.id = ob.id;
    s.time_s = ob.time_s + config.calibration.scanner_time_offset_s;  // SPEC 2
    if (s.time_s < t_first || s.time_s > t_last) {
      rejected.emplace(ob.id, "observed outside the IMU time span");
      continue;
    }
    s.target_nav = it->second->position_nav;
    s.lever_body = config.calibration.scanner_lever_arm_body + R_body_scanner * ob.position_scanner;
    const double st = std::isnan(it->second->sigma_m) ? config.sensors.control_point_m : it->second->sigma_m;
    s.sigma_nav = Vec3::Constant(std::max(std::hypot(st, target_pick_sigma_m), kMinSiteSigmaM));
    out.sites.push_back(s);
  }
  for (const auto& r : rejected) out.rejected.push_back(r);
  for (std::size_t k = 0; k < data.position_fixes.size(); ++k) {
    const PositionFix& f = data.position_fixes[k];
    if (f.time_s < t_first || f.time_s > t_last) {
      warn(fmt::format("position fix at t = {:.3f} s is outside the IMU time span: not used", f.time_s));
      continue;
    }
    Site s;
    s.kind = SiteKind::Fix;
    s.source = k;
    s.time_s = f.time_s;
    s.target_nav = f.position_nav;
    s.lever_body = config.calibration.prism_lever_arm_body;
    const double h = std::max(f.sigma_h_m, kMinSiteSigmaM), v = std::max(f.sigma_v_m, kMinSiteSigmaM);
    s.sigma_nav = Vec3(h, h, v);
    out.sites.push_back(s);
  }
  std::vector<TimeSpan> spans = find_static_spans(data.odometer);
  for (TimeSpan& sp : spans) {  // odometer time to survey time (SPEC 2)
    sp.begin_s += config.calibration.odometer_time_offset_s;
    sp.end_s += config.calibration.odometer_time_offset_s;
  }
  out.tilts.resize(spans.size());
  for (std::size_t k = 0; k < spans.size(); ++k) out.tilts[k].span = spans[k];
  if (data.inclinometer)
    add_inclinometer_means(out.tilts, *data.inclinometer, config.calibration.inclinometer_zero_roll_rad,
                           config.calibration.inclinometer_zero_pitch_rad);
  for (std::size_t k = 0; k < out.tilts.size(); ++k) {
    const StaticTilt& st = out.tilts[k];
    if (st.incl_samples == 0) continue;
    Site s;
    s.kind = SiteKind::StaticPitch;
    s.source = k;
    s.time_s = std::clamp(0.5 * (st.span.begin_s + st.span.end_s), t_first, t_last);
    s.pitch_sigma = config.sensors.inclinometer_static_rad > 0.0 ? config.sensors.inclinometer_static_rad
                                                                 : kFallbackInclinometerStaticRad;
    out.sites.push_back(s);
  }
  if (data.inclinometer)
    out.moving = find_moving_tilts(odometer, config.calibration.odometer_time_offset_s, *data.inclinometer,
                                   config.calibration.inclinometer_zero_pitch_rad,
                                   config.sensors.inclinometer_time_constant_s, t_first, t_last, motion);
  for (std::size_t k = 0; k < out.moving.size(); ++k) {
    Site s;
    s.kind = SiteKind::MovingPitch;
    s.source = k;
    s.time_s = 0.5 * (out.moving[k].window.begin_s + out.moving[k].window.end_s);
    s.pitch_sigma = out.moving[k].incl_sigma_rad;
    out.sites.push_back(s);
  }
  std::stable_sort(out.sites.begin(), out.sites.end(),
                   [](const Site& a, const Site& b) { return a.time_s < b.time_s; });
  const std::size_t n = imu.size();
  for (Site& s : out.sites) {
    const std::size_t i = find_interval(imu.time_s, s.time_s);
    s.epoch = (i + 1 < n && imu.time_s[i + 1] - s.time_s < s.time_s - imu.time_s[i]) ? i + 1 : i;
  }
  return out;
}

void fill_sites(std::vector<Site>& sites, std::size_t& next, const DeadReckoningEpoch& prev,
                const DeadReckoningEpoch& cur) {
  while (next < sites.size() && sites[next].time_s <= cur.time_s) {
    Site& s = sites[next++];
    if (cur.index == 0) {
      s.position_dr = cur.position_nav;
      s.distance_dr = cur.distance_m;
      s.heading_unwrapped_dr = cur.heading_unwrapped;
      s.attitude_dr = cur.attitude;
    } else {
      const double w = (s.time_s - prev.time_s) / (cur.time_s - prev.time_s);
      s.position_dr = prev.position_nav + w * (cur.position_nav - prev.position_nav);
      s.distance_dr = prev.distance_m + w * (cur.distance_m - prev.distance_m);
      s.heading_unwrapped_dr = prev.heading_unwrapped + w * (cur.heading_unwrapped - prev.heading_unwrapped);
      s.attitude_dr = interpolate_attitude(prev.attitude, cur.attitude, w);
    }
    s.filled = true;
  }
}

void finish_sites(ObservationSites& s, const PiecewiseLinear& roll_fix) {
  for (Site& site : s.sites) {
    site.attitude_dr.roll += roll_fix.at(site.time_s);
    if (site.kind == SiteKind::MovingPitch) {
      const MovingTilt& mt = s.moving[site.source];
      if (mt.imu_samples > 0)
        site.pitch_observed = mt.imu_pitch_rad - mt.incl_pitch_rad;  // = pitch error + zero error (eq. 16.5)
      else
        site.filled = false;
      continue;
    }
    if (site.kind != SiteKind::StaticPitch) continue;
    const StaticTilt& st = s.tilts[site.source];
    if (st.imu_samples > 0)
      site.pitch_observed = st.imu_pitch_rad - st.incl_pitch_rad;  // = pitch error
    else
      site.filled = false;
  }
}

}  // namespace tmls::nav
