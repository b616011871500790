#include "tmls/sim/odometer.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "tmls/core/angles.hpp"
#include "tmls/sim/csv_stream.hpp"
#include "tmls/sim/quantise.hpp"

namespace tmls::sim {

double wheel_turn_increment(const Mat3& R_nav_body_from, const Mat3& R_nav_body_to, const Vec3& lever_arm_body) {
  const Eigen::AngleAxisd turn(Mat3(R_nav_body_from.transpose() * R_nav_body_to));
  const Vec3 theta_body = turn.angle() * turn.axis();
  return theta_body.cross(lever_arm_body).x();
}

double slip_event_offset(const std::vector<SlipEvent>& events, double t) {
  double sum = 0.0;
  for (const SlipEvent& e : events) {
    if (t <= e.time_s) continue;
    const double u = e.duration_s > 0.0 ? std::min(1.0, (t - e.time_s) / e.duration_s) : 1.0;
    sum += e.size_m * 0.5 * (1.0 - std::cos(kPi * u));
  }
  return sum;
}

std::vector<SlipEvent> make_slip_events(const ScenarioConfig& c, const MotionProfile& motion) {
  const OdometerConfig& o = c.odometer;
  auto chainage = [&](double t) {
    return c.survey.start_chainage_m + c.survey.chainage_direction * motion.distance(t);
  };
  std::vector<SlipEvent> out;
  for (const OdometerSlip& g : o.slip_events) out.push_back({"given", g.time_s, chainage(g.time_s), g.size_m, g.duration_s});
  // Their own stream: drawing events does not shift the odometer noise.
  std::mt19937_64 rng(stream_seed(c.seed, Stream::Odometer, 1));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto size = [&] { return o.slip_size_min_m + (o.slip_size_max_m - o.slip_size_min_m) * unit(rng); };
  auto draw = [&](const char* kind, int count, double begin_s, double end_s, int sign) {
    for (int k = 0; k < count; ++k) {
      const double t = begin_s + (end_s - begin_s) * unit(rng);
      const double magnitude = size();
      const int s = sign != 0 ? sign : (unit(rng) < 0.5 ? -1 : 1);
      out.push_back({kind, t, chainage(t), s * magnitude, o.slip_duration_s});
    }
  };
  // Inside the ramps (where the wheel moves), away from their ends.
  const double ramp_up = motion.cruise_begin_s() - motion.motion_begin_s();
  const double ramp_down = motion.motion_end_s() - motion.cruise_end_s();
  draw("start", o.slips_at_start, motion.motion_begin_s() + 0.3 * ramp_up, motion.motion_begin_s() + 0.8 * ramp_up, 1);
  draw("stop", o.slips_at_stop, motion.cruise_end_s() + 0.2 * ramp_down, motion.cruise_end_s() + 0.6 * ramp_down, -1);
  draw("wet_rail", o.slips_on_wet_rail, motion.cruise_begin_s(), motion.cruise_end_s(), 0);
  std::sort(out.begin(), out.end(), [](const SlipEvent& a, const SlipEvent& b) { return a.time_s < b.time_s; });
  return out;
}

void write_odometer_csv(const std::filesystem::path& path, const std::filesystem::path& truth_path,
                        const ScenarioConfig& c, const TruthModel& truth, const InjectedErrors& e, Span span) {
  const OdometerConfig& odo = c.odometer;
  std::mt19937_64 rng(stream_seed(c.seed, Stream::Odometer));
  std::normal_distribution<double> n(0.0, 1.0);
  std::mt19937_64 scale_rng(stream_seed(c.seed, Stream::OdometerScale));
  GaussMarkov scale_wander(odo.scale_wander_sigma, odo.scale_wander_correlation_s, scale_rng);
  const bool wanders = odo.scale_wander_sigma > 0.0 || odo.scale_wear_per_km != 0.0;
  const MotionProfile& motion = truth.motion();
  const Vec3& lever = c.calibration.odometer_lever_arm_body;
  const bool off_centre = !lever.isZero(0.0);
  const double dt = 1.0 / odo.rate_hz;
  CsvStream out(path);
  out.text("# tmls simulate: cumulative odometer distance (SPEC 2 odometer); errors in truth/params.toml\n");
  out.text("time_s,distance_m\n");
  CsvStream truth_out(truth_path);
  truth_out.text("# tmls simulate: the odometer's truth at survey time (docs/simulator.md \"Odometer\")\n");
  truth_out.text("time_s,track_distance_m,wheel_distance_m,counted_minus_run_m,scale_error\n");
  double previous_truth_t = 0.0, slip = 0.0, previous_d = 0.0, turn = 0.0, wander_sum = 0.0, previous_x = 0.0, previous_t = 0.0;
  Mat3 previous_R = truth.pose(0.0).R_nav_body;
  for (std::uint64_t k = 0;; ++k) {
    const double t = span.begin_s + static_cast<double>(k) * dt;  // odometer time
    if (t > span.end_s + 1e-9) break;
    // Survey time of the distance read at t: the stamps are offset, the reading lags.
    const double t_sensed = std::clamp(t + c.calibration.odometer_time_offset_s - odo.latency_s, 0.0, span.end_s);
    const double d = motion.distance(t_sensed);
    const double step = d - previous_d;
    previous_d = d;
    if (step > 0.0) {
      if (std::abs(motion.acceleration(t_sensed)) > 0.02) slip += odo.slip_while_accelerating * step;
      slip += odo.slip_random_walk_m_per_sqrt_m * std::sqrt(step) * n(rng);
    }
    if (off_centre) {  // SPEC 2: the wheel's velocity is that of the track centre plus omega x l
      const Mat3 R = truth.pose(t_sensed).R_nav_body;
      turn += wheel_turn_increment(previous_R, R, lever);
      previous_R = R;
    }
    const double events = e.slips.empty() ? 0.0 : slip_event_offset(e.slips, t_sensed);
    const double x = d + turn - slip + events;
    double eps = 0.0;
    if (wanders) {
      eps = scale_wander.next(std::max(0.0, t_sensed - previous_t)) + odo.scale_wear_per_km * d / 1000.0;
      wander_sum += eps * (x - previous_x);
    }
    previous_x = x;
    previous_t = t_sensed;
    // SPEC 1: grid distance = k * ground distance, so the wheel reads grid / k.
    const double reading = ((1.0 + e.odometer_scale_error) * x + wander_sum) / c.survey.grid_scale_factor;
    out.row("{:.6f},{:.5f}\n", t, quantise(reading, odo.resolution_m));
    if (k % 10 == 0 && (k == 0 || t_sensed > previous_truth_t)) {
      previous_truth_t = t_sensed;
      truth_out.row("{:.6f},{:.6f},{:.6f},{:.6f},{:.9e}\n", t_sensed, d, d + turn, events - slip,
                    e.odometer_scale_error + eps);
    }
  }
  out.commit();
  truth_out.commit();
}

}  // namespace tmls::sim
