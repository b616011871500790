#include "tmls/nav/kalman.hpp"

namespace tmls::nav {

void kf_predict(VecX& x, MatX& P, const MatX& F, const MatX& Q) {
  x = F * x;
  P = F * P * F.transpose() + Q;
}

void kf_predict(VecX& x, MatX& P, const MatX& F, const MatX& Q, const VecX& b) {
  kf_predict(x, P, F, Q);
  if (b.size() > 0) x += b;
}

Innovation kf_update(VecX& x, MatX& P, const MatX& H, const VecX& z, const MatX& R, const VecX& d) {
  Innovation in;
  in.nu = z - H * x;
  if (d.size() > 0) in.nu -= d;
  const MatX PHt = P * H.transpose();
  in.S = H * PHt + R;
  const Eigen::LDLT<MatX> S_ldlt(in.S);
  const MatX K = S_ldlt.solve(PHt.transpose()).transpose();  // P H' S^-1
  in.nis = in.nu.dot(S_ldlt.solve(in.nu));
  x += K * in.nu;
  // Joseph form: stays symmetric positive definite with the badly scaled states.
  const MatX IKH = MatX::Identity(P.rows(), P.cols()) - K * H;
  P = IKH * P * IKH.transpose() + K * R * K.transpose();
  P = 0.5 * (P + P.transpose());
  return in;
}

Innovation kf_update(VecX& x, MatX& P, const MatX& H, const VecX& z, const MatX& R) {
  return kf_update(x, P, H, z, R, VecX());
}

namespace {

// The prediction into t + 1 formed again from the filtered state at t (eq. 14, as
// kf_predict), and the RTS step at t (eq. 15) with it. F P_f is formed once, for the
// predicted covariance (F P_f) F' + Q and for the gain J' = P⁻⁻¹ F P_f; the doubles
// may differ from kf_predict's in the last bit (Eigen sums F P inside F P F' in
// another order at some sizes).
void predict_and_smooth(const VecX& x_filt, const MatX& P_filt, const MatX& F, const MatX& Q, const VecX& b,
                        const VecX& x_smooth_next, const MatX& P_smooth_next, VecX& x_smooth, MatX& P_smooth) {
  const MatX FP = F * P_filt;
  const MatX P_pred_next = FP * F.transpose() + Q;
  VecX x_pred_next = F * x_filt;
  if (b.size() > 0) x_pred_next += b;
  const MatX J = P_pred_next.ldlt().solve(FP).transpose();
  x_smooth = x_filt + J * (x_smooth_next - x_pred_next);
  P_smooth = P_filt + J * (P_smooth_next - P_pred_next) * J.transpose();
  P_smooth = 0.5 * (P_smooth + P_smooth.transpose());
}

}  // namespace

KalmanSmoothed kalman_rts(const VecX& x0, const MatX& P0, KalmanChain& chain, KalmanRecord* record) {
  const std::size_t n = chain.size();
  KalmanSmoothed out;
  if (n == 0) return out;
  // Only the filtered states are kept for the backward pass: each predicted one is
  // formed again from them there (predict_and_smooth), which halves what a long chain
  // holds (a 15-state chain of 40 k steps: 73 MB less).
  std::vector<VecX> x_filt(n);
  std::vector<MatX> P_filt(n);
  if (record) {
    record->innovation.assign(n, Innovation{});
    record->x_pred.assign(n, VecX());
    record->P_pred.assign(n, MatX());
  }
  VecX x = x0;
  MatX P = P0;
  MatX F, Q, H, R;
  VecX b, z, d;
  for (std::size_t t = 0; t < n; ++t) {
    if (t > 0) {
      chain.transition(t, F, Q, b);
      kf_predict(x, P, F, Q, b);
    }
    if (record) {
      record->x_pred[t] = x;
      record->P_pred[t] = P;
    }
    chain.predicted(t, x, P);
    if (chain.observation(t, H, z, R, d) && H.rows() > 0) {
      const Innovation in = kf_update(x, P, H, z, R, d);
      chain.innovation(t, in);
      if (record) record->innovation[t] = in;
    }
    x_filt[t] = x;
    P_filt[t] = P;
  }
  if (record) {
    record->x_filt = x_filt;
    record->P_filt = P_filt;
  }
  // Backward pass in place: x_filt, P_filt become the smoothed values. At step t,
  // x_filt[t] and P_filt[t] are still the filtered ones, from which the prediction
  // into t + 1 is formed again (docs/estimator.md §5).
  for (std::size_t t = n - 1; t-- > 0;) {
    chain.transition(t + 1, F, Q, b);
    VecX xs;
    MatX Ps;
    predict_and_smooth(x_filt[t], P_filt[t], F, Q, b, x_filt[t + 1], P_filt[t + 1], xs, Ps);
    x_filt[t] = std::move(xs);
    P_filt[t] = std::move(Ps);
  }
  out.x = std::move(x_filt);
  out.P = std::move(P_filt);
  return out;
}

namespace {

// Stored steps as a chain.
class StoredChain : public KalmanChain {
 public:
  explicit StoredChain(const std::vector<KalmanStep>& steps) : steps_(steps) {}
  std::size_t size() const override { return steps_.size(); }
  void transition(std::size_t t, MatX& F, MatX& Q, VecX& b) const override {
    F = steps_[t].F;
    Q = steps_[t].Q;
    b = steps_[t].b;
  }
  bool observation(std::size_t t, MatX& H, VecX& z, MatX& R, VecX& d) const override {
    const KalmanStep& s = steps_[t];
    if (!s.has_observation) return false;
    H = s.H;
    z = s.z;
    R = s.R;
    d = s.d;
    return true;
  }

 private:
  const std::vector<KalmanStep>& steps_;
};

}  // namespace

KalmanPass run_kalman_rts(const VecX& x0, const MatX& P0, const std::vector<KalmanStep>& steps) {
  StoredChain chain(steps);
  KalmanRecord rec;
  KalmanSmoothed sm = kalman_rts(x0, P0, chain, &rec);
  KalmanPass pass;
  pass.x_pred = std::move(rec.x_pred);
  pass.P_pred = std::move(rec.P_pred);
  pass.x_filt = std::move(rec.x_filt);
  pass.P_filt = std::move(rec.P_filt);
  pass.innovation = std::move(rec.innovation);
  pass.x_smooth = std::move(sm.x);
  pass.P_smooth = std::move(sm.P);
  return pass;
}

}  // namespace tmls::nav
