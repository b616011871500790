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

// A window of steady travel (SiteKind::MovingPitch) folded into the chain step before
// it (docs/estimator.md section 5, "Folded windows"): the filter from that step's state
// x_a through the nodes to the window predicts it as h (A x_a + c), so given x_a the
// window is the row y = M x_a + e, e ~ N(0, S), independent of the other windows' rows.
struct FoldedWindow {
  std::size_t site = 0;
  VecX M;               // unscaled
  double y = 0.0, S = 0.0;
};

// Transition (unscaled) into step t of a run; b: offset (size 0: none). Q and b are
// null where only F is needed (the smoother's backward pass).
using TransitionFn = std::function<void(std::size_t t, MatX& F, MatX* Q, VecX* b)>;

// Node 0 and the nodes with sites other than windows of steady travel, with the blocks
// between them composed exactly (F = F_k ... F_1, Q accumulated), in the model's unscaled
// units. The windows the model observes are folded into the step before them: the
// composed transition is then the filter's from x_a given the windows, x_b = F x_a + b + w,
// w ~ N(0, Q), and their rows are held in one block per step.
struct CompositeChain {
  std::vector<std::size_t> node;   // grid node of each chain step
  std::vector<MatX> F, Q;          // into each step
  std::vector<VecX> b;             // offset into each step (size 0: none)
  std::vector<std::vector<FoldedWindow>> windows;  // folded into each step, in time order
  // The rows of a step's windows in one block with unit noise, W x = w + e (at most as
  // many rows as states: their QR factor).
  std::vector<MatX> W;
  std::vector<VecX> w;
  std::vector<char> folded;        // per site: a window folded into a step
  // Chain step of a grid node that has sites (not folded windows).
  std::size_t step_of_node(std::size_t grid_node) const;
  // The chain's steps as smooth_sites takes them: F, Q and b into step t. The chain
  // must outlive the function.
  TransitionFn transition() const;
};

CompositeChain build_chain(const FilterModel& m, const std::vector<Node>& nodes, const std::vector<Site>& sites,
                           const NoiseDensities& q);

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
// nodes observe the state with the linearisation `lin` and the anchor. With `folded`
// (a chain whose steps are step_node), its windows observe their steps instead (they are
// always active), and with window_nis their forward innovations are those the windows
// would have had in the unfolded chain (site_nis, site_dof of 1).
SmoothedSites smooth_sites(const FilterModel& m, const std::vector<std::size_t>& step_node, const TransitionFn& transition,
                           const std::vector<Site>& sites, const std::vector<char>& active, const SiteLinearisation& lin,
                           const Vec3& anchor, const CompositeChain* folded = nullptr, bool window_nis = true);

// Predicted-residual statistic nu' (H P H' + R)^-1 nu of a site from a state (x, P)
// that did not use it; its rows and the position residual (observed - predicted, E/N/U).
// `information` (when given) gains S^-1 on the E/N/U axes the model observes: a bias b u
// of the observed position adds b^2 u' S^-1 u to the statistic's expectation
// (docs/estimator.md section 10, "Minimal detectable bias").
double residual_statistic(const FilterModel& m, const Site& s, const Vec3& anchor, double heading_lin, double pitch_lin,
                          const VecX& x, const MatX& P, int* dof, Vec3* residual, Mat3* information = nullptr);

}  // namespace tmls::nav
