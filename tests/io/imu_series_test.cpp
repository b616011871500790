#include "tmls/io/imu_series.hpp"

#include <gtest/gtest.h>

#include <algorithm>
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

#include "tmls/core/trajectory.hpp"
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

// decode() gives operator[]'s doubles, over the whole column and over runs that start
// and end inside blocks (and in the last, unfilled one).
void expect_decoded(const DecimalColumn& c) {
  const std::size_t n = c.size(), k = DecimalColumn::kBlock;
  const std::size_t starts[] = {0, 1, k - 1, k, k + 3, n / 3, n - 1};
  for (std::size_t first : starts) {
    if (first >= n) continue;
    for (std::size_t count : {std::size_t{1}, k - 2, k + 5, 3 * k, n - first}) {
      count = std::min(count, n - first);
      std::vector<double> out(count, -1.0);
      c.decode(first, count, out.data());
      for (std::size_t i = 0; i < count; ++i)
        ASSERT_EQ(bits(out[i]), bits(c[first + i])) << first << " + " << i << " of " << count;
    }
  }
  // The Reader: in order, back across a block boundary, and a jump back to the start.
  DecimalColumn::Reader reader(c);
  for (std::size_t j = 0; j < n; ++j) ASSERT_EQ(bits(reader[j]), bits(c[j])) << j;
  for (std::size_t j : {std::size_t{k}, std::size_t{k - 1}, std::size_t{0}, n - 1, n / 2}) {
    if (j < n) {
      ASSERT_EQ(bits(reader[j]), bits(c[j])) << j;
    }
  }
}

// Every value back bit for bit, through operator[], decode(), front() and back().
void expect_same(const DecimalColumn& c, const std::vector<double>& values) {
  ASSERT_EQ(c.size(), values.size());
  for (std::size_t j = 0; j < values.size(); ++j) ASSERT_EQ(bits(c[j]), bits(values[j])) << j;
  expect_decoded(c);
  ASSERT_EQ(bits(c.front()), bits(values.front()));
  ASSERT_EQ(bits(c.back()), bits(values.back()));
}

DecimalColumn column_of(const std::vector<double>& values) {
  DecimalColumn c;
  c.reserve(values.size());
  for (double v : values) c.push_back(v);
  return c;
}

// Bytes a value takes in whole blocks: the residuals and the block headers.
double bytes_a_value(const DecimalColumn& c) {
  const std::size_t whole = c.size() / DecimalColumn::kBlock * DecimalColumn::kBlock;
  return static_cast<double>(c.bytes_used() - 8 * DecimalColumn::kBlock) / static_cast<double>(whole);
}

// INS times as imu.csv prints them: `decimals` after the point, a rate of 2000 Hz, each
// epoch off its slot by up to +-jitter_s.
std::vector<double> printed_times(std::size_t n, double jitter_s, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-jitter_s, jitter_s);
  std::vector<double> out;
  for (std::size_t j = 0; j < n; ++j)
    out.push_back(parsed(fmt::format("{:.6f}", 1000.0 + 0.0005 * static_cast<double>(j) + jitter(rng))));
  return out;
}

TEST(DecimalColumn, TimesAtAFixedRateTakeNoResidualBytes) {
  const std::vector<double> t = printed_times(20000, 0.0, 1);
  const DecimalColumn c = column_of(t);
  expect_same(c, t);
  // Only the block headers (24 bytes a block of 256).
  EXPECT_LT(bytes_a_value(c), 0.1);
}

TEST(DecimalColumn, JitteredTimesTakeOneOrTwoBytes) {
  // +-60 us at 1 us a unit: residuals within +-127 of the block's line.
  const std::vector<double> small = printed_times(20000, 60e-6, 2);
  const DecimalColumn c1 = column_of(small);
  expect_same(c1, small);
  EXPECT_GT(bytes_a_value(c1), 1.0);
  EXPECT_LT(bytes_a_value(c1), 1.1);
  // +-5 ms: within +-32767.
  const std::vector<double> large = printed_times(20000, 5e-3, 3);
  const DecimalColumn c2 = column_of(large);
  expect_same(c2, large);
  EXPECT_GT(bytes_a_value(c2), 2.0);
  EXPECT_LT(bytes_a_value(c2), 2.1);
}

TEST(DecimalColumn, AGapWidensOnlyItsOwnBlock) {
  std::vector<double> t = printed_times(100 * DecimalColumn::kBlock, 0.0, 4);
  // 60 s missing from the middle of block 50: residuals of 60e6 us there (4 bytes).
  for (std::size_t j = 50 * DecimalColumn::kBlock + 100; j < t.size(); ++j)
    t[j] = parsed(fmt::format("{:.6f}", t[j] + 60.0));
  const DecimalColumn c = column_of(t);
  expect_same(c, t);
  EXPECT_LT(c.bytes_used(), 4 * DecimalColumn::kBlock + 24 * 100 + 8 * DecimalColumn::kBlock);
  // find_interval gives the index it gives on the doubles.
  std::size_t hint_v = 0, hint_c = 0;
  for (double q = t.front() - 1.0; q < t.back() + 1.0; q += 0.0173) {
    hint_v = find_interval(t, q, hint_v);
    hint_c = find_interval(c, q, hint_c);
    ASSERT_EQ(hint_c, hint_v) << q;
    ASSERT_EQ(find_interval(c, q), find_interval(t, q)) << q;
  }
}

TEST(DecimalColumn, ResidualsAtTheEdgesOfEachWidth) {
  // Mantissas m = 7000 + 3 i + r with r at +-(2^(8w-1) - 1), the widest each width holds,
  // and one more, which takes the next width (beyond 4 bytes: kept as they are); 3
  // decimals. r = 0 at the ends of each block, where the step is taken.
  for (std::int64_t edge : {std::int64_t{127}, std::int64_t{32767}, std::int64_t{8388607}, std::int64_t{2147483647}}) {
    for (std::int64_t more : {0, 1}) {
      std::vector<double> values;
      for (std::size_t i = 0; i < 4 * DecimalColumn::kBlock; ++i) {
        const std::size_t k = i % DecimalColumn::kBlock;
        const std::int64_t r = k == 0 || k == DecimalColumn::kBlock - 1 ? 0 : k % 2 == 0 ? edge + more : -edge;
        values.push_back(static_cast<double>(7000 + 3 * static_cast<std::int64_t>(i) + r) / 1e3);
      }
      const DecimalColumn c = column_of(values);
      expect_same(c, values);
      std::size_t width = 1;
      while (width < 4 && edge > (std::int64_t{1} << (8 * width - 1)) - 1) ++width;
      if (more == 1 && width == 4) continue;
      if (more == 1) ++width;
      EXPECT_NEAR(bytes_a_value(c), static_cast<double>(width) + 0.1, 0.1) << edge << " " << more;
    }
  }
}

TEST(DecimalColumn, ValuesKeptAsTheyAreAmongFixedRateTimes) {
  std::vector<double> t = printed_times(10 * DecimalColumn::kBlock, 0.0, 5);
  t[3] = -0.0;
  t[300] = std::numeric_limits<double>::quiet_NaN();
  t[600] = 0.1 + 0.2;
  t[900] = 1e300;
  const DecimalColumn c = column_of(t);
  expect_same(c, t);
  // The 4 blocks with such a value take a byte a value (its lowest marks them), the others none.
  EXPECT_LE(c.bytes_used(), 4 * DecimalColumn::kBlock + 10 * 24 + 4 * 16 + 8 * DecimalColumn::kBlock);
}

TEST(DecimalColumn, NoisyAnglesTakeThreeBytes) {
  // 0.002 deg of noise at 7 decimals: residuals of +-2^17 or so.
  const std::vector<double> h = printed_headings(20000, 7, 8);
  const DecimalColumn c = column_of(h);
  expect_same(c, h);
  EXPECT_LT(bytes_a_value(c), 3.2);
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
  expect_decoded(c);
  // Angles computed in radians are no decimals: plain doubles, given back as they are.
  DecimalColumn radians;
  std::vector<double> r;
  for (int j = 0; j < 1000; ++j) r.push_back(std::sin(0.001 * j));
  for (double v : r) radians.push_back(v);
  for (std::size_t j = 0; j < r.size(); ++j) ASSERT_EQ(bits(radians[j]), bits(r[j])) << j;
  expect_decoded(radians);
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
  // read(): the same times and attitudes, in runs across the block boundaries.
  for (std::size_t first : {std::size_t{0}, std::size_t{200}, std::size_t{599}}) {
    const std::size_t count = std::min<std::size_t>(300, imu.size() - first);
    std::vector<double> t(count);
    std::vector<Attitude> a(count);
    imu.read(first, count, t.data(), a.data());
    for (std::size_t i = 0; i < count; ++i) {
      const Attitude e = imu.attitude_nav_imu(first + i);
      ASSERT_EQ(bits(t[i]), bits(imu.time_s[first + i])) << first + i;
      ASSERT_EQ(bits(a[i].heading), bits(e.heading)) << first + i;
      ASSERT_EQ(bits(a[i].pitch), bits(e.pitch)) << first + i;
      ASSERT_EQ(bits(a[i].roll), bits(e.roll)) << first + i;
    }
  }
  // Times at a fixed rate: block headers only; about 3 bytes for each angle.
  EXPECT_LT(imu.bytes_used(), 10 * h.size() + 4 * 8 * DecimalColumn::kBlock);
  EXPECT_THROW(imu.push_back(1e3, Attitude{}), std::logic_error);
  ImuSeries radians;
  radians.push_back(0.0, Attitude{0.1, 0.2, 0.3});
  EXPECT_EQ(radians.attitude_nav_imu(0).pitch, 0.2);
  EXPECT_THROW(radians.push_back_degrees(1.0, 1.0, 2.0, 3.0, 0.0), std::logic_error);
}

}  // namespace
}  // namespace tmls
