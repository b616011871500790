#include "tmls/io/scan_time_base.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace tmls {
namespace {

using ::testing::HasSubstr;

TEST(ScanTimeBase, ClassifiesBySize) {
  EXPECT_EQ(classify_time(0.0), TimeBase::GpsWeek);
  EXPECT_EQ(classify_time(345600.5), TimeBase::GpsWeek);                 // Thursday 00:00
  EXPECT_EQ(classify_time(4.5e8), TimeBase::AdjustedStandard);           // 2034 - 1e9 s
  EXPECT_EQ(classify_time(1.45e9), TimeBase::StandardGps);
  EXPECT_EQ(classify_time(-5.0), TimeBase::Other);
  EXPECT_EQ(classify_time(3e6), TimeBase::Other);                        // seconds since power-on
}

TEST(ScanTimeBase, WeekSecondsAgainstStandardTimeNamesTheWeekOffset) {
  // A scan in week seconds, the INS in adjusted standard GPS time of the same
  // instant: 2026-12-16 is GPS week 2449; Wednesday 10:00 = 295200 s into it.
  const double week_start_adjusted = 2449 * kGpsWeekS - 1e9;
  const double scan0 = 295200.0, scan1 = 295500.0;
  const std::string why = scan_time_mismatch_cause(scan0, scan1, week_start_adjusted + scan0 - 20.0,
                                                   week_start_adjusted + scan1 + 20.0, 0.0, false);
  EXPECT_THAT(why, HasSubstr("GPS week seconds"));
  EXPECT_THAT(why, HasSubstr("adjusted standard GPS time"));
  EXPECT_THAT(why, HasSubstr("scanner_time_offset_s = 481155200"));  // 2449 weeks - 1e9 s, whole weeks
  EXPECT_EQ(std::fmod(2449 * kGpsWeekS - 1e9, 1.0), 0.0);
}

TEST(ScanTimeBase, StandardScanAgainstWeekInsAndAWrongHeaderBit) {
  const double week_start_adjusted = 2449 * kGpsWeekS - 1e9;
  const std::string why = scan_time_mismatch_cause(week_start_adjusted + 1000.0, week_start_adjusted + 1100.0,
                                                   990.0, 1200.0, 0.0, false);
  EXPECT_THAT(why, HasSubstr("declares GPS week time (global encoding bit 0 clear) but its times look like "
                             "adjusted standard GPS time"));
  EXPECT_THAT(why, HasSubstr("scanner_time_offset_s = -481155200"));
}

TEST(ScanTimeBase, SameBaseMissingOrWrongOffset) {
  EXPECT_THAT(scan_time_mismatch_cause(10.0, 300.0, 5010.0, 5400.0, 0.0, false),
              HasSubstr("missing scanner_time_offset_s (it is 0; 5000.000 s"));
  EXPECT_THAT(scan_time_mismatch_cause(10.0, 300.0, 5010.0, 5400.0, 18.0, false),
              HasSubstr("wrong scanner_time_offset_s (18 s; 5000.000 s"));
  // A receiver clock against week seconds, not whole weeks apart.
  EXPECT_THAT(scan_time_mismatch_cause(3e6, 3.1e6, 1000.0, 2000.0, 0.0, false),
              HasSubstr("export both in one time base"));
}

}  // namespace
}  // namespace tmls
