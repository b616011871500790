#include "tmls/nav/dead_reckoning.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "nav_test_util.hpp"
#include "tmls/core/angles.hpp"
#include "tmls/nav/synthetic.hpp"

namespace tmls::nav {
namespace {

SyntheticOptions error_free() {
  SyntheticOptions o;
  o.heading_error_rad = o.gyro_z_bias_rad_s = o.pitch_error_rad = o.gyro_y_bias_rad_s = 0.0;
  o.roll_error_rad = o.roll_drift_rad_s = o.odometer_scale = 0.0;
  return o;
}

double max_position_error(const Trajectory& a, const Trajectory& truth) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    worst = std::max(worst, (a.position_nav[i] - (truth.position_nav[i] - truth.position_nav[0])).norm());
  return worst;
}

TEST(DeadReckoning, ErrorFreeArcOnAGradeIsSecondOrderExact) {
  SyntheticOptions o = error_free();
  const SyntheticSurvey s = make_synthetic_survey(o);
  const Trajectory dr = dead_reckon(s.config, s.data);
  ASSERT_EQ(dr.size(), s.truth.size());
  // Trapezoid on the forward axis: the chord error of a 5 mm step on a 400 m arc is
  // ~ ds^3 k^2 / 24 per step; the odometer interpolation dominates, still < 0.05 mm.
  EXPECT_LT(max_position_error(dr, s.truth), 5e-5);
}

TEST(DeadReckoning, FirstOrderEulerWouldBeWorseThanTheTrapezoid) {
  SyntheticOptions o = error_free();
  o.imu_rate_hz = 10.0;
  o.odometer_rate_hz = 10.0;
  o.arc_curvature_per_m = 1.0 / 100.0;
  const SyntheticSurvey s = make_synthetic_survey(o);
  const Trajectory dr = dead_reckon(s.config, s.data);
  // Euler on the same input: r(j) = r(j-1) + ds f(j-1).
  Vec3 r = Vec3::Zero();
  double euler_worst = 0.0;
  for (std::size_t j = 1; j < dr.size(); ++j) {
    const double ds = dr.chainage_m[j] - dr.chainage_m[j - 1];
    r += ds * R_nav_from_attitude(dr.attitude[j - 1]).col(0);
    euler_worst = std::max(euler_worst, (r - (s.truth.position_nav[j] - s.truth.position_nav[0])).norm());
  }
  const double trapezoid_worst = max_position_error(dr, s.truth);
  EXPECT_LT(trapezoid_worst, 0.01 * euler_worst);
}

TEST(DeadReckoning, MountingIsRemovedFromTheInsAttitude) {
  SyntheticOptions o = error_free();
  o.imu_mounting = MountingAngles{deg_to_rad(0.3), deg_to_rad(-0.5), deg_to_rad(1.2)};
  const SyntheticSurvey s = make_synthetic_survey(o);
  const Trajectory dr = dead_reckon(s.config, s.data);
  for (std::size_t i = 0; i < dr.size(); i += 500) {
    EXPECT_NEAR(wrap_pi(dr.attitude[i].heading - s.truth.attitude[i].heading), 0.0, 1e-9);
    EXPECT_NEAR(dr.attitude[i].pitch, s.truth.attitude[i].pitch, 1e-9);
    EXPECT_NEAR(dr.attitude[i].roll, s.truth.attitude[i].roll, 1e-9);
  }
  EXPECT_LT(max_position_error(dr, s.truth), 5e-5);
}

TEST(DeadReckoning, HeadingWrapAndReversing) {
  SyntheticOptions o = error_free();
  o.heading0_deg = 359.0;  // the right-hand arc turns through North
  o.arc_curvature_per_m = 1.0 / 200.0;
  o.reverse_segment = true;
  const SyntheticSurvey s = make_synthetic_survey(o);
  const Trajectory dr = dead_reckon(s.config, s.data);
  EXPECT_LT(max_position_error(dr, s.truth), 5e-5);
  bool fell = false;
  for (std::size_t i = 1; i < dr.size(); ++i) fell = fell || dr.chainage_m[i] < dr.chainage_m[i - 1] - 1e-6;
  EXPECT_TRUE(fell) << "chainage falls while backing up (SPEC 1)";
  bool wrapped = false;
  for (const Attitude& a : dr.attitude) wrapped = wrapped || a.heading < deg_to_rad(1.0);
  EXPECT_TRUE(wrapped);
}

TEST(DeadReckoning, GridScaleFactorAndChainageDirection) {
  SyntheticOptions o = error_free();
  SyntheticSurvey s = make_synthetic_survey(o);
  s.config.survey.grid_scale_factor = 0.9996;
  s.config.survey.chainage_direction = -1;
  s.config.survey.start_chainage_m = 1000.0;
  const Trajectory dr = dead_reckon(s.config, s.data);
  const double L = s.truth.chainage_m.back();
  EXPECT_NEAR(dr.chainage_m.back(), 1000.0 - 0.9996 * L, 1e-6);
  const Vec3 truth_span = s.truth.position_nav.back() - s.truth.position_nav.front();
  EXPECT_NEAR((dr.position_nav.back() - dr.position_nav.front()).norm(), 0.9996 * truth_span.norm(), 1e-4);
}

TEST(DeadReckoning, GapsAreWarned) {
  SyntheticSurvey s = make_synthetic_survey(error_free());
  OdometerSeries& od = s.data.odometer;
  // Drop 3 s of odometer samples in the middle.
  const std::size_t a = od.size() / 2, b = a + 300;
  od.time_s.erase(od.time_s.begin() + static_cast<long>(a), od.time_s.begin() + static_cast<long>(b));
  od.distance_m.erase(od.distance_m.begin() + static_cast<long>(a), od.distance_m.begin() + static_cast<long>(b));
  testing::RecordingFeedback fb;
  const Trajectory dr = dead_reckon(s.config, s.data, fb);
  EXPECT_TRUE(fb.warned("odometer gap"));
  EXPECT_EQ(dr.size(), s.data.imu.size());
}

TEST(DeadReckoning, StreamsAreBitIdentical) {
  const SyntheticSurvey s = make_synthetic_survey(SyntheticOptions{});
  DeadReckoningStream a(s.data.imu, s.data.odometer, Mat3::Identity(), 1.0);
  DeadReckoningStream b(s.data.imu, s.data.odometer, Mat3::Identity(), 1.0);
  while (a.next()) {
    ASSERT_TRUE(b.next());
    ASSERT_EQ(a.current().position_nav, b.current().position_nav);
  }
}

}  // namespace
}  // namespace tmls::nav

namespace tmls::nav {
namespace {

// SPEC 2: ds = ds_wheel - y d(heading). A wheel on the left rail (y = +0.75 m) of a
// right-hand arc runs on the outer rail and counts y * (heading change) more.
TEST(DeadReckoning, WheelOnTheLeftRailIsBroughtToTheTrackCentre) {
  SyntheticOptions o = error_free();
  o.arc_curvature_per_m = 1.0 / 200.0;   // 100 m of arc: 0.5 rad
  o.odometer_lever_arm_y_m = 0.75;
  const SyntheticSurvey s = make_synthetic_survey(o);
  const double wheel_extra = s.data.odometer.distance_m.back() - s.data.odometer.distance_m.front() -
                             (s.truth.chainage_m.back() - s.truth.chainage_m.front());
  EXPECT_NEAR(wheel_extra, 0.75 * 0.5 * std::cos(std::atan(o.grade)), 0.002);  // the wheel's extra distance
  const Trajectory dr = dead_reckon(s.config, s.data);
  ASSERT_EQ(dr.size(), s.truth.size());
  for (std::size_t j = 0; j < dr.size(); j += 97)
    ASSERT_NEAR(dr.chainage_m[j] - dr.chainage_m[0], s.truth.chainage_m[j] - s.truth.chainage_m[0], 2e-4) << j;
  EXPECT_LT(max_position_error(dr, s.truth), 3e-4);
  // Without the lever arm the along-track error is the full 0.37 m.
  SurveyConfig centre = s.config;
  centre.calibration.odometer_lever_arm_body = Vec3::Zero();
  const Trajectory wrong = dead_reckon(centre, s.data);
  EXPECT_GT(max_position_error(wrong, s.truth), 0.3);
}

}  // namespace
}  // namespace tmls::nav
