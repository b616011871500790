#include "tmls/nav/correction_pass.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <stdexcept>

#include "tmls/core/angles.hpp"
#include "tmls/nav/dead_reckoning.hpp"
#include "tmls/nav/error_model.hpp"
#include "tmls/nav/filter_model.hpp"

namespace tmls::nav {

void correction_pass(const SurveyConfig& config, const SurveyData& data, const OdometerSeries& odometer,
                     const SolverOptions& options,
                     const std::vector<Node>& nodes, const NodeStates& states, const Vec3& anchor,
                     const PiecewiseLinear& roll_fix, const OutputGrid& grid,
                     const std::vector<HeadingCorrection>& heading_corrections, TrajectorySink& out,
                     SolverResult& result, Feedback& feedback) {
  const ImuSeries& imu = data.imu;
  const std::size_t n_epochs = imu.size();
  const double t_first = imu.time_s.front(), t_last = imu.time_s.back();
  const double imu_rate = static_cast<double>(n_epochs - 1) / (t_last - t_first);
  const double dir = config.survey.chainage_direction < 0 ? -1.0 : 1.0;
  const bool corrected = states.corrected;
  const int window = options.smoothing == SolverOptions::Smoothing::None
                         ? 1
                         : (options.smoothing_window > 0 ? options.smoothing_window : default_smoothing_window(imu_rate));
  result.smoothing_window = window;
  const SmoothingKind kind =
      options.smoothing == SolverOptions::Smoothing::Causal ? SmoothingKind::Causal : SmoothingKind::ZeroPhase;
  // Diagnostics window around the fastest turn while moving.
  const double half = 0.5 * kSmoothingDiagnosticsWindowS;
  double win_begin = t_first, best_rate = -1.0;
  for (std::size_t k = 1; k < nodes.size(); ++k) {
    const BlockSums& b = nodes[k].block;
    if (b.duration_s <= 0.0 || b.distance_abs_m < kMovingSpeedMS * b.duration_s) continue;
    const double rate = std::abs(b.heading_change_rad) / b.duration_s;
    if (rate > best_rate) {
      best_rate = rate;
      win_begin = nodes[k].time_s - half;
    }
  }
  win_begin = std::clamp(win_begin, t_first, std::max(t_first, t_last - kSmoothingDiagnosticsWindowS));
  const double win_end = win_begin + kSmoothingDiagnosticsWindowS;

  out.start(TrajectoryLayout{true, corrected}, grid.size());
  // Output epochs waiting for their smoothed attitude: the moving average gives an
  // epoch's attitude up to half its window later, in epoch order.
  std::deque<TrajectoryEpoch> waiting;
  ProgressScope progress(feedback, "trajectory correction", n_epochs);
  DeadReckoningStream dr(imu, odometer, R_parent_from_mounting(config.calibration.imu_mounting),
                         config.survey.grid_scale_factor, config.calibration.odometer_lever_arm_body,
                         config.calibration.odometer_time_offset_s);
  dr.set_heading_corrections(heading_corrections);
  BlockIntegrator block(noise_densities(config, options));
  MovingAverageStream smoother(kind, window, n_epochs, 3);
  // The position sigmas at the nodes (E, N, U), interpolated linearly between them.
  std::vector<Vec3> node_sigma;
  if (corrected) {
    node_sigma.reserve(nodes.size());
    for (const Mat3& P : states.P_position)
      node_sigma.push_back(P.diagonal().cwiseMax(0.0).cwiseSqrt());
  }
  std::size_t node_k = 0;  // block from node_k to node_k + 1
  VecE x_a = states.x[0], mismatch = VecE::Zero();
  double chainage_distance = 0.0;
  DecimalColumn::Reader imu_time(imu.time_s);
  auto emit = [&](std::size_t c, const double* sm_vals, const double* raw_vals) {
    if (grid.is_output(c)) {
      if (waiting.empty()) throw std::logic_error("correction_pass: a smoothed attitude without its epoch");
      Attitude& a = waiting.front().attitude;
      a.heading = wrap_two_pi(sm_vals[0]);
      a.pitch = sm_vals[1];
      a.roll = wrap_pi(sm_vals[2]);
      out.push(waiting.front());
      waiting.pop_front();
    }
    const double t = imu_time[c];
    if (t >= win_begin && t <= win_end) {
      result.attitude_smoothing.time_s.push_back(t);
      result.attitude_smoothing.raw.push_back(Attitude{wrap_two_pi(raw_vals[0]), raw_vals[1], wrap_pi(raw_vals[2])});
      result.attitude_smoothing.smoothed.push_back(Attitude{wrap_two_pi(sm_vals[0]), sm_vals[1], wrap_pi(sm_vals[2])});
    }
  };
  double sm_vals[3], raw_vals[3];
  std::size_t c_idx = 0;
  while (dr.next()) {
    const DeadReckoningEpoch& e = dr.current();
    const std::size_t j = e.index;
    VecE x;
    double frac = 0.0;
    if (j == 0) {
      block.reset(e);
      x = states.x[0];
    } else {
      block.step(dr.previous(), e);
      const BlockSums& full = nodes[node_k + 1].block;
      frac = full.duration_s > 0.0 ? block.sums().duration_s / full.duration_s : 1.0;
      x = propagate_mean(block.sums(), x_a) + frac * mismatch;
    }
    if (node_k + 1 < nodes.size() && j == nodes[node_k + 1].epoch) {
      ++node_k;
      x = states.x[node_k];
      block.reset(e);
      frac = 0.0;
    }
    if (j == nodes[node_k].epoch && node_k + 1 < nodes.size()) {
      // Start of a block: the deterministic propagation from node k misses node k+1
      // by the smoothed process noise; that mismatch is spread linearly in time.
      x_a = states.x[node_k];
      mismatch = states.x[node_k + 1] - propagate_mean(nodes[node_k + 1].block, x_a);
    }
    // True track-centre step (error_model.hpp): ds = ds_dr + k ds_wheel - theta_z dy.
    if (corrected)
      chainage_distance += e.step_m + x(idx(ErrorState::odometer_scale)) * e.wheel_step_m -
                           e.step_per_lever_arm_y * x(idx(ErrorState::lever_arm_y));
    else
      chainage_distance += e.step_m;
    // The attitude error is the sum of its bias-driven part and its wander.
    const double vals[3] = {e.heading_unwrapped - x(idx(ErrorState::heading)) - x(idx(ErrorState::heading_wander)),
                            e.attitude.pitch - x(idx(ErrorState::pitch)) - x(idx(ErrorState::pitch_wander)),
                            e.attitude.roll + roll_fix.at(e.time_s)};
    if (grid.is_output(j)) {
      TrajectoryEpoch& o = waiting.emplace_back();
      o.time_s = e.time_s;
      o.chainage_m = config.survey.start_chainage_m + dir * chainage_distance;
      o.position_nav = e.position_nav + anchor - x.head<3>();
      // o.attitude: the smoothed attitude, set when the moving average emits it.
      if (corrected) {
        const std::size_t k1 = std::min(node_k + 1, nodes.size() - 1);
        const double w = (j == nodes[node_k].epoch) ? 0.0 : frac;
        o.sigma_nav = ((1.0 - w) * node_sigma[node_k] + w * node_sigma[k1]) * result.statistics.sigma_scale;
      }
    }
    smoother.push(vals);
    while (smoother.pop(c_idx, sm_vals, raw_vals)) emit(c_idx, sm_vals, raw_vals);
    if ((j & 0xffff) == 0) progress.update(j);
  }
  while (smoother.pop(c_idx, sm_vals, raw_vals)) emit(c_idx, sm_vals, raw_vals);
  if (!waiting.empty()) throw std::logic_error("correction_pass: epochs left without a smoothed attitude");
}

}  // namespace tmls::nav
