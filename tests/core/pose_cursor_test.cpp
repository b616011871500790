// The streamed trajectory (TrajectoryView, TrajectoryCollector) and the poses read
// from it once (PoseCursor, poses_at) against the whole-trajectory forms.
#include "tmls/core/pose_cursor.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "tmls/core/angles.hpp"
#include "tmls/core/trajectory_stream.hpp"

namespace tmls {
namespace {

// Uneven epochs, the heading across the 0/360 wrap and the roll across +-180.
Trajectory wavy(std::size_t n, bool chainage = true, bool sigma = false) {
  Trajectory t;
  for (std::size_t k = 0; k < n; ++k) {
    const double x = static_cast<double>(k);
    t.time_s.push_back(10.0 + 0.1 * x + 0.03 * std::sin(x));
    if (chainage) t.chainage_m.push_back(100.0 + 0.5 * x);
    t.position_nav.emplace_back(std::cos(0.3 * x), 2.0 * x, 0.01 * x * x);
    t.attitude.push_back(Attitude{wrap_two_pi(6.2 + 0.02 * x), 0.01 * std::sin(x), wrap_pi(3.1 + 0.03 * x)});
    if (sigma) t.sigma_nav.emplace_back(0.001 * x, 0.002, 0.003);
  }
  return t;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_same_pose(const Pose& a, const Pose& b) {
  EXPECT_TRUE(same_bits(a.time_s, b.time_s));
  EXPECT_TRUE(same_bits(a.chainage_m, b.chainage_m) || (std::isnan(a.chainage_m) && std::isnan(b.chainage_m)));
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(same_bits(a.position_nav[i], b.position_nav[i])) << "axis " << i;
  EXPECT_TRUE(same_bits(a.attitude.heading, b.attitude.heading));
  EXPECT_TRUE(same_bits(a.attitude.pitch, b.attitude.pitch));
  EXPECT_TRUE(same_bits(a.attitude.roll, b.attitude.roll));
  EXPECT_TRUE(a.R_nav_body == b.R_nav_body);
}

// Before the start, at the first epoch, between epochs, on epochs, at and after the end.
std::vector<double> rising_times(const Trajectory& t) {
  std::vector<double> out = {t.time_s.front() - 1.0, t.time_s.front()};
  for (std::size_t k = 0; k + 1 < t.size(); ++k) {
    out.push_back(t.time_s[k] + 0.37 * (t.time_s[k + 1] - t.time_s[k]));
    if (k % 3 == 0) out.push_back(t.time_s[k + 1]);
  }
  out.push_back(t.time_s.back());
  out.push_back(t.time_s.back() + 2.0);
  return out;
}

TEST(TrajectoryStream, ViewAndCollectorGiveTheTrajectoryBack) {
  for (bool sigma : {false, true}) {
    const Trajectory t = wavy(50, true, sigma);
    TrajectoryView view(t);
    EXPECT_EQ(view.size(), 50u);
    EXPECT_EQ(view.layout().sigma, sigma);
    const Trajectory back = collect(view);
    EXPECT_EQ(back.time_s, t.time_s);
    EXPECT_EQ(back.chainage_m, t.chainage_m);
    EXPECT_EQ(back.position_nav, t.position_nav);
    EXPECT_EQ(back.sigma_nav, t.sigma_nav);
    ASSERT_EQ(back.attitude.size(), t.attitude.size());
    for (std::size_t k = 0; k < t.size(); ++k) EXPECT_EQ(back.attitude[k].roll, t.attitude[k].roll);
    TrajectoryEpoch e;
    EXPECT_FALSE(view.next(e));  // read once
  }
}

TEST(TrajectoryStream, ViewDecimatesKeepingTheLastEpoch) {
  const Trajectory t = wavy(10);
  TrajectoryView view(t, 4);  // epochs 0, 4, 8 and 9
  ASSERT_EQ(view.size(), 4u);
  const Trajectory back = collect(view);
  EXPECT_EQ(back.time_s, (std::vector<double>{t.time_s[0], t.time_s[4], t.time_s[8], t.time_s[9]}));
  Trajectory broken = wavy(5);
  broken.attitude.pop_back();
  EXPECT_THROW(TrajectoryView{broken}, std::invalid_argument);
}

TEST(PoseCursor, GivesTheSamePosesAsInterpolatePose) {
  for (bool chainage : {true, false})
    for (std::size_t n : {1u, 2u, 3u, 40u}) {
      const Trajectory t = wavy(n, chainage);
      TrajectoryView view(t);
      PoseCursor cursor(view);
      for (double time : rising_times(t)) {
        SCOPED_TRACE(::testing::Message() << "n " << n << " t " << time);
        expect_same_pose(cursor.at(time), interpolate_pose(t, time));
      }
    }
}

TEST(PoseCursor, TellsWhetherATimeLiesWithinTheSpan) {
  const Trajectory t = wavy(20);
  TrajectoryView view(t);
  PoseCursor cursor(view);
  EXPECT_FALSE(cursor.within(t.time_s.front() - 0.01));
  EXPECT_TRUE(cursor.within(t.time_s.front()));
  EXPECT_TRUE(cursor.within(t.time_s[7] + 0.01));
  EXPECT_TRUE(cursor.within(t.time_s.back()));
  EXPECT_FALSE(cursor.within(t.time_s.back() + 0.01));
}

TEST(PoseCursor, RefusesFallingTimesAndAnEmptyTrajectory) {
  const Trajectory t = wavy(20);
  TrajectoryView view(t);
  PoseCursor cursor(view);
  cursor.at(t.time_s[10]);
  EXPECT_THROW(cursor.at(t.time_s[9]), std::logic_error);
  const Trajectory none;
  TrajectoryView empty(none);
  EXPECT_THROW(PoseCursor{empty}, std::invalid_argument);
}

TEST(PoseCursor, PosesAtTimesInAnyOrder) {
  const Trajectory t = wavy(30);
  std::vector<double> times = rising_times(t);
  std::reverse(times.begin(), times.end());
  std::swap(times[3], times[10]);
  TrajectoryView view(t);
  const std::vector<Pose> poses = poses_at(view, times);
  ASSERT_EQ(poses.size(), times.size());
  for (std::size_t k = 0; k < times.size(); ++k) expect_same_pose(poses[k], interpolate_pose(t, times[k]));
}

}  // namespace
}  // namespace tmls
