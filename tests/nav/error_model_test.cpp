// Every F, Q and H of the error model against numerical differentiation of the model
// it linearises (STYLE 5), and the paper's eq. 26/27 in SPEC's conventions.
#include "tmls/nav/error_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "tmls/core/angles.hpp"
#include "tmls/nav/synthetic.hpp"

namespace tmls::nav {
namespace {

using E = ErrorState;

// A wheel on the left rail (SPEC 2), so that the lever-arm terms are exercised.
const Vec3 kWheel(0.3, 0.75, 0.02);

std::vector<DeadReckoningEpoch> epochs(const SyntheticSurvey& s, std::size_t first, std::size_t last) {
  std::vector<DeadReckoningEpoch> out;
  DeadReckoningStream dr(s.data.imu, s.data.odometer, Mat3::Identity(), 1.0, kWheel);
  while (dr.next())
    if (dr.current().index >= first && dr.current().index <= last) out.push_back(dr.current());
  return out;
}

Vec3 forward(double h, double p) { return Vec3(std::sin(h) * std::cos(p), std::cos(h) * std::cos(p), std::sin(p)); }

// The nonlinear model: the truth implied by the measured epochs and the error state
// x at the first epoch, integrated with the dead reckoning's trapezoid; returns the
// error state at the last epoch (dead reckoning - truth).
// Wander correlations of the test (time, distance).
constexpr double kWanderT = 30.0, kWanderD = 20.0;
NoiseDensities wander_correlations() {
  NoiseDensities q;
  q.attitude_wander_correlation_s = kWanderT;
  q.crab_wander_correlation_m = kWanderD;
  return q;
}

VecE error_at_end(const std::vector<DeadReckoningEpoch>& ep, const VecE& x) {
  const DeadReckoningEpoch& a = ep.front();
  auto phi = [&](const DeadReckoningEpoch& e) { return std::exp(-(e.time_s - a.time_s) / kWanderT); };
  auto heading_err = [&](const DeadReckoningEpoch& e) {
    return x(idx(E::heading)) - x(idx(E::gyro_z_bias)) * (e.time_s - a.time_s) +
           x(idx(E::heading_scale)) * (e.heading_unwrapped - a.heading_unwrapped) + x(idx(E::heading_wander)) * phi(e);
  };
  auto pitch_err = [&](const DeadReckoningEpoch& e) {
    return x(idx(E::pitch)) - x(idx(E::gyro_y_bias)) * (e.time_s - a.time_s) + x(idx(E::pitch_wander)) * phi(e);
  };
  // The direction of travel: the true body heading less the crab, c * d(heading)/ds of
  // the step plus the wander w_c exp(-S / D_c) at S metres from a (error_model.hpp).
  auto f_true = [&](const DeadReckoningEpoch& e, double crab_rad, double S) {
    const double gamma = crab_rad + x(idx(E::crab_wander)) * std::exp(-S / kWanderD);
    return forward(e.attitude.heading - heading_err(e) - gamma, e.attitude.pitch - pitch_err(e));
  };
  // The true track-centre step from the wheel's (SPEC 2): the true wheel step
  // (1 + k) ds_w, less the true lever arm's rotation, y_true = y_declared - dy. The
  // rotation vector is taken from the epochs' body attitudes, independently of the stream.
  auto true_step = [&](const DeadReckoningEpoch& p, const DeadReckoningEpoch& c) {
    const Mat3 dR = R_nav_from_attitude(p.attitude).transpose() * R_nav_from_attitude(c.attitude);
    const Eigen::AngleAxisd aa(dR);
    const Vec3 theta = aa.angle() * aa.axis();
    const Vec3 lever_true = kWheel - Vec3(0.0, x(idx(E::lever_arm_y)), 0.0);
    return (1.0 + x(idx(E::odometer_scale))) * c.wheel_step_m - theta.cross(lever_true).x();
  };
  Vec3 r_true = a.position_nav - x.head<3>();
  double S = 0.0;
  for (std::size_t j = 1; j < ep.size(); ++j) {
    const double ds = ep[j].step_m;
    const double crab =
        ds != 0.0 ? x(idx(E::crab)) * (ep[j].heading_unwrapped - ep[j - 1].heading_unwrapped) / ds : 0.0;
    const double S1 = S + std::abs(ds);
    r_true += 0.5 * true_step(ep[j - 1], ep[j]) * (f_true(ep[j - 1], crab, S) + f_true(ep[j], crab, S1));
    S = S1;
  }
  VecE out = x;
  out.head<3>() = ep.back().position_nav - r_true;
  out(idx(E::heading_wander)) = x(idx(E::heading_wander)) * phi(ep.back());
  out(idx(E::pitch_wander)) = x(idx(E::pitch_wander)) * phi(ep.back());
  out(idx(E::crab_wander)) = x(idx(E::crab_wander)) * std::exp(-S / kWanderD);
  // The bias-driven parts alone: the wander is a state of its own.
  out(idx(E::heading)) = heading_err(ep.back()) - out(idx(E::heading_wander));
  out(idx(E::pitch)) = pitch_err(ep.back()) - out(idx(E::pitch_wander));
  return out;
}

SyntheticSurvey survey_on_arc() {
  SyntheticOptions o;
  o.grade = 0.03;
  o.arc_curvature_per_m = 1.0 / 300.0;
  return make_synthetic_survey(o);
}

TEST(ErrorModel, TransitionMatchesNumericalDifferentiationOfTheDeadReckoning) {
  const SyntheticSurvey s = survey_on_arc();
  // 20 s of motion on the arc (epochs at 200 Hz), and a block across its start.
  for (auto [first, last] : {std::pair<std::size_t, std::size_t>{18000, 22000}, {14000, 17000}}) {
    const auto ep = epochs(s, first, last);
    BlockIntegrator block(wander_correlations());
    block.reset(ep.front());
    for (std::size_t j = 1; j < ep.size(); ++j) block.step(ep[j - 1], ep[j]);
    const MatE F = transition_matrix(block.sums());
    // Steps large enough that rounding over 4000 epochs stays below 1e-9 relative;
    // central differences cancel the second-order terms.
    const VecE steps =
        (VecE() << 1e-3, 1e-3, 1e-3, 1e-4, 1e-4, 1e-6, 1e-4, 1e-4, 1e-6, 1e-3, 1e-2, 1e-4, 1e-4, 1e-4, 1e-4).finished();
    for (int c = 0; c < kErrorStates; ++c) {
      VecE xp = VecE::Zero(), xm = VecE::Zero();
      xp(c) = steps(c);
      xm(c) = -steps(c);
      const VecE col = (error_at_end(ep, xp) - error_at_end(ep, xm)) / (2.0 * steps(c));
      for (int r = 0; r < kErrorStates; ++r)
        EXPECT_NEAR(F(r, c), col(r), 1e-7 * (1.0 + std::abs(col(r)))) << "F(" << r << "," << c << ")";
    }
    // propagate_mean is F x without forming F.
    const VecE x =
        (VecE() << 0.01, -0.02, 0.005, 3e-4, 1e-3, 5e-8, 2e-5, -3e-4, 2e-8, 0.05, 0.13, 1e-4, -1e-4, 7e-5, 4e-5).finished();
    EXPECT_LT((propagate_mean(block.sums(), x) - F * x).norm(), 1e-15);
  }
}

TEST(ErrorModel, PaperEquations26And27CorrectedInSpecConventions) {
  // A straight block at constant heading h and pitch p, speed v, duration T: the
  // exact F has (error = measured - truth; heading clockwise from North, SPEC 1)
  //   dN/dheading = -v T sin h cos p,  dE/dheading = +v T cos h cos p   (opposite signs:
  //   eq. 26 prints both with +, against its own eq. 13),
  //   d(pos)/d(gyro_z) = -T/2 d(pos)/d(heading)   (heading error rate = -b_z),
  //   dH/dpitch = v T cos p, dH/d(gyro_y) = -v T^2/2 cos p  (eq. 27 prints +).
  SyntheticOptions o;
  o.arc_curvature_per_m = 0.0;
  o.grade = 0.02;
  o.gyro_z_bias_rad_s = o.gyro_y_bias_rad_s = 0.0;  // constant heading and pitch
  const SyntheticSurvey s = make_synthetic_survey(o);
  const auto ep = epochs(s, 8000, 10000);
  BlockIntegrator block;
  block.reset(ep.front());
  for (std::size_t j = 1; j < ep.size(); ++j) block.step(ep[j - 1], ep[j]);
  const MatE F = transition_matrix(block.sums());
  const double h = ep.front().attitude.heading, p = ep.front().attitude.pitch;
  const double D = ep.back().distance_m - ep.front().distance_m;  // v T
  const double T = ep.back().time_s - ep.front().time_s;
  EXPECT_NEAR(F(idx(E::north), idx(E::heading)), -D * std::sin(h) * std::cos(p), 1e-9);
  EXPECT_NEAR(F(idx(E::east), idx(E::heading)), D * std::cos(h) * std::cos(p), 1e-9);
  EXPECT_NEAR(F(idx(E::north), idx(E::gyro_z_bias)), 0.5 * D * T * std::sin(h) * std::cos(p), 1e-6);
  EXPECT_NEAR(F(idx(E::east), idx(E::gyro_z_bias)), -0.5 * D * T * std::cos(h) * std::cos(p), 1e-6);
  EXPECT_NEAR(F(idx(E::up), idx(E::pitch)), D * std::cos(p), 1e-9);
  EXPECT_NEAR(F(idx(E::up), idx(E::gyro_y_bias)), -0.5 * D * T * std::cos(p), 1e-6);
  EXPECT_NEAR(F(idx(E::north), idx(E::odometer_scale)), -D * std::cos(h) * std::cos(p), 1e-9);
  EXPECT_NEAR(F(idx(E::heading), idx(E::gyro_z_bias)), -T, 1e-12);
  EXPECT_NEAR(F(idx(E::pitch), idx(E::gyro_y_bias)), -T, 1e-12);
}

TEST(ErrorModel, ProcessNoiseComposesAcrossSubBlocks) {
  // One block of 4 s against 400 blocks of 10 ms composed: the leading-order Q of a
  // block must agree (it is exact in the limit of short blocks).
  const SyntheticSurvey s = survey_on_arc();
  const auto ep = epochs(s, 20000, 20800);
  NoiseDensities q;
  q.heading_rad2_per_s = q.pitch_rad2_per_s = 1e-10;
  q.gyro_bias_rad2_per_s3 = 1e-18;
  q.odometer_scale_per_m = 1e-10;
  BlockIntegrator whole, part;
  whole.reset(ep.front());
  part.reset(ep.front());
  MatE F = MatE::Identity(), Q = MatE::Zero();
  for (std::size_t j = 1; j < ep.size(); ++j) {
    whole.step(ep[j - 1], ep[j]);
    part.step(ep[j - 1], ep[j]);
    if (j % 2 == 0) {
      const MatE Fk = transition_matrix(part.sums());
      Q = Fk * Q * Fk.transpose() + process_noise(part.sums(), q);
      F = Fk * F;
      part.reset(ep[j]);
    }
  }
  const MatE Qw = process_noise(whole.sums(), q);
  EXPECT_LT((transition_matrix(whole.sums()) - F).norm(), 1e-9);
  EXPECT_LT((Qw - Qw.transpose()).norm(), 1e-20);
  for (int a : {idx(E::east), idx(E::north), idx(E::up), idx(E::heading), idx(E::pitch), idx(E::odometer_scale)})
    EXPECT_NEAR(Qw(a, a), Q(a, a), 0.02 * Q(a, a)) << a;
  EXPECT_NEAR(Qw(idx(E::east), idx(E::heading)), Q(idx(E::east), idx(E::heading)),
              0.02 * std::abs(Q(idx(E::east), idx(E::heading))));
  Eigen::SelfAdjointEigenSolver<MatE> eig(Qw);
  EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-25);
}

// A heading step at a block's end (docs/estimator.md eq. 13.3) re-opens the heading
// error alone: it enters no position of the block and no other state.
TEST(ErrorModel, HeadingStepReopensTheHeadingErrorOnly) {
  const SyntheticSurvey s = survey_on_arc();
  const auto ep = epochs(s, 20000, 20050);
  NoiseDensities q;
  q.heading_rad2_per_s = q.pitch_rad2_per_s = 1e-10;
  q.gyro_bias_rad2_per_s3 = 1e-18;
  q.odometer_scale_per_m = 1e-10;
  BlockIntegrator block;
  block.reset(ep.front());
  for (std::size_t j = 1; j < ep.size(); ++j) block.step(ep[j - 1], ep[j]);
  BlockSums with_step = block.sums();
  with_step.heading_step_variance_rad2 = 3e-10;
  MatE dQ = process_noise(with_step, q) - process_noise(block.sums(), q);
  EXPECT_DOUBLE_EQ(dQ(idx(E::heading), idx(E::heading)), 3e-10);
  dQ(idx(E::heading), idx(E::heading)) = 0.0;
  EXPECT_EQ(dQ.norm(), 0.0);
  EXPECT_EQ((transition_matrix(with_step) - transition_matrix(block.sums())).norm(), 0.0);
}

TEST(ErrorModel, ObservationJacobiansMatchNumericalDifferentiation) {
  const Vec3 lever(0.05, 2.2, 1.5);
  for (const Attitude a : {Attitude{deg_to_rad(30), deg_to_rad(1.5), deg_to_rad(-2.0)},
                           Attitude{deg_to_rad(359.9), deg_to_rad(-1.7), deg_to_rad(3.1)}}) {
    const double e = 1e-6;
    Attitude hp = a, hm = a, pp = a, pm = a;
    hp.heading += e;
    hm.heading -= e;
    pp.pitch += e;
    pm.pitch -= e;
    const Vec3 dh = (R_nav_from_attitude(hp) * lever - R_nav_from_attitude(hm) * lever) / (2 * e);
    const Vec3 dp = (R_nav_from_attitude(pp) * lever - R_nav_from_attitude(pm) * lever) / (2 * e);
    EXPECT_LT((J_rotated_heading(a, lever) - dh).norm(), 1e-8);
    EXPECT_LT((J_rotated_pitch(a, lever) - dp).norm(), 1e-8);
    const Vec3 fh = (forward(hp.heading, hp.pitch) - forward(hm.heading, hm.pitch)) / (2 * e);
    const Vec3 fp = (forward(pp.heading, pp.pitch) - forward(pm.heading, pm.pitch)) / (2 * e);
    EXPECT_LT((J_forward_heading(a) - fh).norm(), 1e-8);
    EXPECT_LT((J_forward_pitch(a) - fp).norm(), 1e-8);
  }
}

}  // namespace
}  // namespace tmls::nav
