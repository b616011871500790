#include "tmls/io/imu_series.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "tmls/io/decimal_column.hpp"

namespace tmls {
namespace {

std::uint64_t bits(double v) { return std::bit_cast<std::uint64_t>(v); }

// The double a CSV reader gets from the text.
double parsed(const std::string& text) {
  double v = 0.0;
  std::from_chars(text.data(), text.data() + text.size(), v);
  return v;
}

// A slowly turning INS heading in degrees printed with `decimals`, across the 0/360 wrap.
std::vector<double> printed_headings(std::size_t n, int decimals, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.002);
  std::vector<double> out;
  for (std::size_t j = 0; j < n; ++j) {
    const double h = std::fmod(359.0 + 0.0005 * static_cast<double>(j) + noise(rng), 360.0);
    out.push_back(parsed(fmt::format("{:.{}f}", h, decimals)));
  }
  return out;
}

TEST(DecimalColumn, GivesBackEveryValueBitForBitInAboutFourBytes) {
  for (int decimals : {0, 3, 7, 9}) {
    const std::vector<double> values = printed_headings(5000, decimals, 7);  // 19 blocks and a part
    DecimalColumn c;
    for (double v : values) c.push_back(v);
    ASSERT_EQ(c.size(), values.size());
    for (std::size_t j = 0; j < values.size(); ++j) ASSERT_EQ(bits(c[j]), bits(values[j])) << decimals << " " << j;
    // 4 bytes a value; the wrap and the last, partial block (kept as doubles) on top.
    EXPECT_LT(c.bytes_used(), 4.3 * static_cast<double>(values.size()) + 8.0 * DecimalColumn::kBlock) << decimals;
  }
}

TEST(DecimalColumn, KeepsWhatIsNoShortDecimalAsItIs) {
  // -0, NaN, infinities, huge and tiny values and full 17-digit doubles among decimals.
  const std::vector<double> odd = {-0.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                                   -1e300, 1e-300, 0.1 + 0.2, 123456.78901234567};
  std::vector<double> values = printed_headings(1000, 6, 3);
  for (std::size_t i = 0; i < odd.size(); ++i) values[100 * i + 5] = odd[i];
  DecimalColumn c;
  for (double v : values) c.push_back(v);
  for (std::size_t j = 0; j < values.size(); ++j) ASSERT_EQ(bits(c[j]), bits(values[j])) << j;
  // Angles computed in radians are no decimals: plain doubles, given back as they are.
  DecimalColumn radians;
  std::vector<double> r;
  for (int j = 0; j < 1000; ++j) r.push_back(std::sin(0.001 * j));
  for (double v : r) radians.push_back(v);
  for (std::size_t j = 0; j < r.size(); ++j) ASSERT_EQ(bits(radians[j]), bits(r[j])) << j;
  EXPECT_GE(radians.bytes_used(), 8 * r.size());
}

TEST(ImuSeries, AnglesInDegreesAreTheReadersRadians) {
  const double convergence = 0.0123;
  const std::vector<double> h = printed_headings(600, 7, 1), g = printed_headings(600, 7, 2);
  std::vector<double> p, r;  // pitch and roll as printed, around 59 and -109 deg
  for (double v : g) {
    p.push_back(parsed(fmt::format("{:.7f}", v - 300.0)));
    r.push_back(parsed(fmt::format("{:.7f}", 250.0 - v)));
  }
  ImuSeries imu;
  for (std::size_t j = 0; j < h.size(); ++j)
    imu.push_back_degrees(parsed(fmt::format("{:.6f}", 0.0005 * static_cast<double>(j))), h[j], p[j], r[j], convergence);
  ASSERT_EQ(imu.size(), h.size());
  for (std::size_t j = 0; j < h.size(); ++j) {
    // What the reader held before (survey_csv.cpp): the same expressions on the same doubles.
    const Attitude a = imu.attitude_nav_imu(j);
    ASSERT_EQ(bits(a.heading), bits(wrap_two_pi(deg_to_rad(h[j]) - convergence))) << j;
    ASSERT_EQ(bits(a.pitch), bits(deg_to_rad(p[j]))) << j;
    ASSERT_EQ(bits(a.roll), bits(deg_to_rad(r[j]))) << j;
    ASSERT_EQ(bits(imu.heading_rad(j)), bits(a.heading));
  }
  // 8 bytes of time and about 4 of each angle
  EXPECT_LT(imu.bytes_used(), 21 * h.size() + 3 * 8 * DecimalColumn::kBlock);
  EXPECT_THROW(imu.push_back(1e3, Attitude{}), std::logic_error);
  ImuSeries radians;
  radians.push_back(0.0, Attitude{0.1, 0.2, 0.3});
  EXPECT_EQ(radians.attitude_nav_imu(0).pitch, 0.2);
  EXPECT_THROW(radians.push_back_degrees(1.0, 1.0, 2.0, 3.0, 0.0), std::logic_error);
}

}  // namespace
}  // namespace tmls
