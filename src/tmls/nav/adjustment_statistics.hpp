#pragma once
// Statistics of the adjustment: how well the error model explains the controls
// (docs/estimator.md#adjustment-statistics). Plain data, filled by the solver, shown
// in report.json and report.html.
//
// The a-posteriori variance factor is the normalised innovation sum of the controls
// divided by its degrees of freedom (the redundancy):
//
//   s0^2 = sum_i nu_i' S_i^-1 nu_i / dof,   dof = sum_i rows(nu_i) - (observable states)
//
// With a correct model and honest sigmas, s0^2 dof is chi-square with dof degrees of
// freedom: s0^2 lies in [chi2_lower, chi2_upper] / dof with the test's probability.
#include <cmath>
#include <string>
#include <vector>

#include "tmls/core/rotation.hpp"

namespace tmls::nav {

// The likely cause of a finding, for words in the report and a verdict.
enum class FindingCause {
  None,                  // model and data agree
  GrossError,            // one control far off: a typo, a wrong target or a bad pick
  OdometerLeverArm,      // along-track residuals follow the heading change
  OdometerScale,         // along-track residuals grow with distance
  Heading,               // lateral residuals grow along the track (heading error, jump)
  Pitch,                 // vertical residuals grow along the track
  WheelSlip,             // an along-track step between two controls
  ClockOffset,           // residuals follow the speed (sensor time offsets)
  UncheckedControls,     // controls whose errors the others cannot expose (end controls)
  VarianceFactor,        // s0^2 outside its chi-square bound without a clearer pattern
  TooFewControls,        // no redundancy: the model cannot be checked
};

const char* to_string(FindingCause cause);

struct Finding {
  FindingCause cause = FindingCause::None;
  bool bad = false;        // true: the verdict is NOT GOOD
  std::string words;       // one sentence for the surveyor
};

// The residual of one control after the adjustment, normalised by its sigma
// (leave-one-out predicted residual: the adjustment without that control).
struct ControlResidual {
  std::string id;
  double time_s = 0.0;
  double chainage_m = 0.0;
  double distance_m = 0.0;                   // odometer distance from the start (for patterns)
  double heading_change_rad = 0.0;           // continuous heading (rad): its differences are the turns
  Vec3 residual_nav = Vec3::Zero();          // m, E/N/U: observed - predicted
  double lateral_m = 0.0, vertical_m = 0.0, along_m = 0.0;   // the same in the track frame
  double normalised = 0.0;                   // sqrt(nu' S^-1 nu / rows): 1 is typical
  double chi_square = 0.0;                   // nu' S^-1 nu
  int dof = 0;                               // rows of nu
  bool rejected = false;
  // Minimal detectable bias on each track axis (m; infinite when the axis is not
  // observed): the smallest error of this control's coordinates that its leave-one-out
  // test finds with the adjustment's detection power (docs/estimator.md section 10,
  // "Minimal detectable bias").
  double mdb_lateral_m = 0.0, mdb_vertical_m = 0.0, mdb_along_m = 0.0;
  // Every axis's minimal detectable bias within AdjustmentStatistics::mdb_limit_m: the
  // other controls check this one.
  bool checked = true;
};

// The run beyond the last control that the others check (or before the first), which
// rests on controls that nothing checks.
struct UncheckedSection {
  bool at_start = false;               // before the first checked control (else after the last)
  std::string checked_control;         // the checked control it begins at; empty: none is checked
  double chainage_m = 0.0;             // that control's chainage
  std::vector<std::string> controls;   // the unchecked controls in it, in time order
};

// An estimated calibration quantity with its 1-sigma and the declared value.
struct EstimatedQuantity {
  bool estimated = false;   // false: not observable on this survey (value = declared)
  double declared = 0.0;
  double value = 0.0;       // declared + correction
  double sigma = 0.0;
  // |value - declared| > 3 sigma: the declared value is likely wrong.
  bool significant() const { return estimated && sigma > 0.0 && std::abs(value - declared) > 3.0 * sigma; }
};

// An event in the data: a wheel slip (along-track step) that the controls expose or
// that the odometer shows itself, or an INS heading step.
struct DetectedStep {
  enum class Kind { WheelSlip, OdometerSlip, HeadingStep } kind = Kind::WheelSlip;
  double time_s = 0.0;
  double chainage_m = 0.0;
  double from_chainage_m = 0.0;  // a slip between controls: the chainage of the control before it (else = chainage_m)
  double size = 0.0;        // m (slip) or rad (heading)
  double sigma = 0.0;
};

struct AdjustmentStatistics {
  bool available = false;          // false: fewer than 2 controls, no adjustment
  double variance_factor = 1.0;    // s0^2 (a-posteriori variance factor)
  int degrees_of_freedom = 0;      // redundancy
  double probability = 0.95;       // of the two-sided chi-square test
  double chi_square_lower = 0.0;   // bounds of s0^2 * dof
  double chi_square_upper = 0.0;
  bool variance_factor_in_bounds = true;
  bool sigmas_scaled = false;      // trajectory sigmas multiplied by sigma_scale
  double sigma_scale = 1.0;        // sqrt(s0^2) when scaled, else 1
  std::vector<ControlResidual> controls;
  double detection_power = 0.8;    // of the leave-one-out test, for the minimal detectable biases
  double mdb_limit_m = 0.0;        // a control with a larger minimal detectable bias is unchecked
  std::vector<UncheckedSection> unchecked;
  EstimatedQuantity odometer_lever_arm_y_m;      // [calibration] odometer_lever_arm_m y
  EstimatedQuantity odometer_time_offset_s;      // [calibration] odometer_time_offset_s
  EstimatedQuantity scanner_time_offset_s;       // [calibration] scanner_time_offset_s
  EstimatedQuantity crab_per_curvature_m;        // the trolley's crab per curvature (declared 0: none)
  EstimatedQuantity inclinometer_zero_pitch_rad; // [calibration] inclinometer_zero_deg pitch
  std::vector<DetectedStep> steps;
  std::vector<Finding> findings;
  bool good() const {
    for (const Finding& f : findings)
      if (f.bad) return false;
    return true;
  }
};

// Findings from the control residuals (docs/estimator.md#adjustment-statistics): more
// than one rejected control, or residuals that grow along the track or follow the
// heading change, make the verdict NOT GOOD with the likely cause in words; a variance
// factor above its bound too. `used_controls`: controls left in the adjustment.
void assess_adjustment(AdjustmentStatistics& statistics, int used_controls);

// The unchecked sections at the start and the end of the run from the used controls'
// `checked` (in time order), and a finding that names them (not bad: unchecked is not
// wrong, but nothing proves it right).
void find_unchecked_sections(AdjustmentStatistics& statistics);

}  // namespace tmls::nav
