#pragma once
// Generic linear Kalman filter and Rauch-Tung-Striebel smoother (Han 2022 eq. 14-15,
// 30-31), on dynamic Eigen matrices. Model, step t:
//   x(t) = F x(t-1) + b + w,  w ~ N(0, Q)
//   z(t) = H x(t) + d + v,    v ~ N(0, R)
// Tested against tests/data/golden/rts-robot to 1e-7 (tests/nav/kalman_test.cpp).
#include <vector>

#include <Eigen/Dense>

namespace tmls::nav {

using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;

// Prediction (eq. 31): x = F x + b, P = F P F' + Q.
void kf_predict(VecX& x, MatX& P, const MatX& F, const MatX& Q);
void kf_predict(VecX& x, MatX& P, const MatX& F, const MatX& Q, const VecX& b);

// What one update saw: the innovation nu = z - H x - d, its covariance S and the
// normalised innovation squared nu' S^-1 nu (chi-square with rows(z) degrees of freedom).
struct Innovation {
  VecX nu;
  MatX S;
  double nis = 0.0;
};

// Update (eq. 30): K = P H' S^-1, x += K nu, P = (I - K H) P (Joseph form, symmetrised).
Innovation kf_update(VecX& x, MatX& P, const MatX& H, const VecX& z, const MatX& R);
Innovation kf_update(VecX& x, MatX& P, const MatX& H, const VecX& z, const MatX& R, const VecX& d);

// A chain of steps produced on demand (a long chain needs no stored matrices). Step 0
// starts from (x0, P0) without prediction; step t >= 1 predicts with transition(t)
// and updates when observation(t) gives rows.
class KalmanChain {
 public:
  virtual ~KalmanChain() = default;
  virtual std::size_t size() const = 0;
  // Transition into step t >= 1: x(t) = F x(t-1) + b + w, w ~ N(0, Q); b empty = none.
  virtual void transition(std::size_t t, MatX& F, MatX& Q, VecX& b) const = 0;
  // Observation at step t: z = H x + d + v, v ~ N(0, R); false when none (d empty = none).
  virtual bool observation(std::size_t t, MatX& H, VecX& z, MatX& R, VecX& d) const = 0;
  // What the update of step t saw (the forward innovation test).
  virtual void innovation(std::size_t /*t*/, const Innovation& /*in*/) {}
  // The predicted state of step t, before its update (x0, P0 at step 0).
  virtual void predicted(std::size_t /*t*/, const VecX& /*x*/, const MatX& /*P*/) {}
};

// What a pass keeps besides the smoothed states (for tests and diagnostics).
struct KalmanRecord {
  std::vector<VecX> x_pred, x_filt;
  std::vector<MatX> P_pred, P_filt;
  std::vector<Innovation> innovation;   // empty Innovation where no observation
};

struct KalmanSmoothed {
  std::vector<VecX> x;
  std::vector<MatX> P;
};

// The forward Kalman filter and the backward RTS pass (eq. 14-15, 30-31). The
// predicted and filtered values are freed as the backward pass consumes them unless
// `record` asks for them.
KalmanSmoothed kalman_rts(const VecX& x0, const MatX& P0, KalmanChain& chain, KalmanRecord* record = nullptr);

// The same over stored steps (the golden-test form).
struct KalmanStep {
  MatX F, Q;          // transition into this step (unused at step 0)
  VecX b;             // optional offset (size 0 = none)
  bool has_observation = false;
  MatX H, R;
  VecX z, d;          // d optional
};

struct KalmanPass {
  std::vector<VecX> x_pred, x_filt, x_smooth;
  std::vector<MatX> P_pred, P_filt, P_smooth;
  std::vector<Innovation> innovation;   // empty Innovation where no observation
};

KalmanPass run_kalman_rts(const VecX& x0, const MatX& P0, const std::vector<KalmanStep>& steps);

}  // namespace tmls::nav
