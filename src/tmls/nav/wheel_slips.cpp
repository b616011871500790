#include "tmls/nav/wheel_slips.hpp"

#include <cmath>
#include <map>
#include <string>

#include <fmt/format.h>

#include "tmls/core/chainage.hpp"
#include "tmls/nav/chi_square.hpp"

namespace tmls::nav {

std::vector<DetectedStep> find_wheel_slips(const ChainAdjustment& adjustment, const std::vector<Site>& sites,
                                           const SurveyConfig& config, double probability, const WarnFn& warn) {
  // One entry per control (its sites seen within one pass): the most significant
  // along-track innovation of its sites over the filters.
  struct Control {
    std::size_t site = 0;
    double along = 0.0, sigma = 0.0, z = 0.0;
  };
  std::map<std::string, Control> by_label;
  std::map<double, std::string> in_time;
  for (std::size_t i = 0; i < sites.size(); ++i) {
    if (!adjustment.active()[i] || sites[i].kind != SiteKind::Control) continue;
    const std::string label = sites[i].label();
    if (!by_label.count(label)) in_time.emplace(sites[i].time_s, label);
    Control& c = by_label[label];
    for (const SmoothedSites& s : adjustment.current()) {
      const double a = s.site_along_m[i], sg = s.site_along_sigma_m[i];
      if (std::isnan(a) || !(sg > 0.0)) continue;
      if (std::abs(a) / sg > c.z) c = {i, a, sg, std::abs(a) / sg};
    }
  }
  // |nu| / sigma beyond the two-sided bound: chi-square with one degree of freedom.
  const double bound = std::sqrt(chi_square_quantile(1, probability));
  const double dir = config.survey.chainage_direction < 0 ? -1.0 : 1.0;
  auto chainage = [&](const Site& s) { return config.survey.start_chainage_m + dir * s.distance_dr; };
  std::vector<DetectedStep> steps;
  int n = 0;
  double previous_chainage = 0.0;
  for (const auto& [time, label] : in_time) {
    const Control& c = by_label[label];
    const double here = chainage(sites[c.site]);
    if (n++ >= 2 && c.z > bound) {
      DetectedStep step;
      step.kind = DetectedStep::Kind::WheelSlip;
      step.time_s = sites[c.site].time_s;
      step.chainage_m = here;
      step.from_chainage_m = previous_chainage;
      step.size = c.along;
      step.sigma = c.sigma;
      steps.push_back(step);
      warn(fmt::format("wheel slip: the odometer counted {:+.1f} mm +- {:.1f} mm against the track between the "
                       "controls at chainage {} and {} (found at control {}, {:.1f} sigma)",
                       c.along * 1e3, c.sigma * 1e3, format_chainage(previous_chainage, 1), format_chainage(here, 1),
                       label, c.z));
      // The forward filter has taken part of the step into the odometer scale, which
      // then mispredicts the controls after it: they are not tested.
      break;
    }
    previous_chainage = here;
  }
  return steps;
}

}  // namespace tmls::nav
