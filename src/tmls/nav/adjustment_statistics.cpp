#include "tmls/nav/adjustment_statistics.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "tmls/core/sample_statistics.hpp"

namespace tmls::nav {

const char* to_string(FindingCause cause) {
  switch (cause) {
    case FindingCause::None: return "none";
    case FindingCause::GrossError: return "gross_error";
    case FindingCause::OdometerLeverArm: return "odometer_lever_arm";
    case FindingCause::OdometerScale: return "odometer_scale";
    case FindingCause::Heading: return "heading";
    case FindingCause::Pitch: return "pitch";
    case FindingCause::WheelSlip: return "wheel_slip";
    case FindingCause::ClockOffset: return "clock_offset";
    case FindingCause::VarianceFactor: return "variance_factor";
    case FindingCause::TooFewControls: return "too_few_controls";
  }
  return "none";
}

void assess_adjustment(AdjustmentStatistics& st, int used_controls) {
  st.findings.clear();
  int rejected = 0;
  for (const ControlResidual& c : st.controls) rejected += c.rejected ? 1 : 0;
  if (used_controls < 3)
    st.findings.push_back({FindingCause::TooFewControls, false,
                           fmt::format("{} controls in the adjustment: a wrong control or a wrong model cannot be "
                                       "detected; at least 3 are needed",
                                       used_controls)});
  const bool too_high = st.available && !st.variance_factor_in_bounds &&
                        st.variance_factor * st.degrees_of_freedom > st.chi_square_upper;
  if (rejected <= 1 && !too_high) {
    for (const ControlResidual& c : st.controls)
      if (c.rejected)
        st.findings.push_back({FindingCause::GrossError, false,
                               fmt::format("control {} at chainage {:.1f} m is a gross error ({:.1f} mm off, {:.1f} "
                                           "sigma) and was left out",
                                           c.id, c.chainage_m, c.residual_nav.norm() * 1e3, c.normalised)});
    if (st.available && !st.variance_factor_in_bounds && !too_high)
      st.findings.push_back({FindingCause::VarianceFactor, false,
                             fmt::format("variance factor {:.2f} below its bound {:.2f}: the declared sensor and "
                                         "control sigmas are pessimistic",
                                         st.variance_factor, st.chi_square_lower / st.degrees_of_freedom)});
    return;
  }
  // The model does not fit: find the pattern in the residuals of all controls.
  std::vector<double> dist, turn, along, lateral, vertical;
  for (const ControlResidual& c : st.controls) {
    dist.push_back(c.distance_m);
    turn.push_back(c.heading_change_rad);
    along.push_back(c.along_m);
    lateral.push_back(c.lateral_m);
    vertical.push_back(c.vertical_m);
  }
  const double ra = rms(along), rl = rms(lateral), rv = rms(vertical);
  std::string what = rejected > 1 ? fmt::format("{} controls rejected", rejected)
                                  : fmt::format("variance factor {:.2f} above its bound {:.2f}", st.variance_factor,
                                                st.chi_square_upper / std::max(st.degrees_of_freedom, 1));
  Finding f;
  f.bad = true;
  if (ra >= rl && ra >= rv) {
    const double c_turn = std::abs(correlation(turn, along)), c_dist = std::abs(correlation(dist, along));
    if (c_turn >= 0.7 && c_turn >= c_dist) {
      f.cause = FindingCause::OdometerLeverArm;
      f.words = fmt::format("{}: the along-track residuals ({:.1f} mm rms) follow the heading change: check "
                            "[calibration] odometer_lever_arm_m (which rail the odometer wheel runs on)",
                            what, ra * 1e3);
    } else if (c_dist >= 0.7) {
      f.cause = FindingCause::OdometerScale;
      f.words = fmt::format("{}: the along-track residuals ({:.1f} mm rms) grow with distance: the odometer scale "
                            "wanders more than [sensors] odometer_scale allows (wheel wear, temperature)",
                            what, ra * 1e3);
    } else {
      f.cause = FindingCause::WheelSlip;
      f.words = fmt::format("{}: along-track residuals ({:.1f} mm rms) that step between controls: the odometer "
                            "wheel slipped",
                            what, ra * 1e3);
    }
  } else if (rl >= rv) {
    f.cause = FindingCause::Heading;
    f.words = fmt::format("{}: the lateral residuals ({:.1f} mm rms) grow along the track: a heading error the model "
                          "does not hold (a heading step of the INS, or a gyro bias above [sensors] gyro_bias_deg_per_h)",
                          what, rl * 1e3);
  } else {
    f.cause = FindingCause::Pitch;
    f.words = fmt::format("{}: the vertical residuals ({:.1f} mm rms) grow along the track: a pitch error the model "
                          "does not hold (inclinometer zero, or a gyro bias above [sensors] gyro_bias_deg_per_h)",
                          what, rv * 1e3);
  }
  st.findings.push_back(f);
}

}  // namespace tmls::nav
