#include "tmls/nav/filter_model.hpp"

#include <map>

namespace tmls::nav {

int FilterModel::col(ErrorState s) const {
  for (std::size_t i = 0; i < states.size(); ++i)
    if (states[i] == s) return static_cast<int>(i);
  return -1;
}

int FilterModel::position_rows(Vec3* mask) const {
  int n = 0;
  for (int a = 0; a < 3; ++a) {
    const bool has = has_state(static_cast<ErrorState>(a));
    if (mask) (*mask)(a) = has ? 1.0 : 0.0;
    n += has;
  }
  return n;
}

MatX FilterModel::select(const MatE& M) const {
  MatX out(size(), size());
  for (int i = 0; i < size(); ++i)
    for (int j = 0; j < size(); ++j)
      out(i, j) = M(idx(states[static_cast<std::size_t>(i)]), idx(states[static_cast<std::size_t>(j)]));
  return out;
}

std::vector<FilterModel> make_models(Method method, const SurveyConfig& config, const SolverOptions& options,
                                     TurnStates turns, bool inclinometer_zero) {
  using E = ErrorState;
  const SensorAccuracy& s = config.sensors;
  auto positive = [](double v, double fallback) { return v > 0.0 ? v : fallback; };
  std::map<E, double> prior = {
      {E::east, kPositionPriorSigmaM},
      {E::north, kPositionPriorSigmaM},
      {E::up, kPositionPriorSigmaM},
      {E::odometer_scale, positive(s.odometer_scale, kFallbackOdometerScale)},
      {E::heading, positive(s.heading_alignment_rad, kFallbackHeadingRad)},
      {E::gyro_z_bias, positive(s.gyro_bias_rad_per_s, kFallbackGyroBiasRadPerS)},
      {E::heading_scale, positive(options.heading_scale_sigma, kFallbackHeadingScale)},
      {E::pitch, positive(s.level_alignment_rad, kFallbackPitchRad)},
      {E::gyro_y_bias, positive(s.gyro_bias_rad_per_s, kFallbackGyroBiasRadPerS)},
      {E::lever_arm_y, options.lever_arm_prior_sigma_m},
      {E::crab, options.crab_prior_sigma_m},
      {E::heading_wander, s.attitude_wander_rad},
      {E::pitch_wander, s.attitude_wander_rad},
      {E::crab_wander, s.crab_wander_rad},
      {E::inclinometer_zero, s.inclinometer_zero_sigma_rad},
  };
  auto model = [&](std::string name, std::vector<E> states, bool lever, bool pitch) {
    FilterModel m;
    m.name = std::move(name);
    m.states = std::move(states);
    m.lever_arm_terms = lever;
    m.static_pitch = pitch;
    m.prior_sigma.resize(m.size());
    for (int i = 0; i < m.size(); ++i) m.prior_sigma(i) = prior[m.states[static_cast<std::size_t>(i)]];
    return m;
  };
  std::vector<FilterModel> models;
  if (method == Method::Paper) {
    // Han 2022 eq. 24, in the order of enum Horizontal / Vertical.
    models.push_back(model("horizontal", {E::north, E::east, E::odometer_scale, E::heading, E::gyro_z_bias}, false, false));
    models.push_back(model("vertical", {E::up, E::pitch, E::gyro_y_bias}, false, false));
  } else {
    std::vector<E> joint = {E::east,        E::north,         E::up,    E::odometer_scale, E::heading,
                            E::gyro_z_bias, E::heading_scale, E::pitch, E::gyro_y_bias};
    if (turns.lever_arm_y) joint.push_back(E::lever_arm_y);
    if (turns.crab) joint.push_back(E::crab);
    if (s.attitude_wander_rad > 0.0) {
      joint.push_back(E::heading_wander);
      joint.push_back(E::pitch_wander);
    }
    if (s.crab_wander_rad > 0.0) joint.push_back(E::crab_wander);
    if (inclinometer_zero && s.inclinometer_zero_sigma_rad > 0.0) joint.push_back(E::inclinometer_zero);
    models.push_back(model("joint", joint, true, true));
  }
  return models;
}

NoiseDensities noise_densities(const SurveyConfig& config, const SolverOptions& options) {
  NoiseDensities q;
  const double arw = config.sensors.angle_random_walk_rad_per_sqrt_s;
  q.heading_rad2_per_s = arw * arw;
  q.pitch_rad2_per_s = arw * arw;
  q.gyro_bias_rad2_per_s3 = config.sensors.gyro_bias_rad_per_s * config.sensors.gyro_bias_rad_per_s / options.gyro_bias_walk_s;
  q.odometer_scale_per_m = config.sensors.odometer_scale * config.sensors.odometer_scale / options.odometer_scale_walk_m;
  q.along_track_m2_per_m = config.sensors.odometer_slip_m_per_sqrt_m * config.sensors.odometer_slip_m_per_sqrt_m;
  q.attitude_wander_rad2 = config.sensors.attitude_wander_rad * config.sensors.attitude_wander_rad;
  q.attitude_wander_correlation_s = config.sensors.attitude_wander_correlation_s;
  q.crab_wander_rad2 = config.sensors.crab_wander_rad * config.sensors.crab_wander_rad;
  q.crab_wander_correlation_m = config.sensors.crab_wander_correlation_m;
  return q;
}

void site_rows(const FilterModel& m, const Site& s, const Vec3& anchor, double heading_lin, double pitch_lin,
               MatX& H, VecX& z, MatX& R) {
  if (s.is_pitch()) {
    // IMU pitch - inclinometer pitch = pitch error + zero error (eq. 16.5).
    if (!m.static_pitch || !m.has_state(ErrorState::pitch)) {
      H.resize(0, m.size());
      z.resize(0);
      R.resize(0, 0);
      return;
    }
    H = MatX::Zero(1, m.size());
    H(0, m.col(ErrorState::pitch)) = 1.0;
    if (m.has_state(ErrorState::pitch_wander)) H(0, m.col(ErrorState::pitch_wander)) = 1.0;
    if (m.has_state(ErrorState::inclinometer_zero)) H(0, m.col(ErrorState::inclinometer_zero)) = 1.0;
    z = VecX::Constant(1, s.pitch_observed);
    R = MatX::Constant(1, 1, s.pitch_sigma * s.pitch_sigma);
    return;
  }
  // z = r_dr + anchor - r_obs(attitude corrected by the linearisation point), with
  // r_obs = p_target - C_b^n l (eq. 17-21, SPEC 1). To first order (error_model.hpp):
  // z = dr + J_h (dh - dh_lin) + J_p (dp - dp_lin).
  Attitude a = s.attitude_dr;
  a.heading -= heading_lin;
  a.pitch -= pitch_lin;
  const Vec3 r_obs = s.target_nav - R_nav_from_attitude(a) * s.lever_body;
  Vec3 z3 = s.position_dr + anchor - r_obs;
  const Vec3 J_h = J_rotated_heading(a, s.lever_body);
  const Vec3 J_p = J_rotated_pitch(a, s.lever_body);
  Eigen::Matrix<double, 3, kErrorStates> H3 = Eigen::Matrix<double, 3, kErrorStates>::Zero();
  H3.block<3, 3>(0, 0).setIdentity();
  if (m.lever_arm_terms) {
    H3.col(idx(ErrorState::heading)) = J_h;
    H3.col(idx(ErrorState::pitch)) = J_p;
    H3.col(idx(ErrorState::heading_wander)) = J_h;  // the attitude error is the sum of both parts
    H3.col(idx(ErrorState::pitch_wander)) = J_p;
    z3 += J_h * heading_lin + J_p * pitch_lin;
  }
  Vec3 mask;
  const int rows = m.position_rows(&mask);
  H = MatX::Zero(rows, m.size());
  z.resize(rows);
  R = MatX::Zero(rows, rows);
  int r = 0;
  for (int a3 = 0; a3 < 3; ++a3) {
    if (mask(a3) == 0.0) continue;
    for (int c = 0; c < m.size(); ++c) H(r, c) = H3(a3, idx(m.states[static_cast<std::size_t>(c)]));
    z(r) = z3(a3);
    R(r, r) = s.sigma_nav(a3) * s.sigma_nav(a3);
    ++r;
  }
}

}  // namespace tmls::nav
