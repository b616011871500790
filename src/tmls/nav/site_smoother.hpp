#pragma once
// The Kalman filter and RTS smoother of the error states over filter nodes, observed
// by the sites (docs/estimator.md section 5): the generic kalman_rts (kalman.hpp, the
// code the golden test covers) on the model's scaled state x' = D^-1 x.
#include <cstddef>
#include <functional>
#include <vector>

#include "tmls/nav/error_model.hpp"
#include "tmls/nav/filter_model.hpp"
#include "tmls/nav/kalman.hpp"
#include "tmls/nav/observation_sites.hpp"

namespace tmls::nav {

// A node of the filter grid: an epoch with the block of dead reckoning that leads to it.
struct Node {
  std::size_t epoch = 0;
  double time_s = 0.0;
  BlockSums block;   // from the previous node to this one (empty at node 0)
};

// Node 0 and the nodes with sites, with the blocks between them composed exactly
// (F = F_k ... F_1, Q accumulated), in the model's unscaled units.
struct CompositeChain {
  std::vector<std::size_t> node;   // grid node of each chain step
  std::vector<MatX> F, Q;          // into each step
  // Chain step of a grid node that has sites.
  std::size_t step_of_node(std::size_t grid_node) const;
};

CompositeChain build_chain(const FilterModel& m, const std::vector<Node>& nodes, const std::vector<Site>& sites,
                           const NoiseDensities& q);

// Transition (unscaled) into step t of a run.
using TransitionFn = std::function<void(std::size_t t, MatX& F, MatX& Q)>;

struct SmoothedSites {
  std::vector<VecX> x;             // per step, unscaled
  std::vector<MatX> P;
  std::vector<double> site_nis;    // forward innovation nu' S^-1 nu per site (NaN if none)
  std::vector<int> site_dof;
  // The forward innovation's component along the site's forward axis (sin h, cos h, 0)
  // and its sigma, m (NaN where the model has no horizontal position rows).
  std::vector<double> site_along_m;
  std::vector<double> site_along_sigma_m;
};

// KF + RTS over steps at the grid nodes `step_node`; the active, filled sites at those
// nodes observe the state with the linearisation `lin` and the anchor.
SmoothedSites smooth_sites(const FilterModel& m, const std::vector<std::size_t>& step_node, const TransitionFn& transition,
                           const std::vector<Site>& sites, const std::vector<char>& active, const SiteLinearisation& lin,
                           const Vec3& anchor);

// Predicted-residual statistic nu' (H P H' + R)^-1 nu of a site from a state (x, P)
// that did not use it; its rows and the position residual (observed - predicted, E/N/U).
double residual_statistic(const FilterModel& m, const Site& s, const Vec3& anchor, double heading_lin, double pitch_lin,
                          const VecX& x, const MatX& P, int* dof, Vec3* residual);

}  // namespace tmls::nav
