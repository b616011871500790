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
    case FindingCause::UncheckedControls: return "unchecked_controls";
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

namespace {

// "lateral 96 mm, along-track 41 mm": the axes whose minimal detectable bias exceeds the limit.
std::string undetectable_axes(const ControlResidual& c, double limit_m) {
  std::string out;
  const std::pair<const char*, double> axes[] = {
      {"lateral", c.mdb_lateral_m}, {"vertical", c.mdb_vertical_m}, {"along-track", c.mdb_along_m}};
  for (const auto& [axis, mdb] : axes) {
    if (!(mdb > limit_m)) continue;
    if (!out.empty()) out += ", ";
    out += std::isfinite(mdb) ? fmt::format("{} {:.0f} mm", axis, mdb * 1e3) : fmt::format("{} not observed", axis);
  }
  return out;
}

}  // namespace

void find_unchecked_sections(AdjustmentStatistics& st) {
  st.unchecked.clear();
  std::vector<const ControlResidual*> used;
  for (const ControlResidual& c : st.controls)
    if (!c.rejected) used.push_back(&c);
  if (used.empty()) return;
  std::size_t first = used.size(), last = 0;
  for (std::size_t i = 0; i < used.size(); ++i)
    if (used[i]->checked) {
      first = std::min(first, i);
      last = i;
    }
  auto names = [&](std::size_t from, std::size_t to) {  // [from, to)
    std::string out;
    for (std::size_t i = from; i < to; ++i) {
      out += (out.empty() ? "" : ", ") + used[i]->id + " (" + undetectable_axes(*used[i], st.mdb_limit_m) + ")";
    }
    return out;
  };
  const double limit_mm = st.mdb_limit_m * 1e3;
  if (first == used.size()) {
    UncheckedSection u;
    u.at_start = true;
    for (const ControlResidual* c : used) u.controls.push_back(c->id);
    st.unchecked.push_back(u);
    st.findings.push_back({FindingCause::UncheckedControls, false,
                           fmt::format("no control is checked by the others to {:.0f} mm, the whole run is unchecked: "
                                       "errors below these sizes would go unnoticed: {}; survey more controls or check "
                                       "targets",
                                       limit_mm, names(0, used.size()))});
    return;
  }
  if (first > 0) {
    UncheckedSection u;
    u.at_start = true;
    u.checked_control = used[first]->id;
    u.chainage_m = used[first]->chainage_m;
    for (std::size_t i = 0; i < first; ++i) u.controls.push_back(used[i]->id);
    st.unchecked.push_back(u);
    st.findings.push_back({FindingCause::UncheckedControls, false,
                           fmt::format("the run before control {} (chainage {:.1f} m), the first one the others check "
                                       "to {:.0f} mm, is unchecked: it rests on {} whose errors below these sizes "
                                       "would go unnoticed; survey a control or check target beyond it",
                                       used[first]->id, used[first]->chainage_m, limit_mm, names(0, first))});
  }
  if (last + 1 < used.size()) {
    UncheckedSection u;
    u.at_start = false;
    u.checked_control = used[last]->id;
    u.chainage_m = used[last]->chainage_m;
    for (std::size_t i = last + 1; i < used.size(); ++i) u.controls.push_back(used[i]->id);
    st.unchecked.push_back(u);
    st.findings.push_back({FindingCause::UncheckedControls, false,
                           fmt::format("the run after control {} (chainage {:.1f} m), the last one the others check "
                                       "to {:.0f} mm, is unchecked: it rests on {} whose errors below these sizes "
                                       "would go unnoticed; survey a control or check target beyond it",
                                       used[last]->id, used[last]->chainage_m, limit_mm, names(last + 1, used.size()))});
  }
}

}  // namespace tmls::nav
