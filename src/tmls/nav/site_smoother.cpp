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

TransitionFn CompositeChain::transition() const {
  return [this](std::size_t t, MatX& F_t, MatX* Q_t, VecX* b_t) {
    F_t = F[t];
    if (Q_t) *Q_t = Q[t];
    if (b_t) *b_t = b[t];
  };
}

namespace {

// The observation row of a window of steady travel in model m (empty: not observed).
bool window_row(const FilterModel& m, const Site& s, Eigen::RowVectorXd& h, double& z, double& r2) {
  MatX H, R;
  VecX zv;
  site_rows(m, s, Vec3::Zero(), 0.0, 0.0, H, zv, R);  // a pitch row: no anchor, no linearisation
  if (H.rows() != 1) return false;
  h = H.row(0);
  z = zv(0);
  r2 = R(0, 0);
  return true;
}

}  // namespace

CompositeChain build_chain(const FilterModel& m, const std::vector<Node>& nodes, const std::vector<Site>& sites,
                           const NoiseDensities& q) {
  const int n = m.size();
  std::set<std::size_t> with_sites;
  std::map<std::size_t, std::vector<std::size_t>> windows_at;
  CompositeChain c;
  c.folded.assign(sites.size(), 0);
  for (std::size_t i = 0; i < sites.size(); ++i) {
    const Site& s = sites[i];
    if (!s.filled) continue;
    if (s.kind == SiteKind::MovingPitch) {
      Eigen::RowVectorXd h;
      double z = 0.0, r2 = 0.0;
      if (window_row(m, s, h, z, r2)) {
        windows_at[s.node].push_back(i);
        c.folded[i] = 1;
      }
      continue;
    }
    with_sites.insert(s.node);
  }
  c.node.push_back(0);
  c.F.push_back(MatX::Identity(n, n));
  c.Q.push_back(MatX::Zero(n, n));
  c.b.emplace_back();
  c.windows.emplace_back();
  // The filter of the segment from the last step's state x_a, given the windows so far:
  // x = A x_a + cv, covariance P (docs/estimator.md section 5, eq. 5.1).
  MatX A = MatX::Identity(n, n), P = MatX::Zero(n, n);
  VecX cv = VecX::Zero(n);
  bool windows_in_segment = false;
  const auto fold = [&](std::size_t k) {
    const auto it = windows_at.find(k);
    if (it == windows_at.end()) return;
    for (std::size_t i : it->second) {
      Eigen::RowVectorXd h;
      double z = 0.0, r2 = 0.0;
      window_row(m, sites[i], h, z, r2);
      FoldedWindow fw;
      fw.site = i;
      fw.y = z - h.dot(cv);
      fw.M = (h * A).transpose();
      const VecX Ph = P * h.transpose();
      fw.S = h.dot(Ph) + r2;
      const VecX K = Ph / fw.S;
      cv += K * fw.y;
      A -= K * fw.M.transpose();
      P -= K * Ph.transpose();
      P = 0.5 * (P + P.transpose());
      c.windows.back().push_back(std::move(fw));
      windows_in_segment = true;
    }
  };
  fold(0);
  for (std::size_t k = 1; k < nodes.size(); ++k) {
    const MatX Fk = m.select(transition_matrix(nodes[k].block));
    const MatX Qk = m.select(process_noise(nodes[k].block, q));
    A = Fk * A;
    P = Fk * P * Fk.transpose() + Qk;
    if (windows_in_segment) cv = Fk * cv;
    if (with_sites.count(k)) {
      c.node.push_back(k);
      c.F.push_back(A);
      c.Q.push_back(0.5 * (P + P.transpose()));
      c.b.push_back(windows_in_segment ? cv : VecX());
      c.windows.emplace_back();
      A.setIdentity();
      P.setZero();
      cv.setZero();
      windows_in_segment = false;
    }
    fold(k);
  }
  // Each step's windows in one block: the QR factor of their whitened rows over the
  // states they reach (pitch, its bias, its wander, the zero; the other columns are
  // zero). The part of their residual no state explains is left out: it does not depend
  // on the state.
  for (const std::vector<FoldedWindow>& ws : c.windows) {
    const auto rows = static_cast<Eigen::Index>(ws.size());
    MatX Wm(rows, n);
    VecX wv(rows);
    for (Eigen::Index r = 0; r < rows; ++r) {
      const double s = 1.0 / std::sqrt(ws[static_cast<std::size_t>(r)].S);
      Wm.row(r) = s * ws[static_cast<std::size_t>(r)].M.transpose();
      wv(r) = s * ws[static_cast<std::size_t>(r)].y;
    }
    std::vector<Eigen::Index> reached;
    for (Eigen::Index j = 0; j < n; ++j)
      if (Wm.col(j).squaredNorm() > 0.0) reached.push_back(j);
    const auto k = static_cast<Eigen::Index>(reached.size());
    if (rows <= k) {
      c.W.push_back(std::move(Wm));
      c.w.push_back(std::move(wv));
      continue;
    }
    MatX Wr(rows, k);
    for (Eigen::Index j = 0; j < k; ++j) Wr.col(j) = Wm.col(reached[static_cast<std::size_t>(j)]);
    const Eigen::HouseholderQR<MatX> qr(Wr);
    const MatX R = qr.matrixQR().topRows(k).triangularView<Eigen::Upper>();
    MatX W = MatX::Zero(k, n);
    for (Eigen::Index j = 0; j < k; ++j) W.col(reached[static_cast<std::size_t>(j)]) = R.col(j);
    c.W.push_back(std::move(W));
    c.w.push_back((qr.householderQ().transpose() * wv).head(k));
  }
  return c;
}

namespace {

// The sites as observations of the scaled state, step by step.
class SiteChain : public KalmanChain {
 public:
  SiteChain(const FilterModel& m, const std::vector<std::size_t>& step_node, const TransitionFn& transition,
            const std::vector<Site>& sites, const std::vector<char>& active, const SiteLinearisation& lin,
            const Vec3& anchor, const CompositeChain* folded, bool window_nis, SmoothedSites& out)
      : m_(m), step_node_(step_node), transition_(transition), sites_(sites), lin_(lin), anchor_(anchor),
        folded_(folded), window_nis_(window_nis), out_(out), D_(m.prior_sigma), Dinv_(m.prior_sigma.cwiseInverse()) {
    for (std::size_t i = 0; i < sites.size(); ++i)
      if (sites[i].filled && active[i] && !(folded && folded->folded[i])) sites_at_[sites[i].node].push_back(i);
  }
  std::size_t size() const override { return step_node_.size(); }
  void transition(std::size_t t, MatX& F, MatX& Q, VecX& b) const override {
    MatX Fu, Qu;
    transition_(t, Fu, &Qu, &b);
    F = Dinv_.asDiagonal() * Fu * D_.asDiagonal();
    Q = Dinv_.asDiagonal() * Qu * Dinv_.asDiagonal();
    if (b.size() > 0) b = Dinv_.cwiseProduct(b);
  }
  // The forward innovations of the windows folded into step t, in their order after the
  // step's own sites: from the predicted state, the sites' update, then one window at a time.
  void predicted(std::size_t t, const VecX& x_pred, const MatX& P_pred) override {
    if (!folded_ || !window_nis_ || folded_->windows[t].empty()) return;
    VecX x = x_pred;
    MatX P = P_pred;
    MatX H, R;
    VecX z;
    if (own_rows(t, H, z, R)) kf_update(x, P, H, z, R);
    for (const FoldedWindow& fw : folded_->windows[t]) {
      const VecX h = D_.cwiseProduct(fw.M);  // the row in the scaled state
      const VecX Ph = P * h;
      const double S = h.dot(Ph) + fw.S;
      const double nu = fw.y - h.dot(x);
      out_.site_nis[fw.site] = nu * nu / S;
      out_.site_dof[fw.site] = 1;
      x += Ph * (nu / S);
      P -= Ph * Ph.transpose() / S;
    }
  }
  bool observation(std::size_t t, MatX& H, VecX& z, MatX& R, VecX& d) const override {
    d.resize(0);
    const bool own = own_rows(t, H, z, R);
    if (!folded_ || folded_->W[t].rows() == 0) return own;
    // The folded windows' block after the sites' rows (unit noise).
    const MatX& W = folded_->W[t];
    const int n = m_.size(), r0 = own ? static_cast<int>(H.rows()) : 0, k = static_cast<int>(W.rows());
    MatX H2 = MatX::Zero(r0 + k, n), R2 = MatX::Zero(r0 + k, r0 + k);
    VecX z2(r0 + k);
    if (own) {
      H2.topRows(r0) = H;
      R2.topLeftCorner(r0, r0) = R;
      z2.head(r0) = z;
    }
    H2.bottomRows(k) = W * D_.asDiagonal();
    R2.bottomRightCorner(k, k).setIdentity();
    z2.tail(k) = folded_->w[t];
    H = std::move(H2);
    R = std::move(R2);
    z = std::move(z2);
    return true;
  }
  // The rows of the sites at step t (not the folded windows), scaled state.
  bool own_rows(std::size_t t, MatX& H, VecX& z, MatX& R) const {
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
    // Forward innovation test per site: its rows of nu and S (the folded windows' rows
    // come after them).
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
  const CompositeChain* folded_;
  bool window_nis_;
  SmoothedSites& out_;
  VecX D_, Dinv_;
  std::map<std::size_t, std::vector<std::size_t>> sites_at_;
  mutable std::vector<std::size_t> used_;   // sites of the last observation()
  mutable std::vector<int> rows_;
};

}  // namespace

SmoothedSites smooth_sites(const FilterModel& m, const std::vector<std::size_t>& step_node, const TransitionFn& transition,
                           const std::vector<Site>& sites, const std::vector<char>& active, const SiteLinearisation& lin,
                           const Vec3& anchor, const CompositeChain* folded, bool window_nis) {
  SmoothedSites out;
  out.site_nis.assign(sites.size(), std::numeric_limits<double>::quiet_NaN());
  out.site_dof.assign(sites.size(), 0);
  out.site_along_m.assign(sites.size(), std::numeric_limits<double>::quiet_NaN());
  out.site_along_sigma_m.assign(sites.size(), std::numeric_limits<double>::quiet_NaN());
  SiteChain chain(m, step_node, transition, sites, active, lin, anchor, folded, window_nis, out);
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
                          const VecX& x, const MatX& P, int* dof, Vec3* residual, Mat3* information) {
  MatX H, R;
  VecX z;
  site_rows(m, s, anchor, heading_lin, pitch_lin, H, z, R);
  if (dof) *dof = static_cast<int>(H.rows());
  if (H.rows() == 0) return 0.0;
  const VecX nu = z - H * x;
  const MatX S = H * P * H.transpose() + R;
  const auto S_ldlt = S.ldlt();
  if (residual || information) {
    Vec3 mask;
    m.position_rows(&mask);
    int axis[3], r = 0;
    for (int a = 0; a < 3; ++a)
      if (mask(a) != 0.0) axis[r++] = a;
    if (residual)
      for (int k = 0; k < r; ++k) (*residual)(axis[k]) = nu(k);
    if (information) {
      const MatX W = S_ldlt.solve(MatX::Identity(S.rows(), S.cols()));
      for (int k = 0; k < r; ++k)
        for (int l = 0; l < r; ++l) (*information)(axis[k], axis[l]) += W(k, l);
    }
  }
  return nu.dot(S_ldlt.solve(nu));
}

}  // namespace tmls::nav
