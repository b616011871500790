// Wheel slips in the odometer (docs/estimator.md section 15): the smooth-motion test
// on synthetic odometer series with known steps, starts and stops.
#include "tmls/nav/odometer_slips.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "tmls/core/angles.hpp"

namespace tmls::nav {
namespace {

// A slip as the wheel counts it: `size` (> 0 a spin) spread over `duration` from
// `begin`, in the given shape.
struct Step {
  double begin_s, size_m, duration_s;
  bool cosine = true;  // else linear
  double at(double t) const {
    const double u = std::clamp((t - begin_s) / duration_s, 0.0, 1.0);
    return size_m * (cosine ? 0.5 * (1.0 - std::cos(kPi * u)) : u);
  }
  double middle_s() const { return begin_s + 0.5 * duration_s; }
};

// A trolley's run: `rest` s standing, a cosine start ramp to `speed` of mean
// acceleration `accel`, a cruise with 3 % speed changes (23 s and 9.4 s periods), the
// same ramp down, `rest` s standing; odometer at 100 Hz in ticks of 0.3 mm with the
// given steps.
struct TrolleyRun {
  OdometerSeries odometer;        // as counted
  OdometerSeries body;            // without the steps, unquantised
  double start_s, stop_s;         // the ramps' middles
};
TrolleyRun run(double cruise_s, double speed, double accel, const std::vector<Step>& steps, double rest = 10.0) {
  TrolleyRun r;
  const double ramp = speed / accel;
  const double w1 = kTwoPi / 23.0, w2 = kTwoPi / 9.43, a = 0.03;
  auto cruise = [&](double u) {
    return speed * (u + a * (1.0 - std::cos(w1 * u)) / w1 + 0.5 * a * (1.0 - std::cos(w2 * u)) / w2);
  };
  auto cruise_speed = [&](double u) { return speed * (1.0 + a * std::sin(w1 * u) + 0.5 * a * std::sin(w2 * u)); };
  const double v_end = cruise_speed(cruise_s), ramp_down = v_end / accel;
  const double t1 = rest, t2 = t1 + ramp, t3 = t2 + cruise_s, t4 = t3 + ramp_down, t_end = t4 + rest;
  auto body = [&](double t) {
    if (t <= t1) return 0.0;
    if (t < t2) return 0.5 * speed * ((t - t1) - ramp / kPi * std::sin(kPi * (t - t1) / ramp));
    const double d2 = 0.5 * speed * ramp;
    if (t < t3) return d2 + cruise(t - t2);
    const double d3 = d2 + cruise(cruise_s);
    if (t < t4) return d3 + 0.5 * v_end * ((t - t3) + ramp_down / kPi * std::sin(kPi * (t - t3) / ramp_down));
    return d3 + 0.5 * v_end * ramp_down;
  };
  constexpr double tick = 0.0003;
  for (int k = 0; k * 0.01 <= t_end; ++k) {
    const double t = k * 0.01, d = body(t);
    double counted = d;
    for (const Step& s : steps) counted += s.at(t);
    r.body.time_s.push_back(t);
    r.body.distance_m.push_back(d);
    r.odometer.time_s.push_back(t);
    r.odometer.distance_m.push_back(tick * std::floor(counted / tick));
  }
  r.start_s = t1 + 0.5 * ramp;
  r.stop_s = t3 + 0.5 * ramp_down;
  return r;
}

TEST(OdometerSlips, ASpinAndASkidAreFoundWithTheirSizeAndRemoved) {
  // A spin of 12 mm in cruise, a skid of 7 mm in the stop ramp, a spin of 5 mm in the
  // start ramp (cosine steps over 0.2 s, as the wheel of a trolley spins or skids).
  const TrolleyRun clean = run(60.0, 1.0, 0.15, {});
  const std::vector<Step> steps = {{clean.start_s - 1.0, 0.005, 0.2}, {40.0, 0.012, 0.2}, {clean.stop_s + 0.7, -0.007, 0.2}};
  const TrolleyRun r = run(60.0, 1.0, 0.15, steps);
  const std::vector<OdometerSlip> slips = find_odometer_slips(r.odometer, OdometerSlipOptions{});
  ASSERT_EQ(slips.size(), steps.size());
  for (std::size_t i = 0; i < steps.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_NEAR(slips[i].time_s, steps[i].middle_s(), 0.03);
    EXPECT_GT(slips[i].sigma_m, 0.0);
    EXPECT_LT(slips[i].sigma_m, 0.0003);
    EXPECT_NEAR(slips[i].size_m, steps[i].size_m, 3.0 * slips[i].sigma_m);
    EXPECT_LE(slips[i].begin_s, steps[i].begin_s);
    EXPECT_GE(slips[i].end_s, steps[i].begin_s + steps[i].duration_s);
  }
  // Removed: the odometer follows the body's distance again, to the ticks and the
  // steps' sigmas, and the total is the body's.
  const OdometerSeries fixed = remove_odometer_slips(r.odometer, slips, OdometerSlipOptions{});
  ASSERT_EQ(fixed.size(), r.odometer.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < fixed.size(); ++k) worst = std::max(worst, std::abs(fixed.distance_m[k] - r.body.distance_m[k]));
  EXPECT_LT(worst, 0.001);
  EXPECT_NEAR(fixed.distance_m.back(), r.body.distance_m.back(), 0.0005);
  // Left in, the run is 10 mm long.
  EXPECT_NEAR(r.odometer.distance_m.back() - r.body.distance_m.back(), 0.010, 0.0005);
}

TEST(OdometerSlips, ASlipOfAnyShapeWithinTheGapIsSeenWhole) {
  // A skid spread linearly over 0.35 s: not the cosine, still within 2g = 0.4 s.
  const std::vector<Step> steps = {{30.0, -0.009, 0.35, false}};
  const TrolleyRun r = run(40.0, 0.8, 0.15, steps);
  const std::vector<OdometerSlip> slips = find_odometer_slips(r.odometer, OdometerSlipOptions{});
  ASSERT_EQ(slips.size(), 1u);
  EXPECT_NEAR(slips[0].size_m, -0.009, 3.0 * slips[0].sigma_m);
  EXPECT_NEAR(slips[0].time_s, steps[0].middle_s(), 0.03);
}

TEST(OdometerSlips, NoFalseAlarmOnStartsStopsAndSpeedChanges) {
  // Ramps of 0.15 and 0.3 m/s^2 mean acceleration (jerk steps of 0.11 and 0.44 m/s^3
  // where they begin and end), at 1 and 1.5 m/s.
  for (const double accel : {0.15, 0.3})
    for (const double speed : {1.0, 1.5}) {
      SCOPED_TRACE(accel * 100 + speed);
      const TrolleyRun r = run(60.0, speed, accel, {});
      EXPECT_TRUE(find_odometer_slips(r.odometer, OdometerSlipOptions{}).empty());
    }
  // A step below min_step is not named.
  const TrolleyRun small = run(30.0, 1.0, 0.15, {{25.0, 0.0015, 0.2}});
  EXPECT_TRUE(find_odometer_slips(small.odometer, OdometerSlipOptions{}).empty());
  // Switched off.
  OdometerSlipOptions off;
  off.min_step_m = 0.0;
  const TrolleyRun big = run(30.0, 1.0, 0.15, {{25.0, 0.02, 0.2}});
  EXPECT_TRUE(find_odometer_slips(big.odometer, off).empty());
  EXPECT_EQ(find_odometer_slips(big.odometer, OdometerSlipOptions{}).size(), 1u);
}

TEST(OdometerSlips, OptionsAreValidated) {
  std::string err;
  EXPECT_TRUE(OdometerSlipOptions{}.validate(&err));
  OdometerSlipOptions o;
  o.stride_s = 0.2;  // more than g / 2: a short slip could straddle every gap
  EXPECT_FALSE(o.validate(&err));
  EXPECT_NE(err.find("stride_s"), std::string::npos);
  o = {};
  o.window_s = 0.0;
  EXPECT_FALSE(o.validate(&err));
}

}  // namespace
}  // namespace tmls::nav
