// The adjustment's chain of observation nodes with the windows of steady travel folded
// into the steps before them (docs/estimator.md section 5, "Folded windows"): the same
// smoothed states at the steps, and the same forward innovations of every site, as the
// filter over every node of the grid with each window at its own node.
#include "tmls/nav/site_smoother.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <vector>

#include "tmls/nav/filter_model.hpp"
#include "tmls/nav/solver.hpp"

namespace tmls::nav {
namespace {

// 200 nodes of 0.5 s along a gentle curve and grade; every coupling of the error model non-zero.
std::vector<Node> grid_nodes() {
  std::vector<Node> nodes(200);
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    nodes[k].epoch = 100 * k;
    nodes[k].time_s = 0.5 * static_cast<double>(k);
    if (k == 0) continue;
    BlockSums& b = nodes[k].block;
    const double h = 0.3 + 0.002 * static_cast<double>(k);  // heading of the block
    const Vec3 fwd(std::sin(h), std::cos(h), 0.01);
    const Vec3 left(-std::cos(h), std::sin(h), 0.0);
    b.duration_s = 0.5;
    b.distance_abs_m = 0.6;
    b.heading_change_rad = 0.001;
    b.J_pos_scale = -0.6 * fwd;
    b.J_pos_heading = 0.6 * left;
    b.J_pos_gyro_z = -0.15 * left;
    b.J_pos_heading_scale = 0.0006 * left;
    b.J_pos_pitch = Vec3(0.0, 0.0, 0.6);
    b.J_pos_gyro_y = Vec3(0.0, 0.0, -0.15);
    b.J_pos_lever_arm_y = 0.001 * fwd;
    b.J_pos_crab = 0.0012 * left;
    b.J_pos_heading_wander = 0.6 * left;
    b.J_pos_pitch_wander = Vec3(0.0, 0.0, 0.6);
    b.J_pos_crab_wander = 0.6 * left;
    b.attitude_wander_decay = std::exp(-0.5 / 60.0);
    b.crab_wander_decay = std::exp(-0.6 / 50.0);
  }
  return nodes;
}

Site control_at(std::size_t node, double time_s, std::mt19937& rng) {
  std::normal_distribution<double> mm(0.0, 0.003);
  Site s;
  s.kind = SiteKind::Control;
  s.id = fmt::format("C{}", node);
  s.node = node;
  s.time_s = time_s;
  s.filled = true;
  s.attitude_dr.heading = 0.3;
  s.position_dr = Vec3(mm(rng), mm(rng), mm(rng));
  s.lever_body = Vec3(0.1, 1.2, 0.5);
  s.sigma_nav = Vec3::Constant(0.002);
  return s;
}

Site pitch_at(SiteKind kind, std::size_t node, double time_s, double sigma, std::mt19937& rng) {
  std::normal_distribution<double> rad(0.0, 3e-5);
  Site s;
  s.kind = kind;
  s.node = node;
  s.time_s = time_s;
  s.filled = true;
  s.pitch_observed = rad(rng);
  s.pitch_sigma = sigma;
  return s;
}

TEST(SiteSmoother, FoldedWindowsGiveTheStatesAndInnovationsOfTheFullGrid) {
  SurveyConfig config;
  const SolverOptions options;
  TurnStates turns;
  turns.lever_arm_y = turns.crab = true;
  const FilterModel m = make_models(Method::Default, config, options, turns, true).front();
  ASSERT_TRUE(m.has_state(ErrorState::inclinometer_zero));
  ASSERT_TRUE(m.has_state(ErrorState::pitch_wander));
  const NoiseDensities q = noise_densities(config, options);
  const std::vector<Node> nodes = grid_nodes();
  std::mt19937 rng(7);
  // Controls, a static span, windows before the first control, between and after the last.
  std::vector<Site> sites;
  const std::set<std::size_t> controls = {12, 70, 131, 190};
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    if (controls.count(k)) sites.push_back(control_at(k, nodes[k].time_s, rng));
    else if (k == 40) sites.push_back(pitch_at(SiteKind::StaticPitch, k, nodes[k].time_s, 1.7e-4, rng));
    else if (k % 3 == 1 || k == 0 || k == 198) sites.push_back(pitch_at(SiteKind::MovingPitch, k, nodes[k].time_s, 2e-5, rng));
  }
  const std::vector<char> active(sites.size(), 1);
  SiteLinearisation lin;
  lin.heading.assign(sites.size(), 1e-4);
  lin.pitch.assign(sites.size(), -5e-5);

  std::vector<std::size_t> all(nodes.size());
  for (std::size_t k = 0; k < nodes.size(); ++k) all[k] = k;
  const SmoothedSites grid = smooth_sites(
      m, all,
      [&](std::size_t k, MatX& F, MatX* Q, VecX* b) {
        F = m.select(transition_matrix(nodes[k].block));
        if (Q) *Q = m.select(process_noise(nodes[k].block, q));
        if (b) b->resize(0);
      },
      sites, active, lin, Vec3::Zero());

  const CompositeChain c = build_chain(m, nodes, sites, q);
  ASSERT_EQ(c.node.size(), 6u);  // node 0, four controls, the static span
  std::size_t folded = 0, most = 0;
  for (std::size_t t = 0; t < c.windows.size(); ++t) {
    folded += c.windows[t].size();
    most = std::max(most, c.windows[t].size());
    // Their own rows, or the rows of the states they reach where there are more windows:
    // pitch, its bias, its wander and the zero.
    EXPECT_EQ(static_cast<std::size_t>(c.W[t].rows()), std::min<std::size_t>(c.windows[t].size(), 4));
  }
  EXPECT_EQ(folded, 66u);
  EXPECT_GT(most, static_cast<std::size_t>(m.size()));  // one step's more than the states
  // The folded chain's steps: its transitions with their offsets.
  const SmoothedSites chain = smooth_sites(m, c.node, c.transition(), sites, active, lin, Vec3::Zero(), &c, true);

  ASSERT_EQ(chain.x.size(), c.node.size());
  for (std::size_t t = 0; t < c.node.size(); ++t) {
    const std::size_t k = c.node[t];
    for (int i = 0; i < m.size(); ++i) {
      const double si = std::sqrt(grid.P[k](i, i));
      EXPECT_NEAR(chain.x[t](i), grid.x[k](i), 1e-6 * si) << "step " << t << " state " << i;
      for (int j = 0; j < m.size(); ++j)
        EXPECT_NEAR(chain.P[t](i, j), grid.P[k](i, j), 1e-6 * si * std::sqrt(grid.P[k](j, j)))
            << "step " << t << " P(" << i << "," << j << ")";
    }
  }
  int windows = 0;
  for (std::size_t i = 0; i < sites.size(); ++i) {
    ASSERT_FALSE(std::isnan(grid.site_nis[i])) << i;
    ASSERT_FALSE(std::isnan(chain.site_nis[i])) << i;
    EXPECT_NEAR(chain.site_nis[i], grid.site_nis[i], 1e-6 * (1.0 + grid.site_nis[i])) << sites[i].label();
    EXPECT_EQ(chain.site_dof[i], grid.site_dof[i]);
    if (sites[i].kind == SiteKind::Control) {
      EXPECT_NEAR(chain.site_along_m[i], grid.site_along_m[i], 1e-9);
    }
    windows += sites[i].kind == SiteKind::MovingPitch;
  }
  EXPECT_EQ(windows, 66);

  // Without the windows' innovations (a leave-one-out): the same states, none for them.
  const SmoothedSites quick = smooth_sites(m, c.node, c.transition(), sites, active, lin, Vec3::Zero(), &c, false);
  for (std::size_t t = 0; t < c.node.size(); ++t) EXPECT_LT((quick.x[t] - chain.x[t]).norm(), 1e-15 + 1e-12 * chain.x[t].norm());
  for (std::size_t i = 0; i < sites.size(); ++i)
    if (sites[i].kind == SiteKind::MovingPitch) {
      EXPECT_TRUE(std::isnan(quick.site_nis[i]));
    }
}

}  // namespace
}  // namespace tmls::nav
