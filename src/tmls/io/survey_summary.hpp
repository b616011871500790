#pragma once
// What a survey holds, for `tmls info`: each sensor's rate, time span
// and gaps, the static spans, targets by role, and per scan file the points, profiles
// and time coverage. Scans are streamed in chunks.
#include <cstdint>
#include <filesystem>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "tmls/core/feedback.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/static_spans.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/io/time_steps.hpp"

namespace tmls {

// A time series: samples, span, typical interval (the median) and the gaps, i.e. the
// intervals longer than gap_factor times the median.
struct SeriesSummary {
  std::size_t samples = 0;
  double begin_s = std::numeric_limits<double>::quiet_NaN();
  double end_s = std::numeric_limits<double>::quiet_NaN();
  double median_interval_s = std::numeric_limits<double>::quiet_NaN();
  double rate_hz() const { return median_interval_s > 0.0 ? 1.0 / median_interval_s : 0.0; }
  double duration_s() const { return samples > 0 ? end_s - begin_s : 0.0; }
  std::vector<TimeSpan> gaps;  // from the sample before the gap to the one after it
};

// Times: a std::vector<double> or the INS's DecimalColumn (io/time_steps.hpp).
template <class Times = std::vector<double>>
SeriesSummary summarize_series(const Times& time_s, double gap_factor = 5.0) {
  SeriesSummary s;
  s.samples = time_s.size();
  if (s.samples == 0) return s;
  s.begin_s = time_s[0];
  s.end_s = time_s[s.samples - 1];
  s.median_interval_s = median_interval(time_s);
  if (s.median_interval_s > 0.0) s.gaps = find_gaps(time_s, gap_factor * s.median_interval_s);
  return s;
}

// One scan file (scanner time, SPEC 2).
struct ScanSummary {
  std::filesystem::path path;
  LasHeaderInfo header;
  std::uint64_t points = 0;
  std::uint64_t profiles = 0;      // a profile begins where the scan angle wraps round
  double begin_s = std::numeric_limits<double>::quiet_NaN();  // first and last GPS time
  double end_s = std::numeric_limits<double>::quiet_NaN();
  double median_profile_period_s = std::numeric_limits<double>::quiet_NaN();
  std::vector<TimeSpan> gaps;      // between profiles, longer than gap_factor profile periods
  std::uint64_t time_reversals = 0;  // points earlier than the one before (should be 0)
  double profile_rate_hz() const { return median_profile_period_s > 0.0 ? 1.0 / median_profile_period_s : 0.0; }
};

// Counts profiles in a stream of points in time order. A profile begins at the first
// point and wherever the scan angle steps back against the sweep direction by more
// than wrap_threshold_deg (the sweep direction is the sign of most small steps), so
// that a gap in the returns (the trolley's shadow) does not start a profile.
class ScanProfileCounter {
 public:
  explicit ScanProfileCounter(double wrap_threshold_deg = 90.0) : wrap_threshold_deg_(wrap_threshold_deg) {}
  void add(std::span<const LasPoint> points);
  std::uint64_t points() const { return points_; }
  std::uint64_t profiles() const { return profile_start_s_.size(); }
  const std::vector<double>& profile_start_times() const { return profile_start_s_; }
  double begin_s() const { return begin_s_; }
  double end_s() const { return end_s_; }
  std::uint64_t time_reversals() const { return time_reversals_; }

 private:
  double wrap_threshold_deg_;
  std::uint64_t points_ = 0;
  std::vector<double> profile_start_s_;
  double begin_s_ = std::numeric_limits<double>::quiet_NaN();
  double end_s_ = std::numeric_limits<double>::quiet_NaN();
  float previous_angle_ = 0.0f;
  std::uint64_t rising_steps_ = 0;
  std::uint64_t falling_steps_ = 0;
  std::uint64_t time_reversals_ = 0;
};

// Streams one LAS file (progress through `feedback`).
ScanSummary summarize_scan(const std::filesystem::path& las_path, Feedback& feedback = null_feedback(),
                           double gap_factor = 5.0);

struct SurveySummary {
  SurveyConfig config;
  SeriesSummary imu;
  SeriesSummary odometer;
  double odometer_min_m = 0.0, odometer_max_m = 0.0;
  double odometer_first_m = 0.0, odometer_last_m = 0.0;
  std::vector<TimeSpan> static_spans;
  bool has_inclinometer = false;
  SeriesSummary inclinometer;
  bool has_reference = false;
  SeriesSummary reference;
  std::vector<std::string> control_ids;
  std::vector<std::string> check_ids;
  std::size_t target_observations = 0;
  std::size_t position_fixes = 0;
  std::vector<ScanSummary> scans;
};

// Reads the survey's CSV files (InputError on bad input) and streams its scans.
SurveySummary summarize_survey(const SurveyConfig& config, Feedback& feedback = null_feedback());

// The human-readable report printed by `tmls info`.
std::string format_survey_summary(const SurveySummary& summary);

}  // namespace tmls
