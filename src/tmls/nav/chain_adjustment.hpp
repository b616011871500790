#pragma once
// The adjustment of the error states on the chain of observation nodes
// (docs/estimator.md sections 1, 5, 6): the anchor of the dead reckoning, the filters
// of the method over the composed chain, secondary filtering (relinearised
// observations), and the leave-one-out prediction of a control.
#include <map>
#include <set>
#include <string>
#include <vector>

#include "tmls/nav/filter_model.hpp"
#include "tmls/nav/observation_sites.hpp"
#include "tmls/nav/site_smoother.hpp"
#include "tmls/nav/solver.hpp"

namespace tmls::nav {

// What the controls' test statistics need of a leave-one-out run.
struct LeaveOneOut {
  double chi_square = 0.0;   // sum nu' S^-1 nu of the control's sites, predicted without it
  int dof = 0;
  double forward_nis = 0.0;  // forward innovation statistic of its updates in the full run
  int forward_dof = 0;
  Vec3 residual_nav = Vec3::Zero();   // observed - predicted, summed over the filters' rows
  Mat3 information_nav = Mat3::Zero(); // sum of the predictions' S^-1 on E/N/U (1/m^2)
  std::size_t site = 0;               // one of its sites
};

class ChainAdjustment {
 public:
  ChainAdjustment(const std::vector<FilterModel>& models, const std::vector<Node>& nodes, const std::vector<Site>& sites,
                  const NoiseDensities& q, const SolverOptions& options);

  // Position sites (controls, fixes) still in the adjustment, by label.
  std::set<std::string> control_labels() const;
  // Translation of the dead reckoning onto the first active control (docs/estimator.md 1).
  void set_anchor();
  const Vec3& anchor() const { return anchor_; }
  // Secondary filtering (Han 2022 sec. 3.2) from a zero linearisation: filter, rebuild
  // the observations with the smoothed attitude errors, until they move less than
  // secondary_threshold_m. Returns the passes run; current() holds the last.
  int iterate();
  const std::vector<SmoothedSites>& current() const { return current_; }
  // Builds the chains again: after the windows' sigmas changed (they are folded into it).
  void refold();
  // The adjustment without the control `label`, predicting its sites (kept until the
  // adjustment changes: the gross-error test and the statistics ask for the same ones).
  LeaveOneOut leave_one_out(const std::string& label) const;
  void deactivate(const std::string& label);

  const std::vector<char>& active() const { return active_; }
  const SiteLinearisation& linearisation() const { return lin_; }
  const std::vector<FilterModel>& models() const { return models_; }

 private:
  // window_nis: the windows' forward innovations too (not needed by a leave-one-out).
  std::vector<SmoothedSites> run(const std::vector<char>& active, bool window_nis) const;
  const std::vector<FilterModel>& models_;
  const std::vector<Node>& nodes_;
  const std::vector<Site>& sites_;
  const NoiseDensities q_;
  const SolverOptions& options_;
  std::vector<CompositeChain> chains_;
  std::vector<char> active_;
  SiteLinearisation lin_;
  Vec3 anchor_ = Vec3::Zero();
  std::vector<SmoothedSites> current_;
  mutable std::map<std::string, LeaveOneOut> left_out_;
};

}  // namespace tmls::nav
