// The inclinometer in motion (docs/estimator.md section 16): the windows of steady
// travel, the compensation for the along-track acceleration, and the observation's
// Jacobian against finite differences of the physical model.
#include "tmls/nav/inclinometer_motion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "tmls/core/angles.hpp"
#include "tmls/nav/filter_model.hpp"
#include "tmls/nav/observation_sites.hpp"
#include "tmls/nav/solver.hpp"
#include "tmls/nav/synthetic.hpp"

namespace tmls::nav {
namespace {

constexpr double kG = kStandardGravity_m_s2;

// A steady run: speed v0 + a t from t = 0 at a constant pitch p, the odometer at
// 100 Hz, the inclinometer at 50 Hz reading the tilt of the specific force (a + g sin p
// along x, g cos p along z) plus its true zero, delayed by `lag` s (its time constant;
// the readings are those of `lag` s before, exact for a constant a).
struct Run {
  OdometerSeries odometer;
  InclinometerSeries inclinometer;
};
Run steady_run(double v0, double a, double pitch, double true_zero, double duration, double lag) {
  Run r;
  for (int k = 0; k * 0.01 <= duration; ++k) {
    const double t = k * 0.01;
    r.odometer.time_s.push_back(t);
    r.odometer.distance_m.push_back(v0 * t + 0.5 * a * t * t);
  }
  const double theta = std::atan2(a + kG * std::sin(pitch), kG * std::cos(pitch));
  for (int k = 0; k * 0.02 <= duration + lag; ++k) {
    r.inclinometer.time_s.push_back(k * 0.02);
    r.inclinometer.roll_rad.push_back(0.0);
    r.inclinometer.pitch_rad.push_back(theta + true_zero);
  }
  return r;
}

// The observation z = IMU pitch - compensated inclinometer pitch of the first window,
// as a function of the IMU's pitch error and the declared zero's error (eq. 16.5).
double observed(double v0, double a, double pitch, double true_zero, double pitch_error, double zero_error) {
  const Run r = steady_run(v0, a, pitch, true_zero, 10.0, 0.3);
  InclinometerMotionOptions o;
  o.max_acceleration_m_s2 = 1.0;
  const std::vector<MovingTilt> w =
      find_moving_tilts(r.odometer, 0.0, r.inclinometer, true_zero + zero_error, 0.3, 0.0, 10.0, o);
  EXPECT_FALSE(w.empty());
  if (w.empty()) return 0.0;
  return (pitch + pitch_error) - w.front().incl_pitch_rad;
}

TEST(InclinometerMotion, CompensatedPitchIsTheBodyPitchAtAnyAcceleration) {
  for (double a : {-0.3, -0.05, 0.0, 0.02, 0.3}) {
    for (double p : {-0.03, 0.0, 0.02}) {
      const double theta = std::atan2(a + kG * std::sin(p), kG * std::cos(p));
      EXPECT_NEAR(compensated_pitch(std::tan(theta), a), p, 1e-7) << a << " " << p;
      if (a != 0.0) {
        EXPECT_GT(std::abs(theta - p), 1e-3);  // uncompensated it would be wrong
      }
    }
  }
}

TEST(InclinometerMotion, ObservationIsPitchErrorPlusZeroErrorWithTheFilterModelsJacobian) {
  const double v0 = 1.0, a = 0.04, p = 0.015, zero = 3e-4;
  // Without errors the compensated window reads the body pitch.
  EXPECT_NEAR(observed(v0, a, p, zero, 0.0, 0.0), 0.0, 1e-9);
  // Finite differences of the physical model against the rows site_rows gives (the
  // zero enters through the tilt's tangent: its derivative is 1 to within
  // theta^2 - p^2, 1.4e-4 here).
  const double h = 1e-5;
  const double dz_dpitch = (observed(v0, a, p, zero, h, 0.0) - observed(v0, a, p, zero, -h, 0.0)) / (2 * h);
  const double dz_dzero = (observed(v0, a, p, zero, 0.0, h) - observed(v0, a, p, zero, 0.0, -h)) / (2 * h);
  SurveyConfig config;
  SolverOptions options;
  const FilterModel m = make_models(Method::Default, config, options, {}, true).front();
  ASSERT_TRUE(m.has_state(ErrorState::inclinometer_zero));
  Site s;
  s.kind = SiteKind::MovingPitch;
  s.pitch_observed = 1e-4;
  s.pitch_sigma = 2e-5;
  MatX H, R;
  VecX z;
  site_rows(m, s, Vec3::Zero(), 0.0, 0.0, H, z, R);
  ASSERT_EQ(H.rows(), 1);
  EXPECT_NEAR(H(0, m.col(ErrorState::pitch)), dz_dpitch, 1e-4);
  EXPECT_NEAR(H(0, m.col(ErrorState::pitch_wander)), dz_dpitch, 1e-4);  // the pitch error is the sum of both
  EXPECT_NEAR(H(0, m.col(ErrorState::inclinometer_zero)), dz_dzero, 5e-4);
  EXPECT_NEAR(H.row(0).cwiseAbs().sum(), 3.0, 1e-12);  // no other state
  EXPECT_DOUBLE_EQ(z(0), s.pitch_observed);
  EXPECT_DOUBLE_EQ(R(0, 0), s.pitch_sigma * s.pitch_sigma);
  // A static span observes the same sum.
  s.kind = SiteKind::StaticPitch;
  site_rows(m, s, Vec3::Zero(), 0.0, 0.0, H, z, R);
  EXPECT_DOUBLE_EQ(H(0, m.col(ErrorState::inclinometer_zero)), 1.0);
  // The paper's filters carry no inclinometer in motion.
  for (const FilterModel& pm : make_models(Method::Paper, config, options, {}, true))
    EXPECT_FALSE(pm.has_state(ErrorState::inclinometer_zero));
}

TEST(InclinometerMotion, WindowsOnlyInSteadyTravelWithTheTimeConstantsDelay) {
  // 5 s standing, a 0.3 m/s^2 ramp to 1.2 m/s (4 s), 20 s cruise.
  OdometerSeries odo;
  InclinometerSeries inc;
  auto d = [](double t) {
    if (t < 5.0) return 0.0;
    if (t < 9.0) return 0.15 * (t - 5.0) * (t - 5.0);
    return 2.4 + 1.2 * (t - 9.0);
  };
  auto acc = [](double t) { return t >= 5.0 && t < 9.0 ? 0.3 : 0.0; };
  for (int k = 0; k * 0.01 <= 29.0; ++k) {
    odo.time_s.push_back(k * 0.01 - 0.02);  // odometer time = survey time - offset, offset 0.02 s
    odo.distance_m.push_back(d(k * 0.01));
  }
  const double tau = 0.3;
  for (int k = 0; k * 0.02 <= 29.0; ++k) {
    const double t = k * 0.02;
    inc.time_s.push_back(t);
    inc.roll_rad.push_back(0.0);
    inc.pitch_rad.push_back(std::atan(acc(t - tau) / kG));  // level track, the delayed acceleration
  }
  const std::vector<MovingTilt> w = find_moving_tilts(odo, 0.02, inc, 0.0, tau, 0.0, 29.0, {});
  ASSERT_GE(w.size(), 7u);
  for (const MovingTilt& m : w) {
    EXPECT_GE(m.window.begin_s, 9.0 - 0.25);  // none in the ramp (the speed's half window)
    EXPECT_NEAR(m.acceleration_m_s2, 0.0, 1e-9);
    EXPECT_NEAR(m.incl_pitch_rad, 0.0, 1e-9);
    EXPECT_GE(m.incl_samples, 100u);
  }
  // The ramp is seen with a larger acceleration bound: compensated to the level track.
  InclinometerMotionOptions o;
  o.max_acceleration_m_s2 = 0.5;
  o.min_speed_m_s = 0.1;
  o.window_s = 1.0;
  bool ramp = false;
  for (const MovingTilt& m : find_moving_tilts(odo, 0.02, inc, 0.0, tau, 0.0, 29.0, o))
    if (m.window.begin_s > 5.3 && m.window.end_s < 8.7) {
      ramp = true;
      EXPECT_NEAR(m.acceleration_m_s2, 0.3, 1e-6);
      EXPECT_NEAR(m.incl_pitch_rad, 0.0, 1e-6);
    }
  EXPECT_TRUE(ramp);
  o.enabled = false;
  EXPECT_TRUE(find_moving_tilts(odo, 0.02, inc, 0.0, tau, 0.0, 29.0, o).empty());
}

TEST(InclinometerMotion, SolverEstimatesAWrongDeclaredZero) {
  SyntheticOptions o;
  o.imu_rate_hz = 50.0;
  o.odometer_rate_hz = 50.0;
  o.inclinometer_noise_rad = deg_to_rad(0.002);
  SyntheticSurvey s = make_synthetic_survey(o);
  const double wrong = deg_to_rad(0.01);
  s.config.calibration.inclinometer_zero_pitch_rad += wrong;  // declared - true
  s.config.sensors.inclinometer_zero_sigma_rad = deg_to_rad(0.02);
  const SolverResult r = solve_trajectory(s.config, s.data, s.observations, SolverOptions{});
  const EstimatedQuantity& z = r.statistics.inclinometer_zero_pitch_rad;
  ASSERT_TRUE(z.estimated);
  EXPECT_NEAR(z.value, o.inclinometer_zero_pitch_rad, 3.0 * z.sigma);
  EXPECT_LT(z.sigma, wrong / 4.0);
  EXPECT_TRUE(z.significant());
  bool warned = false;
  for (const std::string& w : r.warnings) warned = warned || w.find("inclinometer zero") != std::string::npos;
  EXPECT_TRUE(warned);
}

}  // namespace
}  // namespace tmls::nav
