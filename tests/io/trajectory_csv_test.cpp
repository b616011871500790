#include "tmls/io/trajectory_csv.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "io_test_util.hpp"
#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/fixed_text.hpp"

namespace tmls {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;
using ::testing::HasSubstr;

Trajectory make_trajectory(std::size_t n, bool sigma) {
  Trajectory t;
  for (std::size_t i = 0; i < n; ++i) {
    const double s = static_cast<double>(i);
    t.time_s.push_back(10.0 + 0.005 * s);
    t.chainage_m.push_back(1000.0 + 0.0123 * s);
    t.position_nav.emplace_back(500000.0 + 0.01 * s, 4400000.0 - 0.02 * s, 50.0 + 0.001 * s);
    t.attitude.push_back(Attitude{wrap_two_pi(deg_to_rad(359.9 + 0.01 * s)), deg_to_rad(1.5 - 0.001 * s),
                                  deg_to_rad(-2.0 + 0.002 * s)});
    if (sigma) t.sigma_nav.emplace_back(0.001, 0.002, 0.003 + 1e-5 * s);
  }
  return t;
}

void expect_same(const Trajectory& a, const Trajectory& b, std::size_t ia, std::size_t ib) {
  EXPECT_NEAR(b.time_s[ib], a.time_s[ia], 5e-7);
  EXPECT_NEAR(b.chainage_m[ib], a.chainage_m[ia], 5e-5);
  EXPECT_TRUE((b.position_nav[ib] - a.position_nav[ia]).cwiseAbs().maxCoeff() <= 5e-5 + 1e-9);
  EXPECT_NEAR(wrap_pi(b.attitude[ib].heading - a.attitude[ia].heading), 0.0, deg_to_rad(6e-8));
  EXPECT_NEAR(b.attitude[ib].pitch, a.attitude[ia].pitch, deg_to_rad(6e-8));
  EXPECT_NEAR(b.attitude[ib].roll, a.attitude[ia].roll, deg_to_rad(6e-8));
}

// append_fixed gives fmt's "{:.Nf}" characters exactly: random values of every
// magnitude the files hold, exact halves, values just beside a rounding half, signs,
// zero, NaN, infinities and values too large for the fast path.
TEST(FixedText, SameCharactersAsFmt) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<double> values = {0.0, -0.0, 0.5, -0.5, 1.5, 2.5, 0.125, 1e-12, -1e-12, 0.00005, 0.00015,
                                359.99999995, 4400000.12345, 1e15, 1e17, -3e300,
                                std::numeric_limits<double>::quiet_NaN(),
                                std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (int k = 0; k < 50000; ++k) {
    const double magnitude = std::pow(10.0, static_cast<double>(k % 14) - 6.0);
    values.push_back(unit(rng) * magnitude);
  }
  for (int d = 0; d <= 9; ++d) {
    // Halves at this precision and their neighbours.
    for (int k = 0; k < 2000; ++k) {
      const double half = (static_cast<double>(k) + 0.5) / std::pow(10.0, d);
      values.push_back(half);
      values.push_back(std::nextafter(half, 0.0));
      values.push_back(std::nextafter(half, 1e300));
    }
  }
  std::size_t checked = 0;
  for (int d = 0; d <= 9; ++d) {
    for (double v : values) {
      std::string ours;
      append_fixed(ours, v, d);
      ASSERT_EQ(ours, fmt::format("{:.{}f}", v, d)) << "value " << fmt::format("{:.17g}", v) << " decimals " << d;
      ++checked;
    }
  }
  EXPECT_GT(checked, 500000u);
}

TEST(TrajectoryCsv, RoundTripWithSigma) {
  ScratchDir dir;
  const Trajectory t = make_trajectory(1000, true);
  write_trajectory_csv(dir / "trajectory.csv", t);
  const std::string text = test::read_text(dir / "trajectory.csv");
  EXPECT_THAT(text, ::testing::StartsWith("time_s,chainage_m,east_m,north_m,height_m,heading_deg,pitch_deg,"
                                          "roll_deg,sigma_east_m,sigma_north_m,sigma_height_m\n"));
  const Trajectory r = read_trajectory_csv(dir / "trajectory.csv");
  ASSERT_EQ(r.size(), t.size());
  ASSERT_TRUE(r.has_chainage());
  ASSERT_TRUE(r.has_sigma());
  for (std::size_t i = 0; i < t.size(); ++i) {
    expect_same(t, r, i, i);
    ASSERT_NEAR(r.sigma_nav[i].z(), t.sigma_nav[i].z(), 5e-6);
  }
}

TEST(TrajectoryCsv, DecimationKeepsTheLastEpochAndNoSigma) {
  ScratchDir dir;
  const Trajectory t = make_trajectory(11, false);
  write_trajectory_csv(dir / "t.csv", t, 4);  // epochs 0, 4, 8 and the last, 10
  const Trajectory r = read_trajectory_csv(dir / "t.csv");
  ASSERT_EQ(r.size(), 4u);
  EXPECT_FALSE(r.has_sigma());
  expect_same(t, r, 0, 0);
  expect_same(t, r, 4, 1);
  expect_same(t, r, 8, 2);
  expect_same(t, r, 10, 3);
}

// Rows formatted block by block, side by side: the file is, byte for byte, the rows of
// every kept epoch in order, each as fmt's "{:.Nf}" would write it, across several
// blocks, with and without decimation.
TEST(TrajectoryCsv, BlocksWrittenInParallelGiveTheRowByRowText) {
  ScratchDir dir;
  Trajectory t = make_trajectory(30001, true);
  // Values the fast path leaves to fmt: too large, not a number, infinite.
  t.position_nav[8200].z() = 1e300;
  t.sigma_nav[8201].x() = std::numeric_limits<double>::quiet_NaN();
  t.sigma_nav[8202].y() = std::numeric_limits<double>::infinity();
  for (const std::size_t decimation : {std::size_t{1}, std::size_t{7}}) {
    write_trajectory_csv(dir / "t.csv", t, decimation);
    std::string expected =
        "time_s,chainage_m,east_m,north_m,height_m,heading_deg,pitch_deg,roll_deg,sigma_east_m,sigma_north_m,"
        "sigma_height_m\n";
    std::vector<std::size_t> epochs;
    for (std::size_t i = 0; i < t.size(); i += decimation) epochs.push_back(i);
    if (epochs.back() != t.size() - 1) epochs.push_back(t.size() - 1);
    for (const std::size_t i : epochs) {
      double heading = rad_to_deg(wrap_two_pi(t.attitude[i].heading));
      if (heading >= 359.99999995) heading -= 360.0;
      expected += fmt::format("{:.6f},{:.4f},{:.4f},{:.4f},{:.4f},{:.7f},{:.7f},{:.7f},{:.5f},{:.5f},{:.5f}\n",
                              t.time_s[i], t.chainage_m[i], t.position_nav[i].x(), t.position_nav[i].y(),
                              t.position_nav[i].z(), heading, rad_to_deg(t.attitude[i].pitch),
                              rad_to_deg(t.attitude[i].roll), t.sigma_nav[i].x(), t.sigma_nav[i].y(),
                              t.sigma_nav[i].z());
    }
    EXPECT_EQ(test::read_text(dir / "t.csv"), expected) << "decimation " << decimation;
  }
}

TEST(TrajectoryCsv, AtomicAndErrors) {
  ScratchDir dir;
  EXPECT_INPUT_ERROR(read_trajectory_csv(dir / "none.csv"), "none.csv", "not found");
  test::write_text(dir / "bad.csv", "time_s,east_m,north_m,height_m,heading_deg,pitch_deg,roll_deg\n1,1,1,1,0,0,0\n1,1,1,1,0,0,0\n");
  EXPECT_INPUT_ERROR(read_trajectory_csv(dir / "bad.csv"), "bad.csv:3", "not after 1 at line 2");
  Trajectory broken = make_trajectory(3, false);
  broken.attitude.pop_back();
  EXPECT_THROW(write_trajectory_csv(dir / "broken.csv", broken), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir / "broken.csv"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);  // only bad.csv
}

}  // namespace
}  // namespace tmls
