#include "tmls/nav/scanner_time_offset.hpp"

#include <algorithm>
#include <cmath>

#include "tmls/nav/chain_adjustment.hpp"
#include "tmls/nav/time_offsets.hpp"

namespace tmls::nav {

namespace {
// The speed at a sighting is the mean over this span (s).
constexpr double kTargetSpeedSpanS = 0.5;
}  // namespace

std::vector<Site> shift_control_times(const std::vector<Site>& sites, double delta_s,
                                      const std::function<double(double)>& speed_m_s) {
  std::vector<Site> out = sites;
  for (Site& s : out) {
    if (s.kind != SiteKind::Control || !s.filled) continue;
    const double v = speed_m_s(s.time_s);
    const double sh = std::sin(s.attitude_dr.heading), ch = std::cos(s.attitude_dr.heading);
    const double sp = std::sin(s.attitude_dr.pitch), cp = std::cos(s.attitude_dr.pitch);
    s.position_dr += v * delta_s * Vec3(sh * cp, ch * cp, sp);
    s.distance_dr += v * delta_s;
    s.time_s += delta_s;
  }
  return out;
}

EstimatedQuantity estimate_scanner_time_offset(const std::vector<FilterModel>& models, const std::vector<Node>& nodes,
                                               const std::vector<Site>& sites, const std::vector<char>& active,
                                               const NoiseDensities& q, const SolverOptions& options,
                                               const SurveyConfig& config, const SurveyData& data,
                                               int degrees_of_freedom) {
  EstimatedQuantity out;
  out.declared = config.calibration.scanner_time_offset_s;
  out.value = out.declared;
  const std::function<double(double)> distance = odometer_distance(config, data);
  const auto speed = [&distance](double t) {
    return (distance(t + 0.5 * kTargetSpeedSpanS) - distance(t - 0.5 * kTargetSpeedSpanS)) / kTargetSpeedSpanS;
  };
  // The most the controls can tell: their speeds' weighted spread with every other
  // error known and only a common translation free; the adjustment can tell no more.
  // Below max_sigma_s's information the probes are not run.
  double sw = 0.0, swv = 0.0, swvv = 0.0;
  for (std::size_t i = 0; i < sites.size(); ++i) {
    const Site& s = sites[i];
    if (!active[i] || !s.filled || s.kind != SiteKind::Control) continue;
    const double sh = std::sin(s.attitude_dr.heading), ch = std::cos(s.attitude_dr.heading);
    const Vec3 f(sh, ch, 0.0);
    const double var = f.cwiseProduct(f).dot(s.sigma_nav.cwiseProduct(s.sigma_nav));
    if (!(var > 0.0)) continue;
    const double v = speed(s.time_s);
    sw += 1.0 / var;
    swv += v / var;
    swvv += v * v / var;
  }
  const double max_information = sw > 0.0 ? swvv - swv * swv / sw : 0.0;
  const double max_sigma = options.time_offsets.max_sigma_s;
  if (!(max_information * max_sigma * max_sigma > 1.0)) return out;

  // chi2 at -d, 0, +d: the adjustment as it stands (the same sites left out).
  const double d = options.time_offsets.scanner_probe_s;
  double chi2[3] = {0.0, 0.0, 0.0};
  for (int k = 0; k < 3; ++k) {
    const std::vector<Site> shifted = shift_control_times(sites, (k - 1) * d, speed);
    ChainAdjustment adj(models, nodes, shifted, q, options);
    for (std::size_t i = 0; i < sites.size(); ++i)
      if (!active[i] && sites[i].filled && sites[i].is_position()) adj.deactivate(shifted[i].label());
    adj.set_anchor();
    adj.iterate();
    for (std::size_t i = 0; i < shifted.size(); ++i) {
      if (!adj.active()[i]) continue;
      for (const SmoothedSites& s : adj.current())
        if (!std::isnan(s.site_nis[i])) chi2[k] += s.site_nis[i];
    }
  }
  const double a = (chi2[2] + chi2[0] - 2.0 * chi2[1]) / (2.0 * d * d);  // 1 / sigma^2
  const double b = (chi2[2] - chi2[0]) / (2.0 * d);
  if (!(a > 0.0)) return out;
  const double correction = -b / (2.0 * a);
  const double chi2_min = chi2[1] - b * b / (4.0 * a);
  const double variance_factor = degrees_of_freedom > 1 ? chi2_min / (degrees_of_freedom - 1) : 1.0;
  const double sigma = std::sqrt(std::max(1.0, variance_factor) / a);
  if (!(sigma <= options.time_offsets.max_sigma_s) || std::abs(correction) > options.time_offsets.max_offset_s) return out;
  out.estimated = true;
  out.value = out.declared + correction;
  out.sigma = sigma;
  return out;
}

}  // namespace tmls::nav
