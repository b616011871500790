#include "tmls/sim/sensors.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <fmt/format.h>

#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"
#include "tmls/sim/csv_stream.hpp"
#include "tmls/sim/odometer.hpp"
#include "tmls/sim/quantise.hpp"

namespace tmls::sim {
namespace {

constexpr double kGravity_m_s2 = 9.80665;

double draw(std::mt19937_64& rng, double sigma, const std::optional<double>& fixed) {
  std::normal_distribution<double> n(0.0, 1.0);
  const double v = sigma * n(rng);  // always drawn, so a fixed value does not shift later draws
  return fixed ? *fixed : v;
}

}  // namespace

std::uint64_t stream_seed(std::uint64_t seed, Stream stream, std::uint64_t index) {
  // splitmix64 of (seed, stream, index): independent, reproducible streams.
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(stream) * 0xBF58476D1CE4E5B9ULL +
                    index * 0x94D049BB133111EBULL + 0x2545F4914F6CDD1DULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

InjectedErrors draw_errors(const ScenarioConfig& c) {
  std::mt19937_64 rng(c.seed);
  InjectedErrors e;
  const ImuConfig& imu = c.imu;
  e.imu_heading_alignment_rad = draw(rng, imu.heading_alignment_sigma_rad, imu.heading_alignment_error_rad);
  e.imu_pitch_alignment_rad = draw(rng, imu.level_alignment_sigma_rad, imu.pitch_alignment_error_rad);
  e.imu_roll_alignment_rad = draw(rng, imu.level_alignment_sigma_rad, imu.roll_alignment_error_rad);
  for (int k = 0; k < 3; ++k) {
    const std::optional<double> fixed =
        imu.gyro_bias_rad_per_s ? std::optional<double>((*imu.gyro_bias_rad_per_s)[k]) : std::nullopt;
    e.gyro_bias_rad_per_s[k] = draw(rng, imu.gyro_bias_sigma_rad_per_s, fixed);
  }
  e.gyro_scale_factor = draw(rng, imu.scale_factor_sigma, std::nullopt);
  std::uniform_real_distribution<double> phase(0.0, kTwoPi);
  for (double& p : e.jitter_phase) p = phase(rng);
  e.odometer_scale_error = draw(rng, c.odometer.scale_error_sigma, c.odometer.scale_error);

  const CalibrationSetup& cal = c.calibration;
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 3; ++k) {
    e.nominal_lever_arm_body[k] = cal.scanner_lever_arm_body[k] + cal.lever_arm_residual_m * n(rng);
  }
  auto angles = [&](const MountingAngles& m, double sigma) {
    MountingAngles r;
    r.roll = m.roll + sigma * n(rng);
    r.pitch = m.pitch + sigma * n(rng);
    r.heading = m.heading + sigma * n(rng);
    return r;
  };
  e.nominal_boresight = angles(cal.scanner_boresight, cal.boresight_residual_rad);
  e.nominal_imu_mounting = angles(cal.imu_mounting, cal.mounting_residual_rad);
  e.nominal_inclinometer_zero_roll_rad = cal.inclinometer_zero_roll_rad + cal.inclinometer_zero_residual_rad * n(rng);
  e.nominal_inclinometer_zero_pitch_rad =
      cal.inclinometer_zero_pitch_rad + cal.inclinometer_zero_residual_rad * n(rng);
  e.nominal_scanner_time_offset_s = cal.scanner_time_offset_s + cal.time_offset_residual_s * n(rng);
  // Drawn after the others, so that adding them left the earlier draws of a seed alone.
  e.nominal_odometer_time_offset_s = cal.odometer_time_offset_s + cal.time_offset_residual_s * n(rng);
  if (cal.declared_scanner_time_offset_s) e.nominal_scanner_time_offset_s = *cal.declared_scanner_time_offset_s;
  if (cal.declared_odometer_time_offset_s) e.nominal_odometer_time_offset_s = *cal.declared_odometer_time_offset_s;
  e.nominal_odometer_lever_arm_body = cal.declared_odometer_lever_arm_body.value_or(cal.odometer_lever_arm_body);
  const MotionProfile motion(c.motion, c.cruise_speed_m_s);
  e.slips = make_slip_events(c, motion);
  const double middle_s = 0.5 * (motion.motion_begin_s() + motion.motion_end_s());
  auto chainage_at = [&](double t) { return c.survey.start_chainage_m + c.survey.chainage_direction * motion.distance(t); };
  if (c.imu.heading_step_rad != 0.0) {
    e.heading_step_time_s = c.imu.heading_step_time_s >= 0.0 ? c.imu.heading_step_time_s : middle_s;
    e.heading_steps.push_back({e.heading_step_time_s, chainage_at(e.heading_step_time_s), c.imu.heading_step_rad});
  }
  for (const ImuHeadingStep& h : c.imu.heading_steps) {
    double t = h.time_s >= 0.0 ? h.time_s : middle_s;
    if (h.chainage_m) {
      // The trolley moves forward only: bisection on the distance over the motion.
      const double target = c.survey.chainage_direction * (*h.chainage_m - c.survey.start_chainage_m);
      if (!(target >= 0.0 && target <= motion.distance(motion.motion_end_s())))
        throw InputError(fmt::format("imu.heading_step: chainage {} m is not on the travelled track", *h.chainage_m));
      double lo = motion.motion_begin_s(), hi = motion.motion_end_s();
      for (int it = 0; it < 100 && hi - lo > 1e-9; ++it) {
        const double mid = 0.5 * (lo + hi);
        (motion.distance(mid) < target ? lo : hi) = mid;
      }
      t = hi;
    }
    e.heading_steps.push_back({t, chainage_at(t), h.size_rad});
  }
  std::stable_sort(e.heading_steps.begin(), e.heading_steps.end(),
                   [](const HeadingStepEvent& a, const HeadingStepEvent& b) { return a.time_s < b.time_s; });
  return e;
}

Vec3 ins_angle_error(const InjectedErrors& e, double t, double heading_change, const Vec3& arw) {
  return {e.imu_roll_alignment_rad + e.gyro_bias_rad_per_s.x() * t + arw.x(),
          e.imu_pitch_alignment_rad + e.gyro_bias_rad_per_s.y() * t + arw.y(),
          e.imu_heading_alignment_rad + e.gyro_bias_rad_per_s.z() * t + e.gyro_scale_factor * heading_change +
              arw.z()};
}

void write_imu_csv(const std::filesystem::path& path, const ScenarioConfig& c, const TruthModel& truth,
                   const InjectedErrors& e, Span span) {
  const ImuConfig& imu = c.imu;
  std::mt19937_64 rng(stream_seed(c.seed, Stream::Imu));
  std::normal_distribution<double> n(0.0, 1.0);
  const double dt = 1.0 / imu.rate_hz;
  const double jitter = std::min(imu.time_jitter_s, 0.2 * dt);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  const Mat3 R_body_imu = R_parent_from_mounting(c.calibration.imu_mounting);
  CsvStream out(path);
  out.text("# tmls simulate: INS attitude of the i frame (SPEC 2 imu); errors in truth/params.toml\n");
  out.text("time_s,heading_deg,pitch_deg,roll_deg\n");
  Vec3 arw = Vec3::Zero();
  // Attitude wander (Gauss-Markov per axis) from a stream of its own, so that the noise
  // of the other terms stays that of the seed.
  std::mt19937_64 wander_rng(stream_seed(c.seed, Stream::ImuWander));
  const bool wanders = imu.attitude_wander_sigma_rad > 0.0;
  std::vector<GaussMarkov> wander;
  if (wanders) {
    for (int i = 0; i < 3; ++i) wander.emplace_back(imu.attitude_wander_sigma_rad, imu.attitude_wander_correlation_s, wander_rng);
  }
  double previous_t = span.begin_s, previous_heading = 0.0, heading_change = 0.0;
  const double arw_sigma = imu.angle_random_walk_rad_per_sqrt_s;
  for (std::uint64_t k = 0;; ++k) {
    const double t = span.begin_s + (static_cast<double>(k) + 0.25) * dt + u(rng);
    if (t > span.end_s) break;
    const Pose p = truth.pose(t);
    const Attitude a = attitude_from_R_nav(p.R_nav_body * R_body_imu);  // C_i^n = C_b^n C_i^b
    if (k == 0) {
      previous_heading = a.heading;
    } else {
      heading_change += wrap_pi(a.heading - previous_heading);
      previous_heading = a.heading;
      const double step = std::sqrt(t - previous_t) * arw_sigma;
      for (int i = 0; i < 3; ++i) arw[i] += step * n(rng);
    }
    Vec3 err = ins_angle_error(e, t - span.begin_s, heading_change, arw);
    if (wanders) {
      for (int i = 0; i < 3; ++i) err[i] += k == 0 ? wander[static_cast<std::size_t>(i)].value()
                                                   : wander[static_cast<std::size_t>(i)].next(t - previous_t);
    }
    for (const HeadingStepEvent& h : e.heading_steps)
      if (t >= h.time_s) err.z() += h.size_rad;
    previous_t = t;
    Vec3 noise;
    for (int i = 0; i < 3; ++i) {
      noise[i] = imu.jitter_amplitude_rad * std::sin(kTwoPi * imu.jitter_frequency_hz * t + e.jitter_phase[i]) +
                 imu.output_noise_rad * n(rng);
    }
    // SPEC 1: a true heading from the INS = grid heading + convergence.
    const double heading = wrap_two_pi(a.heading + err.z() + noise.z() + c.survey.grid_convergence_rad);
    double heading_deg = rad_to_deg(heading);
    if (heading_deg >= 359.9999995) heading_deg = 0.0;  // stays in [0, 360) after rounding
    out.row("{:.6f},{:.7f},{:.7f},{:.7f}\n", t, heading_deg, rad_to_deg(a.pitch + err.y() + noise.y()),
            rad_to_deg(a.roll + err.x() + noise.x()));
  }
  out.commit();
}

void write_inclinometer_csv(const std::filesystem::path& path, const ScenarioConfig& c, const TruthModel& truth,
                            Span span) {
  const InclinometerConfig& inc = c.inclinometer;
  std::mt19937_64 rng(stream_seed(c.seed, Stream::Inclinometer));
  std::normal_distribution<double> n(0.0, 1.0);
  const int substeps = std::max(1, static_cast<int>(std::ceil(250.0 / inc.rate_hz)));
  const double dt_out = 1.0 / inc.rate_hz, dt = dt_out / substeps;
  const double alpha = 1.0 - std::exp(-dt / std::max(inc.lowpass_tau_s, 1e-6));
  // The sensing element feels the specific force f = a - g in b (not b's tilt); it is
  // low-passed as a force (linear, so vibration does not rectify) and turned into angles.
  auto sensed_force = [&](double t) {
    const Pose p = truth.pose(t);
    const Vec3 f_nav = truth.acceleration_nav(t, inc.lever_arm_body) + Vec3(0.0, 0.0, kGravity_m_s2);
    return Vec3(p.R_nav_body.transpose() * f_nav);
  };
  CsvStream out(path);
  out.text("# tmls simulate: inclinometer tilt of b from the specific force (SPEC 2 inclinometer)\n");
  out.text("time_s,roll_deg,pitch_deg\n");
  Vec3 filtered = sensed_force(span.begin_s);
  double t = span.begin_s;
  for (std::uint64_t k = 0;; ++k) {
    const double t_out = span.begin_s + static_cast<double>(k) * dt_out;
    if (t_out > span.end_s + 1e-9) break;
    while (t < t_out - 1e-12) {
      t = std::min(t + dt, t_out);
      filtered += alpha * (sensed_force(t) - filtered);
    }
    const double roll_f = std::atan2(filtered.y(), filtered.z());
    const double pitch_f = std::atan2(filtered.x(), std::hypot(filtered.y(), filtered.z()));
    // Reading = true + zero (SPEC 2 [calibration] inclinometer_zero_deg), noise, resolution.
    const double roll = roll_f + c.calibration.inclinometer_zero_roll_rad + inc.noise_rad * n(rng);
    const double pitch = pitch_f + c.calibration.inclinometer_zero_pitch_rad + inc.noise_rad * n(rng);
    out.row("{:.6f},{:.5f},{:.5f}\n", t_out, rad_to_deg(quantise(roll, inc.resolution_rad)),
            rad_to_deg(quantise(pitch, inc.resolution_rad)));
  }
  out.commit();
}

void write_reference_csv(const std::filesystem::path& path, const ScenarioConfig& c, const TruthModel& truth,
                         Span span) {
  const ReferenceConfig& ref = c.reference;
  std::mt19937_64 rng(stream_seed(c.seed, Stream::Reference));
  const double dt = 1.0 / ref.rate_hz;
  std::vector<GaussMarkov> noise;
  for (int k = 0; k < 3; ++k) noise.emplace_back(ref.position_sigma_m, ref.correlation_s, rng);
  for (int k = 0; k < 3; ++k) noise.emplace_back(ref.attitude_sigma_rad, ref.correlation_s, rng);
  CsvStream out(path);
  out.text("# tmls simulate: reference trajectory (GNSS/INS-like, Gauss-Markov noise), evaluation only\n");
  out.text("time_s,east_m,north_m,height_m,heading_deg,pitch_deg,roll_deg\n");
  for (std::uint64_t k = 0;; ++k) {
    const double t = span.begin_s + static_cast<double>(k) * dt;
    if (t > span.end_s + 1e-9) break;
    const Pose p = truth.pose(t);
    double nz[6];
    for (int i = 0; i < 6; ++i) nz[i] = noise[static_cast<std::size_t>(i)].next(dt);
    double heading_deg = rad_to_deg(wrap_two_pi(p.attitude.heading + nz[3]));
    if (heading_deg >= 359.999995) heading_deg = 0.0;
    out.row("{:.6f},{:.4f},{:.4f},{:.4f},{:.5f},{:.5f},{:.5f}\n", t, p.position_nav.x() + nz[0],
            p.position_nav.y() + nz[1], p.position_nav.z() + nz[2], heading_deg,
            rad_to_deg(p.attitude.pitch + nz[4]), rad_to_deg(p.attitude.roll + nz[5]));
  }
  out.commit();
}

void write_truth_trajectory_csv(const std::filesystem::path& path, const TruthModel& truth, Span span,
                                double interval_s) {
  CsvStream out(path);
  out.text("# tmls simulate: exact trajectory of b (SPEC 4)\n");
  out.text("time_s,east_m,north_m,height_m,heading_deg,pitch_deg,roll_deg,chainage_m\n");
  for (std::uint64_t k = 0;; ++k) {
    const double t = span.begin_s + static_cast<double>(k) * interval_s;
    if (t > span.end_s + 1e-9) break;
    const Pose p = truth.pose(t);
    double heading_deg = rad_to_deg(p.attitude.heading);
    if (heading_deg >= 359.999999995) heading_deg = 0.0;
    out.row("{:.6f},{:.6f},{:.6f},{:.6f},{:.9f},{:.9f},{:.9f},{:.6f}\n", t, p.position_nav.x(), p.position_nav.y(),
            p.position_nav.z(), heading_deg, rad_to_deg(p.attitude.pitch), rad_to_deg(p.attitude.roll),
            p.chainage_m);
  }
  out.commit();
}

Vec3 scanner_point(const TruthModel& truth, const CalibrationSetup& cal, const Vec3& point_nav, double t) {
  // SPEC 1: p_n = r_n + C_b^n (l_b + C_s^b p_s)  =>  p_s = C_b^s (C_n^b (p_n - r_n) - l_b).
  const Pose p = truth.pose(t);
  const Mat3 R_body_scanner = R_parent_from_mounting(cal.scanner_boresight);
  return R_body_scanner.transpose() *
         (p.R_nav_body.transpose() * (point_nav - p.position_nav) - cal.scanner_lever_arm_body);
}

double crossing_time(const TruthModel& truth, const CalibrationSetup& cal, const Vec3& point_nav, Span span) {
  auto x = [&](double t) { return scanner_point(truth, cal, point_nav, t).x(); };
  double a = span.begin_s, b = span.end_s;
  double xa = x(a), xb = x(b);
  if (xa < 0.0 || xb > 0.0) return -1.0;  // behind at the start or still ahead at the end
  for (int it = 0; it < 100 && b - a > 1e-10; ++it) {
    const double m = 0.5 * (a + b);
    const double xm = x(m);
    if (xm > 0.0) {
      a = m;
      xa = xm;
    } else {
      b = m;
      xb = xm;
    }
  }
  return xa - xb != 0.0 ? a + (b - a) * xa / (xa - xb) : 0.5 * (a + b);
}

std::vector<MeasuredTarget> place_and_measure_targets(const ScenarioConfig& c, const TruthModel& truth,
                                                      const Tunnel& tunnel) {
  const TotalStationConfig& ts = c.total_station;
  std::mt19937_64 rng(stream_seed(c.seed, Stream::TotalStation));
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<MeasuredTarget> out;
  const Span moving{truth.motion().motion_begin_s() - c.scanner.record_static_s,
                    truth.motion().motion_end_s() + c.scanner.record_static_s};
  for (const TargetPlacement& placement : c.targets) {
    MeasuredTarget m;
    const double s = truth.s_of_chainage(placement.chainage_m);
    m.truth = tunnel.place_target(placement, s);
    // Polar measurement from a station on the track centre line station_distance_m back
    // (1 mm + 2 ppm in range, 0.5" in both angles).
    const Vec3 station = truth.alignment().position(s - ts.station_distance_m) + Vec3(0.0, 0.0, ts.station_height_m);
    const Vec3 v = m.truth.centre_nav - station;
    const double range = v.norm();
    const double hz = std::atan2(v.x(), v.y());
    const double el = std::asin(v.z() / range);
    const double sigma_range = ts.range_sigma_m + ts.range_sigma_ppm * 1e-6 * range;
    const double r2 = range + sigma_range * n(rng);
    const double hz2 = hz + ts.angle_sigma_rad * n(rng);
    const double el2 = el + ts.angle_sigma_rad * n(rng);
    m.measured_nav = station + r2 * Vec3(std::sin(hz2) * std::cos(el2), std::cos(hz2) * std::cos(el2), std::sin(el2));
    const double sigma_angle_m = range * ts.angle_sigma_rad;
    m.sigma_m = std::sqrt((sigma_range * sigma_range + 2.0 * sigma_angle_m * sigma_angle_m) / 3.0);
    m.crossing_time_s = crossing_time(truth, c.calibration, m.truth.centre_nav, moving);
    out.push_back(m);
  }
  return out;
}

void write_targets_csv(const std::filesystem::path& path, const std::vector<MeasuredTarget>& targets) {
  CsvStream out(path);
  out.text("# tmls simulate: total-station coordinates of the target centres (SPEC 2 targets)\n");
  out.text("id,east_m,north_m,height_m,role,sigma_m\n");
  for (const MeasuredTarget& t : targets) {
    out.row("{},{:.4f},{:.4f},{:.4f},{},{:.4f}\n", t.truth.placement.id, t.measured_nav.x(), t.measured_nav.y(),
            t.measured_nav.z(), t.truth.placement.control ? "control" : "check", t.sigma_m);
  }
  out.commit();
}

void write_truth_targets_csv(const std::filesystem::path& path, const std::vector<MeasuredTarget>& targets) {
  CsvStream out(path);
  out.text("# tmls simulate: exact target centres (SPEC 4); crossing_time_s in survey time, -1 = not passed\n");
  out.text("id,east_m,north_m,height_m,role,chainage_m,side,crossing_time_s\n");
  for (const MeasuredTarget& t : targets) {
    out.row("{},{:.6f},{:.6f},{:.6f},{},{:.6f},{},{:.6f}\n", t.truth.placement.id, t.truth.centre_nav.x(),
            t.truth.centre_nav.y(), t.truth.centre_nav.z(), t.truth.placement.control ? "control" : "check",
            t.truth.placement.chainage_m, t.truth.placement.side == TargetSide::Left ? "left" : "right",
            t.crossing_time_s);
  }
  out.commit();
}

void write_target_observations_csv(const std::filesystem::path& path, const ScenarioConfig& c,
                                   const TruthModel& truth, const std::vector<MeasuredTarget>& targets) {
  std::mt19937_64 rng(stream_seed(c.seed, Stream::Picks));
  std::normal_distribution<double> n(0.0, 1.0);
  CsvStream out(path);
  out.text("# tmls simulate: target centres in s at their crossing (SPEC 2 target_observations), scanner time\n");
  out.text("id,time_s,x_m,y_m,z_m\n");
  for (const MeasuredTarget& t : targets) {
    const double dy = c.scanner.pick_noise_m * n(rng), dz = c.scanner.pick_noise_m * n(rng);
    if (t.crossing_time_s < 0.0) continue;
    const Vec3 p = scanner_point(truth, c.calibration, t.truth.centre_nav, t.crossing_time_s);
    out.row("{},{:.6f},{:.5f},{:.5f},{:.5f}\n", t.truth.placement.id,
            t.crossing_time_s - c.calibration.scanner_time_offset_s, p.x(), p.y() + dy, p.z() + dz);
  }
  out.commit();
}

}  // namespace tmls::sim
