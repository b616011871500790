#include "tmls/nav/gross_errors.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>

#include <fmt/format.h>

#include "tmls/nav/chi_square.hpp"

namespace tmls::nav {

double detection_noncentrality(int dof, const SolverOptions& options) {
  thread_local std::map<std::tuple<int, double, double>, double> kept;
  const auto key = std::make_tuple(dof, options.gross_error_probability, options.detection_power);
  if (const auto k = kept.find(key); k != kept.end()) return k->second;
  const double lambda0 = chi_square_noncentrality(
      dof, chi_square_quantile(dof, options.gross_error_probability), options.detection_power);
  kept.emplace(key, lambda0);
  return lambda0;
}

namespace {

// MDB along the unit vector u: the bias b u raises the expectation of the statistic by
// lambda = b^2 u' W u (W: the predictions' S^-1), detected with the power when
// lambda >= lambda0 (docs/estimator.md eq. 10.1).
double minimal_detectable_bias(const Mat3& W, const Vec3& u, double lambda0) {
  const double w = u.dot(W * u);
  return w > 0.0 ? std::sqrt(lambda0 / w) : std::numeric_limits<double>::infinity();
}

}  // namespace

ControlResidual control_residual(const std::string& label, const LeaveOneOut& l, const Site& s,
                                 const SurveyConfig& config, const SolverOptions& options) {
  ControlResidual c;
  c.id = label;
  c.time_s = s.time_s;
  const double dir = config.survey.chainage_direction < 0 ? -1.0 : 1.0;
  c.chainage_m = config.survey.start_chainage_m + dir * s.distance_dr;
  c.distance_m = s.distance_dr;
  c.heading_change_rad = s.heading_unwrapped_dr;
  c.residual_nav = l.residual_nav;
  const double h = s.attitude_dr.heading;  // SPEC 1: forward (sin h, cos h), left (-cos h, sin h)
  c.along_m = l.residual_nav.dot(Vec3(std::sin(h), std::cos(h), 0.0));
  c.lateral_m = l.residual_nav.dot(Vec3(-std::cos(h), std::sin(h), 0.0));
  c.vertical_m = l.residual_nav.z();
  c.chi_square = l.chi_square;
  c.dof = l.dof;
  c.normalised = std::sqrt(l.chi_square / std::max(l.dof, 1));
  if (l.dof > 0) {
    const double lambda0 = detection_noncentrality(l.dof, options);
    c.mdb_lateral_m = minimal_detectable_bias(l.information_nav, Vec3(-std::cos(h), std::sin(h), 0.0), lambda0);
    c.mdb_vertical_m = minimal_detectable_bias(l.information_nav, Vec3(0.0, 0.0, 1.0), lambda0);
    c.mdb_along_m = minimal_detectable_bias(l.information_nav, Vec3(std::sin(h), std::cos(h), 0.0), lambda0);
    c.checked = std::max({c.mdb_lateral_m, c.mdb_vertical_m, c.mdb_along_m}) <= options.mdb_limit_m;
  }
  return c;
}

int reject_gross_errors(ChainAdjustment& adj, const std::vector<Site>& sites, const SurveyConfig& config,
                        const SolverOptions& options, std::vector<RejectedControl>& rejected,
                        AdjustmentStatistics& statistics, const WarnFn& warn) {
  int iterations = 0;
  while (adj.control_labels().size() >= 3) {
    std::string worst_label;
    double worst_ratio = 1.0;
    LeaveOneOut worst;
    for (const std::string& label : adj.control_labels()) {
      const LeaveOneOut l = adj.leave_one_out(label);
      if (l.dof == 0) continue;
      const double ratio = l.chi_square / chi_square_quantile(l.dof, options.gross_error_probability);
      if (ratio > worst_ratio) {
        worst_ratio = ratio;
        worst_label = label;
        worst = l;
      }
    }
    if (worst_label.empty()) break;
    const double bound = chi_square_quantile(worst.dof, options.gross_error_probability);
    const double nis_bound =
        worst.forward_dof > 0 ? chi_square_quantile(worst.forward_dof, options.gross_error_probability) : 0.0;
    const Vec3& r = worst.residual_nav;
    const std::string reason = fmt::format(
        "gross error: leave-one-out residual {:.1f} mm (E {:.1f}, N {:.1f}, H {:.1f}), chi-square {:.1f} > {:.1f}; "
        "forward innovation chi-square {:.1f} (bound {:.1f})",
        r.norm() * 1e3, r(0) * 1e3, r(1) * 1e3, r(2) * 1e3, worst.chi_square, bound, worst.forward_nis, nis_bound);
    rejected.push_back({worst_label, reason});
    warn(fmt::format("control {} rejected: {}", worst_label, reason));
    ControlResidual c = control_residual(worst_label, worst, sites[worst.site], config, options);
    c.rejected = true;
    statistics.controls.push_back(c);
    adj.deactivate(worst_label);
    adj.set_anchor();
    iterations = adj.iterate();
  }
  if (reject_disagreeing_pair(adj, sites, config, options, rejected, statistics, warn)) iterations = 0;
  return iterations;
}

bool reject_disagreeing_pair(ChainAdjustment& adj, const std::vector<Site>& sites, const SurveyConfig& config,
                             const SolverOptions& options, std::vector<RejectedControl>& rejected,
                             AdjustmentStatistics& statistics, const WarnFn& warn) {
  const std::set<std::string> labels = adj.control_labels();
  if (labels.size() != 2) return false;
  // Two controls predict each other: their leave-one-out statistics test the one
  // difference between them, so either beyond its bound means the pair disagrees, and
  // nothing tells which of the two is wrong (docs/estimator.md section 9, item 4).
  std::vector<std::pair<std::string, LeaveOneOut>> pair;
  bool beyond = false;
  for (const std::string& label : labels) {
    pair.emplace_back(label, adj.leave_one_out(label));
    const LeaveOneOut& l = pair.back().second;
    if (l.dof > 0 && l.chi_square > chi_square_quantile(l.dof, options.gross_error_probability)) beyond = true;
  }
  if (!beyond) return false;
  for (std::size_t k = 0; k < 2; ++k) {
    const auto& [label, l] = pair[k];
    const std::string& other = pair[1 - k].first;
    const double bound = chi_square_quantile(std::max(l.dof, 1), options.gross_error_probability);
    const Vec3& r = l.residual_nav;
    const std::string reason = fmt::format(
        "disagrees with control {}: predicted from it, residual {:.1f} mm (E {:.1f}, N {:.1f}, H {:.1f}), "
        "chi-square {:.1f} > {:.1f}; with two controls neither can be singled out as the wrong one (check both "
        "coordinates, or add a third control)",
        other, r.norm() * 1e3, r(0) * 1e3, r(1) * 1e3, r(2) * 1e3, l.chi_square, bound);
    rejected.push_back({label, reason});
    warn(fmt::format("control {} rejected: {}", label, reason));
    ControlResidual c = control_residual(label, l, sites[l.site], config, options);
    c.rejected = true;
    statistics.controls.push_back(c);
  }
  for (const auto& [label, l] : pair) adj.deactivate(label);
  return true;
}

void fill_statistics(const ChainAdjustment& adj, const std::vector<Site>& sites, const SurveyConfig& config,
                     const SolverOptions& options, AdjustmentStatistics& st, const WarnFn& warn) {
  // The variance factor from the forward innovations of every active site; the
  // redundancy is their rows less the position states the first control fixes.
  double nis_sum = 0.0;
  int rows = 0;
  for (std::size_t i = 0; i < sites.size(); ++i) {
    if (!adj.active()[i]) continue;
    for (const SmoothedSites& s : adj.current())
      if (!std::isnan(s.site_nis[i])) {
        nis_sum += s.site_nis[i];
        rows += s.site_dof[i];
      }
  }
  int diffuse = 0;
  for (const FilterModel& m : adj.models()) diffuse += m.position_rows(nullptr);
  st.degrees_of_freedom = std::max(0, rows - diffuse);
  st.available = st.degrees_of_freedom > 0;
  if (st.available) {
    st.variance_factor = nis_sum / st.degrees_of_freedom;
    const double alpha = 1.0 - st.probability;
    st.chi_square_lower = chi_square_quantile(st.degrees_of_freedom, 0.5 * alpha);
    st.chi_square_upper = chi_square_quantile(st.degrees_of_freedom, 1.0 - 0.5 * alpha);
    st.variance_factor_in_bounds = nis_sum >= st.chi_square_lower && nis_sum <= st.chi_square_upper;
  }
  const std::set<std::string> labels = adj.control_labels();
  if (labels.size() >= 2)
    for (const std::string& label : labels) {
      const LeaveOneOut l = adj.leave_one_out(label);
      if (l.dof > 0) st.controls.push_back(control_residual(label, l, sites[l.site], config, options));
    }
  std::stable_sort(st.controls.begin(), st.controls.end(),
                   [](const ControlResidual& a, const ControlResidual& b) { return a.time_s < b.time_s; });
  st.detection_power = options.detection_power;
  st.mdb_limit_m = options.mdb_limit_m;
  assess_adjustment(st, static_cast<int>(labels.size()));
  for (const Finding& f : st.findings)
    if (f.bad) warn(f.words);
  // The controls the others cannot check, by name with what would go unnoticed
  // (docs/estimator.md section 10, "Minimal detectable bias"), and the sections of the
  // run that rest on them alone.
  if (labels.size() >= 3) {
    const ControlResidual* first_used = nullptr;
    const ControlResidual* last_used = nullptr;
    for (const ControlResidual& c : st.controls)
      if (!c.rejected) {
        if (!first_used) first_used = &c;
        last_used = &c;
      }
    for (const ControlResidual& c : st.controls) {
      if (c.rejected || c.checked) continue;
      std::string what;
      const std::pair<const char*, double> axes[] = {
          {"lateral", c.mdb_lateral_m}, {"vertical", c.mdb_vertical_m}, {"along-track", c.mdb_along_m}};
      for (const auto& [axis, mdb] : axes) {
        if (!(mdb > options.mdb_limit_m)) continue;
        if (!what.empty()) what += " or ";
        what += std::isfinite(mdb) ? fmt::format("{} {} error below {:.0f} mm", axis[0] == 'a' ? "an" : "a", axis, mdb * 1e3)
                                   : fmt::format("any {} error", axis);
      }
      warn(fmt::format("control {} at chainage {:.1f} m: {} would go unnoticed (the other controls cannot check it "
                       "to {:.0f} mm): survey a control or check target {} it",
                       c.id, c.chainage_m, what, options.mdb_limit_m * 1e3,
                       &c == first_used || &c == last_used ? "beyond" : "near"));
    }
    find_unchecked_sections(st);
  }
}

}  // namespace tmls::nav
