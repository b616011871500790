#include "tmls/nav/error_model.hpp"

#include <cmath>

#include "tmls/core/angles.hpp"

namespace tmls::nav {

Vec3 J_forward_heading(const Attitude& a) {
  return Vec3(std::cos(a.heading) * std::cos(a.pitch), -std::sin(a.heading) * std::cos(a.pitch), 0.0);
}

Vec3 J_forward_pitch(const Attitude& a) {
  return Vec3(-std::sin(a.heading) * std::sin(a.pitch), -std::cos(a.heading) * std::sin(a.pitch), std::cos(a.pitch));
}

BlockIntegrator::BlockIntegrator(const NoiseDensities& q) {
  attitude_decay_.inv_length = q.attitude_wander_correlation_s > 0.0 ? 1.0 / q.attitude_wander_correlation_s : 0.0;
  crab_decay_.inv_length = q.crab_wander_correlation_m > 0.0 ? 1.0 / q.crab_wander_correlation_m : 0.0;
}

double BlockIntegrator::Decay::advance(double step) {
  if (inv_length == 0.0) return 1.0;
  if (step != last_step) {
    last_step = step;
    last_factor = std::exp(-step * inv_length);
  }
  return value * last_factor;
}

void BlockIntegrator::reset(const DeadReckoningEpoch& node) {
  t_a_ = node.time_s;
  heading_a_ = node.heading_unwrapped;
  sums_ = BlockSums{};
  attitude_decay_.value = 1.0;
  crab_decay_.value = 1.0;
}

void BlockIntegrator::step(const DeadReckoningEpoch& prev, const DeadReckoningEpoch& cur) {
  const double w = 0.5 * cur.step_m;
  const Vec3& g0 = prev.J_forward_heading;
  const Vec3& g1 = cur.J_forward_heading;
  const Vec3& q0 = prev.J_forward_pitch;
  const Vec3& q1 = cur.J_forward_pitch;
  const double tau0 = prev.time_s - t_a_, tau1 = cur.time_s - t_a_;
  const double dh0 = prev.heading_unwrapped - heading_a_, dh1 = cur.heading_unwrapped - heading_a_;
  BlockSums& s = sums_;
  s.J_pos_scale -= 0.5 * cur.wheel_step_m * (prev.forward_nav + cur.forward_nav);
  s.J_pos_lever_arm_y += 0.5 * cur.step_per_lever_arm_y * (prev.forward_nav + cur.forward_nav);
  s.J_pos_heading += w * (g0 + g1);
  s.J_pos_gyro_z -= w * (tau0 * g0 + tau1 * g1);      // dh(t) = dh_a - b_z tau
  s.J_pos_heading_scale += w * (dh0 * g0 + dh1 * g1);  // dh(t) = dh_a + s_h (h_m(t) - h_m(a))
  s.J_pos_crab += 0.5 * (cur.heading_unwrapped - prev.heading_unwrapped) * (g0 + g1);  // crab: g c dh
  s.J_pos_pitch += w * (q0 + q1);
  s.J_pos_gyro_y -= w * (tau0 * q0 + tau1 * q1);       // dp(t) = dp_a - b_y tau
  // Wander: the state at a decays along the block (error_model.hpp).
  // phi = exp(-tau / T_w), psi = exp(-S / D_c) at the two epochs of the step.
  const double S1 = s.distance_abs_m + std::abs(cur.step_m);
  const double phi0 = attitude_decay_.value, phi1 = attitude_decay_.advance(tau1 - tau0);
  const double psi0 = crab_decay_.value, psi1 = crab_decay_.advance(std::abs(cur.step_m));
  attitude_decay_.value = phi1;
  crab_decay_.value = psi1;
  s.J_pos_heading_wander += w * (phi0 * g0 + phi1 * g1);
  s.J_pos_pitch_wander += w * (phi0 * q0 + phi1 * q1);
  s.J_pos_crab_wander += w * (psi0 * g0 + psi1 * g1);
  s.attitude_wander_decay = phi1;
  s.crab_wander_decay = psi1;
  s.duration_s = tau1;
  s.distance_abs_m = S1;
  s.heading_change_rad = dh1;
}

MatE transition_matrix(const BlockSums& s) {
  using E = ErrorState;
  MatE F = MatE::Identity();
  F.block<3, 1>(0, idx(E::odometer_scale)) = s.J_pos_scale;
  F.block<3, 1>(0, idx(E::heading)) = s.J_pos_heading;
  F.block<3, 1>(0, idx(E::gyro_z_bias)) = s.J_pos_gyro_z;
  F.block<3, 1>(0, idx(E::heading_scale)) = s.J_pos_heading_scale;
  F.block<3, 1>(0, idx(E::pitch)) = s.J_pos_pitch;
  F.block<3, 1>(0, idx(E::gyro_y_bias)) = s.J_pos_gyro_y;
  F.block<3, 1>(0, idx(E::lever_arm_y)) = s.J_pos_lever_arm_y;
  F.block<3, 1>(0, idx(E::crab)) = s.J_pos_crab;
  F.block<3, 1>(0, idx(E::heading_wander)) = s.J_pos_heading_wander;
  F.block<3, 1>(0, idx(E::pitch_wander)) = s.J_pos_pitch_wander;
  F.block<3, 1>(0, idx(E::crab_wander)) = s.J_pos_crab_wander;
  F(idx(E::heading_wander), idx(E::heading_wander)) = s.attitude_wander_decay;
  F(idx(E::pitch_wander), idx(E::pitch_wander)) = s.attitude_wander_decay;
  F(idx(E::crab_wander), idx(E::crab_wander)) = s.crab_wander_decay;
  F(idx(E::heading), idx(E::gyro_z_bias)) = -s.duration_s;
  F(idx(E::heading), idx(E::heading_scale)) = s.heading_change_rad;
  F(idx(E::pitch), idx(E::gyro_y_bias)) = -s.duration_s;
  return F;
}

VecE propagate_mean(const BlockSums& s, const VecE& x) {
  using E = ErrorState;
  VecE y = x;
  y.head<3>() += s.J_pos_scale * x(idx(E::odometer_scale)) + s.J_pos_heading * x(idx(E::heading)) +
                 s.J_pos_gyro_z * x(idx(E::gyro_z_bias)) + s.J_pos_heading_scale * x(idx(E::heading_scale)) +
                 s.J_pos_pitch * x(idx(E::pitch)) + s.J_pos_gyro_y * x(idx(E::gyro_y_bias)) +
                 s.J_pos_lever_arm_y * x(idx(E::lever_arm_y)) + s.J_pos_crab * x(idx(E::crab)) +
                 s.J_pos_heading_wander * x(idx(E::heading_wander)) + s.J_pos_pitch_wander * x(idx(E::pitch_wander)) +
                 s.J_pos_crab_wander * x(idx(E::crab_wander));
  y(idx(E::heading_wander)) *= s.attitude_wander_decay;
  y(idx(E::pitch_wander)) *= s.attitude_wander_decay;
  y(idx(E::crab_wander)) *= s.crab_wander_decay;
  y(idx(E::heading)) += -s.duration_s * x(idx(E::gyro_z_bias)) + s.heading_change_rad * x(idx(E::heading_scale));
  y(idx(E::pitch)) += -s.duration_s * x(idx(E::gyro_y_bias));
  return y;
}

MatE process_noise(const BlockSums& s, const NoiseDensities& q) {
  using E = ErrorState;
  MatE Q = MatE::Zero();
  const double T = s.duration_s;
  const double S = s.distance_abs_m;
  // Angle random walk on an attitude error a with position coefficient J (J ~ v g T):
  //   var(a) = q T, cov(pos, a) = J q T / 2, var(pos) = J J' q T / 3.
  auto add_attitude_walk = [&](int a, const Vec3& J, double qa) {
    Q(a, a) += qa * T;
    Q.block<3, 1>(0, a) += J * (qa * T / 2.0);
    Q.block<1, 3>(a, 0) += J.transpose() * (qa * T / 2.0);
    Q.block<3, 3>(0, 0) += J * J.transpose() * (qa * T / 3.0);
  };
  add_attitude_walk(idx(E::heading), s.J_pos_heading, q.heading_rad2_per_s);
  add_attitude_walk(idx(E::pitch), s.J_pos_pitch, q.pitch_rad2_per_s);
  // Gauss-Markov wander w: var(w) = sigma^2 (1 - decay^2) exactly; its cross terms with
  // the position to leading order, as a walk of density 2 sigma^2 / T over the block's
  // length L (time for the attitude, distance for the crab):
  //   cov(pos, w) = J q L / 2, var(pos) = J J' q L / 3.
  auto add_wander = [&](int w, const Vec3& J, double sigma2, double decay, double correlation, double L) {
    if (!(sigma2 > 0.0) || !(correlation > 0.0)) return;
    const double qw = 2.0 * sigma2 / correlation;
    Q(w, w) += sigma2 * (1.0 - decay * decay);
    Q.block<3, 1>(0, w) += J * (qw * L / 2.0);
    Q.block<1, 3>(w, 0) += J.transpose() * (qw * L / 2.0);
    Q.block<3, 3>(0, 0) += J * J.transpose() * (qw * L / 3.0);
  };
  add_wander(idx(E::heading_wander), s.J_pos_heading_wander, q.attitude_wander_rad2, s.attitude_wander_decay,
             q.attitude_wander_correlation_s, T);
  add_wander(idx(E::pitch_wander), s.J_pos_pitch_wander, q.attitude_wander_rad2, s.attitude_wander_decay,
             q.attitude_wander_correlation_s, T);
  add_wander(idx(E::crab_wander), s.J_pos_crab_wander, q.crab_wander_rad2, s.crab_wander_decay,
             q.crab_wander_correlation_m, S);
  // Odometer scale random walk per metre travelled, position coefficient J_pos_scale.
  {
    const int k = idx(E::odometer_scale);
    const double qk = q.odometer_scale_per_m;
    Q(k, k) += qk * S;
    Q.block<3, 1>(0, k) += s.J_pos_scale * (qk * S / 2.0);
    Q.block<1, 3>(k, 0) += s.J_pos_scale.transpose() * (qk * S / 2.0);
    Q.block<3, 3>(0, 0) += s.J_pos_scale * s.J_pos_scale.transpose() * (qk * S / 3.0);
  }
  // Wheel slip: a random walk of the position along the block's direction of travel
  // u = -J_pos_scale / |J_pos_scale| (the odometer's steps), var = q S (docs/estimator.md 3).
  if (q.along_track_m2_per_m > 0.0 && s.J_pos_scale.norm() > 0.0) {
    const Vec3 u = s.J_pos_scale.normalized();
    Q.block<3, 3>(0, 0) += u * u.transpose() * (q.along_track_m2_per_m * S);
  }
  // Bias random walk b with a(t) = a - b t: var(b) = q T, cov(a, b) = -q T^2/2, var(a) += q T^3/3.
  auto add_bias_walk = [&](int b, int a) {
    const double qb = q.gyro_bias_rad2_per_s3;
    Q(b, b) += qb * T;
    Q(a, b) += -qb * T * T / 2.0;
    Q(b, a) += -qb * T * T / 2.0;
    Q(a, a) += qb * T * T * T / 3.0;
  };
  add_bias_walk(idx(E::gyro_z_bias), idx(E::heading));
  add_bias_walk(idx(E::gyro_y_bias), idx(E::pitch));
  // A heading step at the block's end (docs/estimator.md eq. 13.3): it enters no
  // position of the block, so it re-opens the heading error alone.
  Q(idx(E::heading), idx(E::heading)) += s.heading_step_variance_rad2;
  return Q;
}

Vec3 J_rotated_heading(const Attitude& a, const Vec3& v_body) {
  // C = R_z(-h) R_z(90) R_y(-p) R_x(r): dC/dh = -[e_z x] C (SPEC 1).
  const Vec3 v_nav = R_nav_from_attitude(a) * v_body;
  return -Vec3::UnitZ().cross(v_nav);
}

Vec3 J_rotated_pitch(const Attitude& a, const Vec3& v_body) {
  // dC/dp = R_z(-h) R_z(90) R_y(-p) (-[e_y x]) R_x(r).
  const Mat3 A = rot_z(-a.heading) * rot_z(kPi / 2.0) * rot_y(-a.pitch);
  return -A * Vec3::UnitY().cross(rot_x(a.roll) * v_body);
}

}  // namespace tmls::nav
