#pragma once
// The scanner time offset from the controls (docs/estimator.md section 14). A target
// seen at scanner time t_s is placed at survey time t_s + offset (SPEC 2); an error e
// in the offset puts the dead reckoning's position there off by v e along the track
// (v the velocity at the sighting). Shifting the controls' times by delta moves their
// observations z by v f delta, linearly, so the adjustment's chi-square (the forward
// innovations, -2 log-likelihood up to a constant) is a parabola in delta:
//
//   chi2(delta) = (delta - e)^2 / sigma^2 + const,
//
// sampled at -d, 0, +d. Where every control is seen at the same speed the shift is a
// translation the position states take up: the parabola is flat and sigma large (not
// observable).
#include <functional>
#include <vector>

#include "tmls/nav/adjustment_statistics.hpp"
#include "tmls/nav/error_model.hpp"
#include "tmls/nav/filter_model.hpp"
#include "tmls/nav/observation_sites.hpp"
#include "tmls/nav/site_smoother.hpp"
#include "tmls/nav/solver.hpp"

namespace tmls::nav {

// The adjustment's sites with the controls' times shifted by delta (s): their dead
// reckoning moved by v f delta, with the speed v from speed_m_s(t).
std::vector<Site> shift_control_times(const std::vector<Site>& sites, double delta_s,
                                      const std::function<double(double)>& speed_m_s);

// declared = config's scanner_time_offset_s; estimated where sigma <= max_sigma_s.
// active: the sites left in the adjustment; degrees_of_freedom: its redundancy. sigma is
// scaled by the variance factor at the minimum, chi2_min / (dof - 1), when above 1.
EstimatedQuantity estimate_scanner_time_offset(const std::vector<FilterModel>& models, const std::vector<Node>& nodes,
                                               const std::vector<Site>& sites, const std::vector<char>& active,
                                               const NoiseDensities& q, const SolverOptions& options,
                                               const SurveyConfig& config, const SurveyData& data,
                                               int degrees_of_freedom);

}  // namespace tmls::nav
