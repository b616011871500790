#include "tmls/nav/site_smoother.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

namespace tmls::nav {

std::size_t CompositeChain::step_of_node(std::size_t grid_node) const {
  return static_cast<std::size_t>(std::lower_bound(node.begin(), node.end(), grid_node) - node.begin());
}

CompositeChain build_chain(const FilterModel& m, const std::vector<Node>& nodes, const std::vector<Site>& sites,
                           const NoiseDensities& q) {
  std::set<std::size_t> with_sites;
  for (const Site& s : sites)
    if (s.filled) with_sites.insert(s.node);
  CompositeChain c;
  c.node.push_back(0);
  c.F.push_back(MatX::Identity(m.size(), m.size()));
  c.Q.push_back(MatX::Zero(m.size(), m.size()));
  MatX F = MatX::Identity(m.size(), m.size()), Q = MatX::Zero(m.size(), m.size());
  for (std::size_t k = 1; k < nodes.size(); ++k) {
    const MatX Fk = m.select(transition_matrix(nodes[k].block));
    const MatX Qk = m.select(process_noise(nodes[k].block, q));
    F = Fk * F;
    Q = Fk * Q * Fk.transpose() + Qk;
    if (with_sites.count(k)) {
      c.node.push_back(k);
      c.F.push_back(F);
      c.Q.push_back(0.5 * (Q + Q.transpose()));
      F.setIdentity();
      Q.setZero();
    }
  }
  return c;
}

namespace {

// The sites as observations of the scaled state, step by step.
class SiteChain : public KalmanChain {
 public:
  SiteChain(const FilterModel& m, const std::vector<std::size_t>& step_node, const TransitionFn& transition,
            const std::vector<Site>& sites, const std::vector<char>& active, const SiteLinearisation& lin,
            const Vec3& anchor, SmoothedSites& out)
      : m_(m), step_node_(step_node), transition_(transition), sites_(sites), lin_(lin), anchor_(anchor), out_(out),
        D_(m.prior_sigma), Dinv_(m.prior_sigma.cwiseInverse()) {
    for (std::size_t i = 0; i < sites.size(); ++i)
      if (sites[i].filled && active[i]) sites_at_[sites[i].node].push_back(i);
  }
  std::size_t size() const override { return step_node_.size(); }
  void transition(std::size_t t, MatX& F, MatX& Q, VecX& b) const override {
    MatX Fu, Qu;
    transition_(t, Fu, Qu);
    F = Dinv_.asDiagonal() * Fu * D_.asDiagonal();
    Q = Dinv_.asDiagonal() * Qu * Dinv_.asDiagonal();
    b.resize(0);
  }
  bool observation(std::size_t t, MatX& H, VecX& z, MatX& R, VecX& d) const override {
    used_.clear();
    rows_.clear();
    auto it = sites_at_.find(step_node_[t]);
    if (it == sites_at_.end()) return false;
    std::vector<MatX> Hs, Rs;
    std::vector<VecX> zs;
    int rows = 0;
    for (std::size_t i : it->second) {
      MatX Hi, Ri;
      VecX zi;
      site_rows(m_, sites_[i], anchor_, lin_.heading[i], lin_.pitch[i], Hi, zi, Ri);
      if (Hi.rows() == 0) continue;
      rows += static_cast<int>(Hi.rows());
      Hs.push_back(Hi * D_.asDiagonal());
      zs.push_back(zi);
      Rs.push_back(Ri);
      used_.push_back(i);
      rows_.push_back(static_cast<int>(Hi.rows()));
    }
    if (rows == 0) return false;
    const int n = m_.size();
    H = MatX::Zero(rows, n);
    R = MatX::Zero(rows, rows);
    z = VecX::Zero(rows);
    d.resize(0);
    int r = 0;
    for (std::size_t k = 0; k < Hs.size(); ++k) {
      const int h = rows_[k];
      H.block(r, 0, h, n) = Hs[k];
      z.segment(r, h) = zs[k];
      R.block(r, r, h, h) = Rs[k];
      r += h;
    }
    return true;
  }
  void innovation(std::size_t /*t*/, const Innovation& in) override {
    // Forward innovation test per site: its rows of nu and S.
    int r = 0;
    for (std::size_t k = 0; k < used_.size(); ++k) {
      const int h = rows_[k];
      const VecX nu = in.nu.segment(r, h);
      const MatX S = in.S.block(r, r, h, h);
      out_.site_nis[used_[k]] = nu.dot(S.ldlt().solve(nu));
      out_.site_dof[used_[k]] = h;
      // Along the track: the rows are the model's E/N/U axes in that order.
      const Site& site = sites_[used_[k]];
      if (site.is_position()) {
        Vec3 mask;
        m_.position_rows(&mask);
        const Vec3 forward(std::sin(site.attitude_dr.heading), std::cos(site.attitude_dr.heading), 0.0);
        VecX f(h);
        int row = 0;
        for (int a = 0; a < 3 && row < h; ++a)
          if (mask(a) != 0.0) f(row++) = forward(a);
        if (row == h && f.norm() > 0.5) {
          out_.site_along_m[used_[k]] = f.dot(nu);
          out_.site_along_sigma_m[used_[k]] = std::sqrt(std::max(f.dot(S * f), 0.0));
        }
      }
      r += h;
    }
  }

 private:
  const FilterModel& m_;
  const std::vector<std::size_t>& step_node_;
  const TransitionFn& transition_;
  const std::vector<Site>& sites_;
  const SiteLinearisation& lin_;
  Vec3 anchor_;
  SmoothedSites& out_;
  VecX D_, Dinv_;
  std::map<std::size_t, std::vector<std::size_t>> sites_at_;
  mutable std::vector<std::size_t> used_;   // sites of the last observation()
  mutable std::vector<int> rows_;
};

}  // namespace

SmoothedSites smooth_sites(const FilterModel& m, const std::vector<std::size_t>& step_node, const TransitionFn& transition,
                           const std::vector<Site>& sites, const std::vector<char>& active, const SiteLinearisation& lin,
                           const Vec3& anchor) {
  SmoothedSites out;
  out.site_nis.assign(sites.size(), std::numeric_limits<double>::quiet_NaN());
  out.site_dof.assign(sites.size(), 0);
  out.site_along_m.assign(sites.size(), std::numeric_limits<double>::quiet_NaN());
  out.site_along_sigma_m.assign(sites.size(), std::numeric_limits<double>::quiet_NaN());
  SiteChain chain(m, step_node, transition, sites, active, lin, anchor, out);
  const int n = m.size();
  KalmanSmoothed sm = kalman_rts(VecX::Zero(n), MatX::Identity(n, n), chain);
  const VecX& D = m.prior_sigma;
  out.x.resize(sm.x.size());
  out.P.resize(sm.P.size());
  for (std::size_t t = 0; t < sm.x.size(); ++t) {
    out.x[t] = D.asDiagonal() * sm.x[t];
    sm.x[t] = VecX();
    out.P[t] = D.asDiagonal() * sm.P[t] * D.asDiagonal();
    sm.P[t] = MatX();
  }
  return out;
}

double residual_statistic(const FilterModel& m, const Site& s, const Vec3& anchor, double heading_lin, double pitch_lin,
                          const VecX& x, const MatX& P, int* dof, Vec3* residual) {
  MatX H, R;
  VecX z;
  site_rows(m, s, anchor, heading_lin, pitch_lin, H, z, R);
  if (dof) *dof = static_cast<int>(H.rows());
  if (H.rows() == 0) return 0.0;
  const VecX nu = z - H * x;
  const MatX S = H * P * H.transpose() + R;
  if (residual) {
    Vec3 mask;
    m.position_rows(&mask);
    int r = 0;
    for (int a = 0; a < 3; ++a)
      if (mask(a) != 0.0) (*residual)(a) = nu(r++);
  }
  return nu.dot(S.ldlt().solve(nu));
}

}  // namespace tmls::nav
