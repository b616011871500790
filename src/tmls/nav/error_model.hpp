#pragma once
// Error states of the dead reckoning and their linear dynamics (docs/estimator.md).
//
// Error = dead reckoning minus truth. With the measured body heading h_m = h + dh,
// pitch p_m = p + dp, wheel step ds_w,m = ds_w / (1 + k) (true wheel step = (1 + k)
// ds_w,m, Han 2022 eq. 7) and the declared wheel lever arm y_m = y + dy (SPEC 2:
// track-centre step ds = ds_w + theta_z y, theta_z the body's rotation about its up
// axis over the step, = -d(heading) on the level), one trapezoid step of the dead
// reckoning (dead_reckoning.hpp) has the error, to first order,
//
//   dr(j) = dr(j-1) + 1/2 * [ (-k ds_w + theta_z dy) (f(j-1) + f(j))
//                             + ds (g(j-1) dh(j-1) + g(j) dh(j) + q(j-1) dp(j-1) + q(j) dp(j)) ]
//
// with f = (sin h cos p, cos h cos p, sin p) the forward axis (SPEC 1),
// g = df/dh = (cos h cos p, -sin h cos p, 0), q = df/dp = (-sin h sin p, -cos h sin p, cos p).
// Attitude errors are driven by time (they come from the gyros):
//   d(dh)/dt = -b_z + s_h dh_m/dt      (a z-gyro bias b_z about body up turns the
//                                       clockwise heading back; s_h: heading scale factor)
//   d(dp)/dt = -b_y                    (a y-gyro bias about body left lowers the nose)
// and the odometer scale k is driven by distance; the lever-arm error dy is constant.
//
// Crab: in a curve the trolley's body is not tangent to the track; its heading exceeds
// the direction of travel by gamma = c kappa (kappa = d(heading)/ds, c in metres, the
// crab per curvature). The dead reckoning integrates along the body's x axis, so a step
// gains the error g gamma ds = g c d(heading): with the trapezoid,
//
//   dr(j) += 1/2 (g(j-1) + g(j)) (h(j) - h(j-1)) c .
//
// Wander (first-order Gauss-Markov, beyond bias and random walk): the INS heading and
// pitch errors gain w_h, w_p with correlation time T_w, and the crab gains w_c with
// correlation distance D_c. Over a block from node a,
//
//   w_h(t) = w_h(a) exp(-(t - t_a) / T_w),   w_c(s) = w_c(a) exp(-(s - s_a) / D_c),
//
// and they enter the steps as dh (w_h, w_c: direction g) and dp (w_p: direction q) do.
//
// Between two nodes a, b the transition is composed exactly from the per-epoch steps
// (BlockIntegrator).
#include <Eigen/Dense>

#include "tmls/core/rotation.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/nav/dead_reckoning.hpp"

namespace tmls::nav {

// The full error state; each filter carries a subset (ErrorLayout).
enum class ErrorState : int {
  east = 0,        // m
  north,           // m
  up,              // m
  odometer_scale,  // true step = (1 + k) * measured step
  heading,         // rad, measured - true
  gyro_z_bias,     // rad/s, about body up
  heading_scale,   // heading error per heading change
  pitch,           // rad, measured - true
  gyro_y_bias,     // rad/s, about body left
  lever_arm_y,     // m, declared - true y of odometer_lever_arm_m
  crab,            // m, crab per curvature: body heading - direction of travel = crab * curvature
  heading_wander,  // rad, Gauss-Markov part of the heading error (in time)
  pitch_wander,    // rad, Gauss-Markov part of the pitch error (in time)
  crab_wander,     // rad, Gauss-Markov part of the crab (in distance)
  inclinometer_zero,  // rad, declared - true pitch zero of the inclinometer (a constant, docs/estimator.md 16)
  count
};
constexpr int kErrorStates = static_cast<int>(ErrorState::count);
constexpr int idx(ErrorState s) { return static_cast<int>(s); }

using MatE = Eigen::Matrix<double, kErrorStates, kErrorStates>;
using VecE = Eigen::Matrix<double, kErrorStates, 1>;

// The paper's decoupled filters (Han 2022 eq. 24): state indices of each.
enum class Horizontal : int { dN = 0, dE, scale, heading, gyro_z, count };
enum class Vertical : int { dH = 0, pitch, gyro_y, count };
// The default joint filter: the full error state in ErrorState order.
enum class Joint : int { dE = 0, dN, dU, scale, heading, gyro_z, heading_scale, pitch, gyro_y, count };
// ... and with the odometer lever arm and the crab where the curves make them observable.

// Partial derivatives of a block of dead-reckoning steps from node a to the current
// epoch, with respect to the error states at a (Jacobians named output-wrt-input).
struct BlockSums {
  double duration_s = 0.0;          // t - t_a
  double distance_abs_m = 0.0;      // sum |ds| (drives the odometer-scale random walk)
  double heading_change_rad = 0.0;  // unwrapped h_m(t) - h_m(t_a)
  Vec3 J_pos_scale = Vec3::Zero();
  Vec3 J_pos_heading = Vec3::Zero();
  Vec3 J_pos_gyro_z = Vec3::Zero();
  Vec3 J_pos_heading_scale = Vec3::Zero();
  Vec3 J_pos_pitch = Vec3::Zero();
  Vec3 J_pos_gyro_y = Vec3::Zero();
  Vec3 J_pos_lever_arm_y = Vec3::Zero();
  Vec3 J_pos_crab = Vec3::Zero();
  Vec3 J_pos_heading_wander = Vec3::Zero();
  Vec3 J_pos_pitch_wander = Vec3::Zero();
  Vec3 J_pos_crab_wander = Vec3::Zero();
  double attitude_wander_decay = 1.0;  // exp(-T / T_w)
  double crab_wander_decay = 1.0;      // exp(-S / D_c)
  // A heading step at the block's last epoch (rad^2): the heading error re-opened by
  // this variance there, a new heading error from that epoch on (docs/estimator.md 13).
  double heading_step_variance_rad2 = 0.0;
};

// Continuous noise densities and wander models (docs/estimator.md, from survey.toml [sensors]).
struct NoiseDensities {
  double heading_rad2_per_s = 0.0;     // angle random walk^2
  double pitch_rad2_per_s = 0.0;       // angle random walk^2
  double gyro_bias_rad2_per_s3 = 0.0;  // bias random walk
  double odometer_scale_per_m = 0.0;   // scale random walk per metre travelled
  double along_track_m2_per_m = 0.0;   // along-track position random walk (wheel slip) per metre travelled
  double attitude_wander_rad2 = 0.0;   // steady variance of w_h and w_p
  double attitude_wander_correlation_s = 60.0;  // T_w
  double crab_wander_rad2 = 0.0;       // steady variance of w_c
  double crab_wander_correlation_m = 20.0;      // D_c
};

class BlockIntegrator {
 public:
  // The wander correlations of q shape the wander columns; the densities are not used.
  explicit BlockIntegrator(const NoiseDensities& q = {});
  void reset(const DeadReckoningEpoch& node);
  // One trapezoid step prev -> cur (cur follows prev in the stream).
  void step(const DeadReckoningEpoch& prev, const DeadReckoningEpoch& cur);
  const BlockSums& sums() const { return sums_; }

 private:
  // exp(-x / L) along the block, multiplied up step by step (one exp per new step size).
  struct Decay {
    double inv_length = 0.0;  // 1 / L; 0: no decay
    double value = 1.0;       // at the previous epoch
    double last_step = -1.0, last_factor = 1.0;
    double advance(double step);  // the value one step on
  };
  double t_a_ = 0.0, heading_a_ = 0.0;
  Decay attitude_decay_, crab_decay_;
  BlockSums sums_;
};

// df/dheading and df/dpitch of the forward axis (SPEC 1).
Vec3 J_forward_heading(const Attitude& a);
Vec3 J_forward_pitch(const Attitude& a);

// Transition of the full error state over a block: x(b) = Phi x(a).
MatE transition_matrix(const BlockSums& s);
// The same applied to a vector without forming Phi.
VecE propagate_mean(const BlockSums& s, const VecE& x_a);

// Discrete process noise of a block (leading terms in its length, docs/estimator.md),
// plus the heading step's variance on the heading error at the block's end.
MatE process_noise(const BlockSums& s, const NoiseDensities& q);

// Observation Jacobians of R_nav_body(h, p, r) * v with respect to heading and pitch.
Vec3 J_rotated_heading(const Attitude& a, const Vec3& v_body);
Vec3 J_rotated_pitch(const Attitude& a, const Vec3& v_body);

}  // namespace tmls::nav
