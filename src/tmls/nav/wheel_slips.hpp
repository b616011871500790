#pragma once
// Wheel slips that the controls expose (docs/estimator.md section 10): an along-track
// step of the odometer between two controls shows as a forward innovation along the
// track, at the first control after it, beyond what the model's odometer scale and
// slip random walk allow.
#include <vector>

#include "tmls/nav/adjustment_statistics.hpp"
#include "tmls/nav/chain_adjustment.hpp"
#include "tmls/nav/gross_errors.hpp"

namespace tmls::nav {

// The controls left in the adjustment, in time order, from the third on (the first
// anchors the position and the second the odometer scale): where the along-track
// forward innovation exceeds the two-sided bound of `probability` times its sigma, a
// DetectedStep of kind WheelSlip (size = odometer - track, m: > 0 the wheel counted
// more, a spin) at the control's time and chainage, with the chainage of the previous
// control in `from_chainage_m`, named in the warnings. The first slip found ends the
// search: the forward filter has taken part of it into the odometer scale, so the
// controls after it would show a step of the opposite sign.
std::vector<DetectedStep> find_wheel_slips(const ChainAdjustment& adjustment, const std::vector<Site>& sites,
                                           const SurveyConfig& config, double probability, const WarnFn& warn);

}  // namespace tmls::nav
