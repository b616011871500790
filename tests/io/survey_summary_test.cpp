#include "tmls/io/survey_summary.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "io_test_util.hpp"

namespace tmls {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;
using test::kSample40;

TEST(SeriesSummary, RateSpanAndGaps) {
  std::vector<double> t;
  for (int i = 0; i < 1000; ++i) t.push_back(0.01 * i);
  // A 0.2 s hole (20 intervals) after 5 s and a 0.04 s one (4 intervals, not a gap).
  for (auto& v : t) {
    if (v > 5.0 - 1e-9) v += 0.19;
    if (v > 8.0 - 1e-9) v += 0.03;
  }
  const SeriesSummary s = summarize_series(t);
  EXPECT_EQ(s.samples, 1000u);
  EXPECT_NEAR(s.rate_hz(), 100.0, 1e-6);
  EXPECT_DOUBLE_EQ(s.begin_s, 0.0);
  EXPECT_NEAR(s.end_s, 9.99 + 0.22, 1e-9);
  ASSERT_EQ(s.gaps.size(), 1u);
  EXPECT_NEAR(s.gaps[0].begin_s, 4.99, 1e-9);
  EXPECT_NEAR(s.gaps[0].end_s, 5.19, 1e-9);
  EXPECT_TRUE(summarize_series({}).gaps.empty());
  EXPECT_EQ(summarize_series({1.0}).rate_hz(), 0.0);
}

// Profiles of a scanner sweeping up from -180 deg, with a shadow (no returns)
// between -20 and +20 deg, 400 points per sweep at 50 profiles/s.
std::vector<LasPoint> sweeps(int profiles, bool rising) {
  std::vector<LasPoint> pts;
  for (int k = 0; k < profiles; ++k) {
    for (int i = 0; i < 400; ++i) {
      const double a = -180.0 + 0.9 * i;
      if (std::abs(a) < 20.0) continue;
      LasPoint p;
      p.gps_time = 0.02 * k + 0.00005 * i;
      p.scan_angle_deg = static_cast<float>(rising ? a : -a);
      pts.push_back(p);
    }
  }
  return pts;
}

TEST(ScanProfileCounter, WrapStartsAProfileTheShadowDoesNot) {
  for (const bool rising : {true, false}) {
    const auto pts = sweeps(37, rising);
    ScanProfileCounter counter;
    // In uneven chunks: the state carries over.
    counter.add(std::span(pts).first(333));
    counter.add(std::span(pts).subspan(333));
    EXPECT_EQ(counter.points(), pts.size());
    EXPECT_EQ(counter.profiles(), 37u) << (rising ? "rising" : "falling");
    EXPECT_DOUBLE_EQ(counter.profile_start_times()[1], 0.02);
    EXPECT_EQ(counter.time_reversals(), 0u);
  }
}


TEST(SurveySummary, Sample40) {
  const SurveySummary s = summarize_survey(read_survey_config(kSample40));
  EXPECT_EQ(s.imu.samples, 13225u);
  EXPECT_NEAR(s.imu.rate_hz(), 200.0, 1.0);
  EXPECT_NEAR(s.odometer.rate_hz(), 100.0, 0.5);
  EXPECT_TRUE(s.has_inclinometer);
  EXPECT_EQ(s.control_ids, (std::vector<std::string>{"C01", "C02", "C03"}));
  EXPECT_EQ(s.check_ids, (std::vector<std::string>{"K04", "K05"}));
  // The survey starts and ends standing still (SPEC 2).
  ASSERT_EQ(s.static_spans.size(), 2u);
  EXPECT_DOUBLE_EQ(s.static_spans.front().begin_s, s.odometer.begin_s);
  EXPECT_DOUBLE_EQ(s.static_spans.back().end_s, s.odometer.end_s);
  EXPECT_GE(s.static_spans.front().duration_s(), 3.0);
  ASSERT_EQ(s.scans.size(), 1u);
  const ScanSummary& scan = s.scans[0];
  EXPECT_EQ(scan.points, scan.header.point_count);
  EXPECT_EQ(scan.profiles, 964u);
  EXPECT_NEAR(scan.profile_rate_hz(), 20.0, 0.1);
  EXPECT_TRUE(scan.gaps.empty());
  EXPECT_EQ(scan.time_reversals, 0u);
  const std::string text = format_survey_summary(s);
  EXPECT_THAT(text, HasSubstr("targets: 3 control, 2 check"));
  EXPECT_THAT(text, HasSubstr("points 685404  profiles 964"));
  EXPECT_THAT(text, HasSubstr("covered by the imu and odometer"));
}

}  // namespace
}  // namespace tmls
