#pragma once
// Sensor time offsets from the data (docs/estimator.md section 14).
//
// Odometer: survey time = odometer time + odometer_time_offset_s (SPEC 2). With the
// declared offset d0 and the true one d, the distance the dead reckoning reads at
// survey time u is the true one at u + D, D = d - d0, so its acceleration
// a_odo(u) = a(u + D). The inclinometer feels the along-track acceleration as a pitch
// (specific force, f_x = a + g sin p), through its own first-order response of time
// constant T:
//
//   y(t) = g (sin(pitch_inclinometer - zero) - sin(pitch_ins))
//        = G LP_T[a](t) + b_w + e = G LP_T[a_odo](t - D) + b_w + e,
//
// with a gain G (1 in theory), a bias b_w per window (the INS pitch error) and noise e.
// Both sides are smoothed by the same triangle of half-width h (on the odometer it is
// the second difference (s(t+h) - 2 s(t) + s(t-h)) / h^2), so the model stays exact.
// D, T, G and b_w are fitted by robust (Huber, then Tukey) Gauss-Newton over the windows
// around the starts and stops; the sigma of D is a delete-a-block jackknife (the
// residuals are correlated over the smoothing and the response). Speed changes within a cruise are too slow to tell D from T
// (they see D + T only): the kinks of starts and stops separate them.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "tmls/io/survey.hpp"
#include "tmls/nav/adjustment_statistics.hpp"

namespace tmls::nav {

struct TimeOffsetOptions {
  double smoothing_half_width_s = 0.4;   // h, of the triangle on both sides
  double min_acceleration_m_s2 = 0.05;   // a window holds |a_odo| above this
  double window_margin_s = 2.0;          // and this long before and after
  double min_speed_change_m_s = 0.2;     // a start or stop changes the speed by this (a slip does not)
  double max_offset_s = 1.0;             // |D| searched
  double initial_time_constant_s = 0.1;  // T to start from
  double max_time_constant_s = 5.0;      // a larger T is no inclinometer: not observable
  double robust_threshold = 4.685;       // Tukey biweight, in robust sigmas (95 % efficiency)
  double max_sigma_s = 0.02;             // a larger sigma: not observable
  double jackknife_block_s = 1.0;        // blocks of the sigma's jackknife (at least 2h + 3T)
  int max_iterations = 80;
  double scanner_probe_s = 0.05;         // the controls' times are shifted by -+ this for the scanner's offset
  bool validate(std::string* error) const;
};

// The along-track specific force of the inclinometer at its epochs (survey time).
struct SpecificForceSeries {
  std::vector<double> time_s;
  std::vector<double> force_m_s2;  // y(t) above
};

struct OdometerDelayFit {
  bool observable = false;
  std::string reason;              // why not, when not
  double offset_s = 0.0;           // D: true - declared odometer time offset
  double sigma_s = 0.0;
  double time_constant_s = 0.0;    // T of the inclinometer
  double time_constant_sigma_s = 0.0;
  double gain = 0.0;               // G
  double residual_rms_m_s2 = 0.0;  // weighted rms of the residuals
  std::size_t jackknife_blocks = 0;  // of the sigma
  std::size_t windows = 0, samples = 0;
};

// The fit of D above. distance_m(u): the track distance the dead reckoning uses at
// survey time u (declared offset applied), a function so that tests can give one.
OdometerDelayFit fit_odometer_delay(const SpecificForceSeries& force, const std::function<double(double)>& distance_m,
                                    const TimeOffsetOptions& options);

// The track distance the dead reckoning reads at survey time u (the declared odometer
// time offset and the grid scale applied; DeadReckoningStream::odometer_at).
std::function<double(double)> odometer_distance(const SurveyConfig& config, const SurveyData& data);

// The inclinometer's along-track specific force from a survey: its pitch less the
// zero, against the INS body pitch interpolated to its epochs. Empty without an
// inclinometer.
SpecificForceSeries along_track_specific_force(const SurveyConfig& config, const SurveyData& data);

// The odometer time offset of a survey: declared, and estimated with its sigma where
// the starts and stops make it observable (docs/estimator.md section 14).
EstimatedQuantity estimate_odometer_time_offset(const SurveyConfig& config, const SurveyData& data,
                                                const TimeOffsetOptions& options, OdometerDelayFit* fit = nullptr);

// The odometer's offset into the statistics (declared, and estimated where observable),
// the scanner's declared value where the adjustment has not estimated it, and a warning
// for each estimate more than 3 sigma from its declared value. Reported, not applied:
// the warning asks for the value in survey.toml.
void report_time_offsets(const SurveyConfig& config, const SurveyData& data, const TimeOffsetOptions& options,
                         AdjustmentStatistics& statistics, const std::function<void(const std::string&)>& warn);

}  // namespace tmls::nav
