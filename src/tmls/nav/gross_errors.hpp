#pragma once
// The controls' tests (docs/estimator.md sections 9-10): leave-one-out rejection of
// gross errors, then the adjustment statistics of what is left.
#include <functional>
#include <string>

#include "tmls/nav/adjustment_statistics.hpp"
#include "tmls/nav/chain_adjustment.hpp"
#include "tmls/nav/solver.hpp"

namespace tmls::nav {

using WarnFn = std::function<void(const std::string&)>;

// The residual of a control on the track axes at its chainage, and its minimal
// detectable bias on each (docs/estimator.md section 10).
ControlResidual control_residual(const std::string& label, const LeaveOneOut& l, const Site& s,
                                 const SurveyConfig& config, const SolverOptions& options);

// Baarda's lambda0 of the leave-one-out test with dof rows: its bound at
// gross_error_probability, with detection_power (kept per thread and argument).
double detection_noncentrality(int dof, const SolverOptions& options);

// With 3 or more controls: the worst control whose leave-one-out statistic exceeds its
// chi-square bound is rejected (named in `rejected` and the warnings, its residual
// appended to statistics.controls), and the adjustment rerun, until none does; then
// reject_disagreeing_pair. Returns the secondary-filtering passes of the last run.
int reject_gross_errors(ChainAdjustment& adjustment, const std::vector<Site>& sites, const SurveyConfig& config,
                        const SolverOptions& options, std::vector<RejectedControl>& rejected,
                        AdjustmentStatistics& statistics, const WarnFn& warn);

// With exactly 2 controls left: when either's leave-one-out statistic exceeds its bound,
// both are rejected (the pair disagrees and nothing singles out one), so that no control
// kept in the adjustment lies beyond its bound. Returns whether it rejected them.
bool reject_disagreeing_pair(ChainAdjustment& adjustment, const std::vector<Site>& sites, const SurveyConfig& config,
                             const SolverOptions& options, std::vector<RejectedControl>& rejected,
                             AdjustmentStatistics& statistics, const WarnFn& warn);

// Variance factor and its bounds, every remaining control's normalised residual,
// the findings (assess_adjustment), the minimal detectable biases and the unchecked
// controls (named in the warnings) and sections (find_unchecked_sections).
void fill_statistics(const ChainAdjustment& adjustment, const std::vector<Site>& sites, const SurveyConfig& config,
                     const SolverOptions& options, AdjustmentStatistics& statistics, const WarnFn& warn);

}  // namespace tmls::nav
