// The trajectory estimator (docs/estimator.md), as a sequence of stages:
//   sites       observation sites: controls, fixes, static pitch (observation_sites)
//   pass 1      stream the dead reckoning once: node blocks of the error model
//               (BlockIntegrator), the dead reckoning at every site, the IMU tilt over
//               the static spans, the uncorrected trajectory;
//   roll        eq. 32 from the static spans (attitude_filters);
//   adjustment  the method's filters (filter_model) on the chain of observation
//               nodes (chain_adjustment, site_smoother): secondary filtering, gross
//               errors and statistics (gross_errors), wheel slips (wheel_slips), the
//               scanner time offset (scanner_time_offset);
//   grid        the same filters once on the full node grid for the smoothed states;
//   offsets     the odometer time offset from the data, both offsets reported (time_offsets);
//   pass 2      stream the dead reckoning again and correct it (correction_pass).
#include "tmls/nav/solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include <fmt/format.h>

#include "tmls/core/angles.hpp"
#include "tmls/core/chainage.hpp"
#include "tmls/core/error.hpp"
#include "tmls/nav/attitude_filters.hpp"
#include "tmls/nav/chain_adjustment.hpp"
#include "tmls/nav/chi_square.hpp"
#include "tmls/nav/correction_pass.hpp"
#include "tmls/nav/dead_reckoning.hpp"
#include "tmls/nav/error_model.hpp"
#include "tmls/nav/filter_model.hpp"
#include "tmls/nav/gross_errors.hpp"
#include "tmls/nav/observation_sites.hpp"
#include "tmls/nav/scanner_time_offset.hpp"
#include "tmls/nav/site_smoother.hpp"
#include "tmls/nav/wheel_slips.hpp"

namespace tmls::nav {

const char* to_string(Method method) { return method == Method::Paper ? "paper" : "default"; }

bool SolverOptions::validate(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (smoothing_window < 0) return fail("smoothing_window must be >= 0");
  if (output_rate_hz < 0.0) return fail("output_rate_hz must be >= 0");
  if (!(node_interval_s > 0.0)) return fail("node_interval_s must be > 0");
  if (!(max_gap_s > 0.0)) return fail("max_gap_s must be > 0");
  if (!(target_pick_sigma_m >= 0.0)) return fail("target_pick_sigma_m must be >= 0");
  if (!(gross_error_probability > 0.5 && gross_error_probability < 1.0))
    return fail("gross_error_probability must be in (0.5, 1)");
  if (!(secondary_threshold_m > 0.0)) return fail("secondary_threshold_m must be > 0");
  if (!(detection_power > 0.0 && detection_power < 1.0)) return fail("detection_power must be in (0, 1)");
  if (!(mdb_limit_m > 0.0)) return fail("mdb_limit_m must be > 0");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (min_dof_sigma_scaling < 1) return fail("min_dof_sigma_scaling must be >= 1");
  if (!(odometer_scale_walk_m > 0.0) || !(gyro_bias_walk_s > 0.0)) return fail("walk lengths must be > 0");
  if (!(lever_arm_prior_sigma_m > 0.0)) return fail("lever_arm_prior_sigma_m must be > 0");
  if (!(crab_prior_sigma_m > 0.0)) return fail("crab_prior_sigma_m must be > 0");
  if (!(lever_arm_min_heading_change_rad >= 0.0) || !(crab_min_heading_change_rad >= 0.0))
    return fail("the minimum heading changes must be >= 0");
  const char* step_error = nullptr;
  if (!heading_steps.validate(&step_error)) return fail(step_error);
  if (!odometer_slips.validate(error)) return false;
  if (!time_offsets.validate(error)) return false;
  if (!inclinometer_motion.validate(error)) return false;
  return true;
}

namespace {

// At most this many rows of diagnostics/roll.csv (the inclinometer epochs are thinned).
constexpr std::size_t kRollDiagnosticsMaxRows = 50000;

// Error-state series of diagnostics/error_states.csv (docs/architecture.md): name and unit factor.
struct StateOutput {
  ErrorState state;
  const char* name;
  double unit;
};
const std::vector<StateOutput>& state_outputs() {
  constexpr double deg = 180.0 / kPi;
  static const std::vector<StateOutput> outs = {{ErrorState::east, "east_error_m", 1.0},
                                                {ErrorState::north, "north_error_m", 1.0},
                                                {ErrorState::up, "height_error_m", 1.0},
                                                {ErrorState::odometer_scale, "odometer_scale", 1.0},
                                                {ErrorState::heading, "heading_error_deg", deg},
                                                {ErrorState::gyro_z_bias, "gyro_z_bias_deg_per_h", deg * 3600.0},
                                                {ErrorState::heading_scale, "heading_scale_ppm", 1e6},
                                                {ErrorState::pitch, "pitch_error_deg", deg},
                                                {ErrorState::gyro_y_bias, "gyro_y_bias_deg_per_h", deg * 3600.0},
                                                {ErrorState::lever_arm_y, "odometer_lever_arm_y_error_m", 1.0},
                                                {ErrorState::crab, "crab_per_curvature_m", 1.0},
                                                {ErrorState::heading_wander, "heading_wander_deg", deg},
                                                {ErrorState::pitch_wander, "pitch_wander_deg", deg},
                                                {ErrorState::crab_wander, "crab_wander_deg", deg},
                                                {ErrorState::inclinometer_zero, "inclinometer_zero_pitch_error_deg", deg}};
  return outs;
}

// The dead reckoning's roll at the inclinometer epochs of diagnostics/roll.csv (thinned
// to kRollDiagnosticsMaxRows), taken as the first pass's output epochs go by: the
// roll of interpolate_pose on the whole dead reckoning (the first epoch at or before
// its time, the last at or after its time, else between its two epochs).
class RollProbe {
 public:
  explicit RollProbe(const SurveyData& data) {
    if (!data.inclinometer) return;
    const double t_first = data.imu.time_s.front(), t_last = data.imu.time_s.back();
    const InclinometerSeries& inc = *data.inclinometer;
    const std::size_t stride = std::max<std::size_t>(1, inc.size() / kRollDiagnosticsMaxRows + 1);
    for (std::size_t i = 0; i < inc.size(); i += stride) {
      const double t = inc.time_s[i];
      if (t < t_first || t > t_last) continue;
      index_.push_back(i);
    }
    roll_.assign(index_.size(), 0.0);
    time_ = &inc.time_s;
  }
  void push(const TrajectoryEpoch& e) {
    if (epochs_ == 0) first_ = e;
    else
      for (; next_ < index_.size() && t(next_) < e.time_s; ++next_)
        roll_[next_] = t(next_) <= first_.time_s
                           ? first_.attitude.roll
                           : interpolate_attitude(previous_.attitude, e.attitude,
                                                  (t(next_) - previous_.time_s) / (e.time_s - previous_.time_s))
                                 .roll;
    previous_ = e;
    ++epochs_;
  }
  void finish() {
    for (; next_ < index_.size(); ++next_) roll_[next_] = previous_.attitude.roll;
  }
  const std::vector<std::size_t>& inclinometer_index() const { return index_; }
  const std::vector<double>& roll_rad() const { return roll_; }

 private:
  double t(std::size_t k) const { return (*time_)[index_[k]]; }
  const std::vector<double>* time_ = nullptr;
  std::vector<std::size_t> index_;  // inclinometer epochs, in time order
  std::vector<double> roll_;
  std::size_t next_ = 0, epochs_ = 0;
  TrajectoryEpoch first_, previous_;
};

// What the first pass leaves.
struct FirstPass {
  std::vector<Node> nodes;
  std::vector<double> step_distance_m;  // dead-reckoning distance at each heading step
  std::vector<double> slip_distance_m;  // dead-reckoning distance at each odometer slip
  double heading_min = std::numeric_limits<double>::infinity();
  double heading_max = -std::numeric_limits<double>::infinity();
};

// The heading steps to model (`modelled`): removed from the INS heading, a node at each
// with the step's variance on the heading error (docs/estimator.md eq. 13.3).
// odometer: the distance to dead-reckon (the wheel slips of `slips` removed where they
// are modelled); the slips' dead-reckoning distances are recorded at their survey time.
FirstPass first_pass(const SurveyConfig& config, const SurveyData& data, const OdometerSeries& odometer,
                     const SolverOptions& options, const OutputGrid& grid, const std::vector<HeadingStep>& steps,
                     bool modelled, const std::vector<OdometerSlip>& slips, ObservationSites& obs,
                     TrajectorySink& dr_out, RollProbe& roll_probe, Feedback& feedback) {
  const ImuSeries& imu = data.imu;
  const std::size_t n_epochs = imu.size();
  const double imu_rate = static_cast<double>(n_epochs - 1) / (imu.time_s.back() - imu.time_s.front());
  const double dir = config.survey.chainage_direction < 0 ? -1.0 : 1.0;
  const auto node_stride = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(options.node_interval_s * imu_rate)));
  // A window of steady travel observes its mean over seconds: it sits on the grid node
  // nearest its middle instead of a node of its own (docs/estimator.md section 16).
  for (Site& s : obs.sites)
    if (s.kind == SiteKind::MovingPitch)
      s.epoch = std::min(n_epochs - 1, (s.epoch + node_stride / 2) / node_stride * node_stride);
  // The epochs that need a node besides the stride's, in order, met by a cursor.
  std::vector<std::size_t> site_epochs;
  site_epochs.reserve(obs.sites.size());
  for (const Site& s : obs.sites) site_epochs.push_back(s.epoch);
  std::sort(site_epochs.begin(), site_epochs.end());
  site_epochs.erase(std::unique(site_epochs.begin(), site_epochs.end()), site_epochs.end());
  std::map<std::size_t, double> step_variance;  // at the step's epoch
  for (const HeadingStep& st : steps)
    if (modelled) step_variance[st.epoch] += st.sigma_rad * st.sigma_rad;
  std::size_t next_site_epoch = 0;
  auto next_step_variance = step_variance.begin();
  FirstPass fp;
  fp.nodes.reserve(n_epochs / node_stride + site_epochs.size() + step_variance.size() + 2);
  fp.step_distance_m.assign(steps.size(), 0.0);
  fp.slip_distance_m.assign(slips.size(), 0.0);
  const double odometer_offset_s = config.calibration.odometer_time_offset_s;
  dr_out.start(TrajectoryLayout{true, false}, grid.size());
  ProgressScope progress(feedback, "dead reckoning", n_epochs);
  DeadReckoningStream dr(imu, odometer, R_parent_from_mounting(config.calibration.imu_mounting),
                         config.survey.grid_scale_factor, config.calibration.odometer_lever_arm_body,
                         odometer_offset_s);
  if (modelled) dr.set_heading_corrections(heading_corrections(steps));
  BlockIntegrator block(noise_densities(config, options));
  std::size_t next_site = 0, span_k = 0, moving_k = 0, next_step = 0, next_slip = 0;
  std::vector<StaticTilt>& tilts = obs.tilts;
  std::vector<MovingTilt>& moving = obs.moving;
  while (dr.next()) {
    const DeadReckoningEpoch& e = dr.current();
    const std::size_t j = e.index;
    fp.heading_min = std::min(fp.heading_min, e.heading_unwrapped);
    fp.heading_max = std::max(fp.heading_max, e.heading_unwrapped);
    if (j == 0) {
      block.reset(e);
      fp.nodes.push_back(Node{0, e.time_s, BlockSums{}});
    } else {
      block.step(dr.previous(), e);
      while (next_site_epoch < site_epochs.size() && site_epochs[next_site_epoch] < j) ++next_site_epoch;
      while (next_step_variance != step_variance.end() && next_step_variance->first < j) ++next_step_variance;
      const bool site_here = next_site_epoch < site_epochs.size() && site_epochs[next_site_epoch] == j;
      const bool step_here = next_step_variance != step_variance.end() && next_step_variance->first == j;
      if (j % node_stride == 0 || j + 1 == n_epochs || site_here || step_here) {
        fp.nodes.push_back(Node{j, e.time_s, block.sums()});
        if (step_here) fp.nodes.back().block.heading_step_variance_rad2 = next_step_variance->second;
        block.reset(e);
      }
    }
    while (next_step < steps.size() && steps[next_step].epoch <= j) fp.step_distance_m[next_step++] = e.distance_m;
    while (next_slip < slips.size() && slips[next_slip].time_s + odometer_offset_s <= e.time_s)
      fp.slip_distance_m[next_slip++] = e.distance_m;
    fill_sites(obs.sites, next_site, dr.previous(), e);
    while (span_k < tilts.size() && e.time_s > tilts[span_k].span.end_s) ++span_k;
    if (span_k < tilts.size() && tilts[span_k].span.contains(e.time_s)) {
      StaticTilt& st = tilts[span_k];
      st.imu_roll_rad += e.attitude.roll;
      st.imu_pitch_rad += e.attitude.pitch;
      ++st.imu_samples;
    }
    while (moving_k < moving.size() && e.time_s > moving[moving_k].window.end_s) ++moving_k;
    if (moving_k < moving.size() && moving[moving_k].window.contains(e.time_s)) {
      moving[moving_k].imu_pitch_rad += e.attitude.pitch;
      ++moving[moving_k].imu_samples;
    }
    if (grid.is_output(j)) {
      TrajectoryEpoch out;
      out.time_s = e.time_s;
      out.chainage_m = config.survey.start_chainage_m + dir * e.distance_m;
      out.position_nav = e.position_nav;
      out.attitude = e.attitude;
      dr_out.push(out);
      roll_probe.push(out);
    }
    if ((j & 0xffff) == 0) progress.update(j);
  }
  while (next_slip < slips.size()) fp.slip_distance_m[next_slip++] = dr.current().distance_m;
  roll_probe.finish();
  // Site node index (nodes sit at every site epoch).
  for (Site& s : obs.sites)
    s.node = static_cast<std::size_t>(
        std::lower_bound(fp.nodes.begin(), fp.nodes.end(), s.epoch,
                         [](const Node& nd, std::size_t epoch) { return nd.epoch < epoch; }) -
        fp.nodes.begin());
  for (StaticTilt& st : tilts)
    if (st.imu_samples > 0) {
      st.imu_roll_rad /= static_cast<double>(st.imu_samples);
      st.imu_pitch_rad /= static_cast<double>(st.imu_samples);
    }
  for (MovingTilt& mt : moving)
    if (mt.imu_samples > 0) mt.imu_pitch_rad /= static_cast<double>(mt.imu_samples);
  return fp;
}

// Roll correction (eq. 32) from the static spans, with warnings where it cannot be made.
PiecewiseLinear roll_stage(const SurveyData& data, const SolverOptions& options, const std::vector<StaticTilt>& tilts,
                           const WarnFn& warn) {
  PiecewiseLinear roll_fix;
  if (!options.correct_roll) return roll_fix;
  if (!data.inclinometer) {
    warn("no inclinometer: the roll is left as the INS gives it");
    return roll_fix;
  }
  roll_fix = roll_correction(tilts);
  if (roll_fix.empty())
    warn("no static span with inclinometer data (the odometer must stand still for 3 s): roll not corrected");
  else if (roll_fix.time_s.size() == 1)
    warn("one static span only: constant roll correction");
  return roll_fix;
}

// diagnostics/roll.csv at the inclinometer epochs of the probe.
void roll_diagnostics(const SurveyConfig& config, const SurveyData& data, const std::vector<StaticTilt>& tilts,
                      const PiecewiseLinear& roll_fix, const RollProbe& probe, SolverResult& result) {
  if (!data.inclinometer) return;
  const InclinometerSeries& inc = *data.inclinometer;
  for (std::size_t k = 0; k < probe.inclinometer_index().size(); ++k) {
    const std::size_t i = probe.inclinometer_index()[k];
    const double t = inc.time_s[i];
    const double imu_roll = probe.roll_rad()[k];
    result.roll.time_s.push_back(t);
    result.roll.imu_roll_rad.push_back(imu_roll);
    result.roll.inclinometer_roll_rad.push_back(inc.roll_rad[i] - config.calibration.inclinometer_zero_roll_rad);
    result.roll.corrected_roll_rad.push_back(imu_roll + roll_fix.at(t));
    result.roll.is_static.push_back(
        std::any_of(tilts.begin(), tilts.end(), [&](const StaticTilt& s) { return s.span.contains(t); }) ? 1 : 0);
  }
}

// The heading steps as DetectedSteps at their time and dead-reckoning chainage, named
// in the warnings (docs/estimator.md section 13).
std::vector<DetectedStep> name_heading_steps(const SurveyConfig& config, const std::vector<HeadingStep>& steps,
                                             const std::vector<double>& distance_m, bool modelled, const WarnFn& warn) {
  const double dir = config.survey.chainage_direction < 0 ? -1.0 : 1.0;
  std::vector<DetectedStep> out;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    DetectedStep d;
    d.kind = DetectedStep::Kind::HeadingStep;
    d.time_s = steps[i].time_s;
    d.chainage_m = config.survey.start_chainage_m + dir * distance_m[i];
    d.from_chainage_m = d.chainage_m;
    d.size = steps[i].size_rad;
    d.sigma = steps[i].sigma_rad;
    out.push_back(d);
    warn(fmt::format("INS heading step: the INS heading jumps by {:+.4f} deg +- {:.4f} deg at t = {:.3f} s, "
                     "chainage {} (beyond the {:.4f} deg that the trolley's turn and the INS noise allow between two "
                     "samples: a re-alignment or jump of the INS); {}",
                     rad_to_deg(d.size), rad_to_deg(d.sigma), d.time_s, format_chainage(d.chainage_m),
                     rad_to_deg(steps[i].bound_rad),
                     modelled ? "removed from the dead reckoning, the heading error re-opened from there on"
                              : "not modelled by --method paper: the controls either side disagree in heading"));
  }
  return out;
}

// The odometer's wheel slips as DetectedSteps at their survey time and dead-reckoning
// chainage, named in the warnings (docs/estimator.md section 15).
std::vector<DetectedStep> name_odometer_slips(const SurveyConfig& config, const std::vector<OdometerSlip>& slips,
                                              const std::vector<double>& distance_m, bool modelled,
                                              const WarnFn& warn) {
  const double dir = config.survey.chainage_direction < 0 ? -1.0 : 1.0;
  const double scale = config.survey.grid_scale_factor;
  std::vector<DetectedStep> out;
  for (std::size_t i = 0; i < slips.size(); ++i) {
    DetectedStep d;
    d.kind = DetectedStep::Kind::OdometerSlip;
    d.time_s = slips[i].time_s + config.calibration.odometer_time_offset_s;
    d.chainage_m = config.survey.start_chainage_m + dir * distance_m[i];
    d.from_chainage_m = d.chainage_m;
    d.size = scale * slips[i].size_m;
    d.sigma = scale * slips[i].sigma_m;
    out.push_back(d);
    warn(fmt::format("wheel slip: the odometer counts {:+.1f} mm +- {:.1f} mm within {:.1f} s at t = {:.3f} s, "
                     "chainage {} ({}, beyond the trolley's smooth motion); {}",
                     d.size * 1e3, d.sigma * 1e3, slips[i].end_s - slips[i].begin_s, d.time_s,
                     format_chainage(d.chainage_m, 1), d.size > 0.0 ? "the wheel spun" : "the wheel skidded",
                     modelled ? "removed from the odometer distance"
                              : "not removed by --method paper: the controls either side see it along the track"));
  }
  return out;
}

// The inclinometer windows' variance components (docs/estimator.md eq. 16.6): in each
// group of consecutive windows whose forward innovations exceed their sigmas (the sum
// of nu^2 / S above its chi-square quantile), the group's sigmas are scaled up by the
// root of its mean, and the adjustment is run again, at most
// InclinometerMotionOptions::max_sigma_rescaling times. Returns the last run's passes
// (0: none run).
int scale_moving_pitch_sigmas(ChainAdjustment& adj, std::vector<Site>& sites, const InclinometerMotionOptions& o) {
  std::vector<std::size_t> windows;  // in time order
  for (std::size_t i = 0; i < sites.size(); ++i)
    if (sites[i].kind == SiteKind::MovingPitch) windows.push_back(i);
  const auto group = static_cast<std::size_t>(o.sigma_rescaling_group);
  int passes = 0;
  for (int round = 0; round < o.max_sigma_rescaling; ++round) {
    bool scaled = false;
    for (std::size_t g0 = 0; g0 < windows.size(); g0 += group) {
      // The last group takes the remainder when it would be less than half a group.
      std::size_t g1 = std::min(windows.size(), g0 + group);
      if (windows.size() - g1 < group / 2) g1 = windows.size();
      double nis = 0.0;
      int n = 0;
      for (std::size_t k = g0; k < g1; ++k) {
        const std::size_t i = windows[k];
        if (!adj.active()[i]) continue;
        for (const SmoothedSites& s : adj.current())
          if (!std::isnan(s.site_nis[i])) {
            nis += s.site_nis[i];
            n += s.site_dof[i];
          }
      }
      if (n > 0 && nis > chi_square_quantile(n, o.sigma_rescaling_probability)) {
        const double root = std::sqrt(nis / n);
        for (std::size_t k = g0; k < g1; ++k) sites[windows[k]].pitch_sigma *= root;
        scaled = true;
      }
      if (g1 == windows.size()) break;
    }
    if (!scaled) break;
    adj.refold();
    passes = adj.iterate();
  }
  return passes;
}

}  // namespace

SolverResult solve_trajectory(const SurveyConfig& config, const SurveyData& data,
                              const std::vector<TargetObservation>& observations, const SolverOptions& options,
                              Feedback& feedback, const SolverSinks& sinks) {
  std::string err;
  if (!options.validate(&err)) throw std::invalid_argument("SolverOptions: " + err);
  if (data.imu.size() < 2) throw InputError(config.files.imu.string(), 0, "", "fewer than 2 IMU epochs");
  if (data.odometer.size() < 2)
    throw InputError(config.files.odometer.string(), 0, "", "fewer than 2 odometer samples");

  SolverResult result;
  const WarnFn warn = [&](const std::string& w) {
    result.warnings.push_back(w);
    feedback.warn(w);
  };
  const ImuSeries& imu = data.imu;
  const std::size_t n_epochs = imu.size();
  const double imu_rate = static_cast<double>(n_epochs - 1) / (imu.time_s.back() - imu.time_s.front());
  OutputGrid grid;
  grid.epochs = n_epochs;
  grid.decimation = options.output_rate_hz > 0.0
                        ? std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(imu_rate / options.output_rate_hz)))
                        : 1;
  for (const SensorGap& g : find_sensor_gaps(imu, data.odometer, options.max_gap_s))
    warn(fmt::format("{} gap of {:.3f} s at t = {:.3f} s: the dead reckoning interpolates across it", g.sensor,
                     g.end_s - g.begin_s, g.begin_s));

  // INS heading steps (docs/estimator.md section 13), sites, first pass, roll.
  const NoiseDensities q = noise_densities(config, options);
  const std::vector<HeadingStep> heading_steps =
      find_heading_steps(imu, data.odometer, config.calibration.odometer_time_offset_s, config.survey.grid_scale_factor,
                         q.heading_rad2_per_s, options.heading_steps);
  const bool model_steps = options.method == Method::Default;
  // Wheel slips in the odometer (docs/estimator.md section 15); the default method
  // dead-reckons the odometer without them.
  OdometerSlipOptions slip_options = options.odometer_slips;
  slip_options.min_step_m = config.sensors.odometer_slip_min_m;
  const std::vector<OdometerSlip> odometer_slips = find_odometer_slips(data.odometer, slip_options);
  OdometerSeries slip_free;
  if (model_steps && !odometer_slips.empty()) slip_free = remove_odometer_slips(data.odometer, odometer_slips, slip_options);
  const OdometerSeries& odometer = slip_free.size() > 0 ? slip_free : data.odometer;
  // The inclinometer in motion: the default method's pitch observation (section 16).
  InclinometerMotionOptions motion = options.inclinometer_motion;
  motion.enabled = motion.enabled && model_steps;
  ObservationSites obs =
      collect_sites(config, data, odometer, observations, options.target_pick_sigma_m, motion, warn);
  TrajectoryCollector dr_collector(result.dead_reckoning);
  RollProbe roll_probe(data);
  const FirstPass fp = first_pass(config, data, odometer, options, grid, heading_steps, model_steps, odometer_slips, obs,
                                  sinks.dead_reckoning ? *sinks.dead_reckoning : dr_collector, roll_probe, feedback);
  std::vector<DetectedStep> named_steps = name_heading_steps(config, heading_steps, fp.step_distance_m, model_steps, warn);
  {
    const std::vector<DetectedStep> slips = name_odometer_slips(config, odometer_slips, fp.slip_distance_m, model_steps, warn);
    named_steps.insert(named_steps.end(), slips.begin(), slips.end());
  }
  const std::vector<Node>& nodes = fp.nodes;
  const PiecewiseLinear roll_fix = roll_stage(data, options, obs.tilts, warn);
  finish_sites(obs, roll_fix);
  const std::vector<Site>& sites = obs.sites;

  // The adjustment on the chain of observation nodes.
  // The odometer lever arm and the crab are observable through the heading change
  // (error_model.hpp).
  const double turn = fp.heading_max - fp.heading_min;
  TurnStates turns;
  turns.lever_arm_y = options.method == Method::Default && turn >= options.lever_arm_min_heading_change_rad;
  turns.crab = options.method == Method::Default && turn >= options.crab_min_heading_change_rad;
  const bool inclinometer_zero = data.inclinometer.has_value() &&
                                 std::any_of(sites.begin(), sites.end(), [](const Site& s) { return s.is_pitch(); });
  const std::vector<FilterModel> models = make_models(options.method, config, options, turns, inclinometer_zero);
  for (const auto& [id, reason] : obs.rejected) result.rejected_controls.push_back({id, reason});
  ChainAdjustment adj(models, nodes, sites, q, options);
  NodeStates states;
  states.x.assign(nodes.size(), VecE::Zero());
  states.P_position.assign(nodes.size(), Mat3::Zero());
  std::vector<std::vector<VecX>> grid_x(models.size());
  std::vector<std::vector<MatX>> grid_P(models.size());
  const std::size_t n_controls = adj.control_labels().size();
  adj.set_anchor();
  if (n_controls < 2) {
    warn(fmt::format("{} usable control target(s): at least 2 are needed for a correction; the trajectory is the "
                     "dead reckoning{}",
                     n_controls, n_controls == 0 ? " from the origin" : " through the one control"));
  } else {
    result.iterations = adj.iterate();
    const int after_scaling = scale_moving_pitch_sigmas(adj, obs.sites, options.inclinometer_motion);
    if (after_scaling > 0) result.iterations = after_scaling;
    const int after_rejection = reject_gross_errors(adj, sites, config, options, result.rejected_controls,
                                                    result.statistics, warn);
    if (after_rejection > 0) result.iterations = after_rejection;
    if (adj.control_labels().size() < 3) warn("fewer than 3 controls: gross errors in the controls cannot be detected");
    fill_statistics(adj, sites, config, options, result.statistics, warn);
    result.statistics.steps = find_wheel_slips(adj, sites, config, options.gross_error_probability, warn);
    result.statistics.scanner_time_offset_s = estimate_scanner_time_offset(
        models, nodes, sites, adj.active(), q, options, config, data, result.statistics.degrees_of_freedom);
    AdjustmentStatistics& st = result.statistics;
    // Scaled up only: a factor below its bound over a few degrees of freedom is as
    // often chance or a pessimistic prior as a real over-estimate, and shrinking the
    // sigmas on it makes them too small (docs/estimator.md section 10).
    if (st.available && st.degrees_of_freedom >= options.min_dof_sigma_scaling && !st.variance_factor_in_bounds &&
        st.variance_factor * st.degrees_of_freedom > st.chi_square_upper) {
      st.sigmas_scaled = true;
      st.sigma_scale = std::sqrt(st.variance_factor);
    }

    // Full node grid: the smoothed error states at every node.
    std::vector<std::size_t> all(nodes.size());
    std::iota(all.begin(), all.end(), std::size_t{0});
    for (std::size_t mi = 0; mi < models.size(); ++mi) {
      const FilterModel& m = models[mi];
      SmoothedSites g = smooth_sites(
          m, all,
          [&](std::size_t k, MatX& F, MatX* Q, VecX* b) {
            F = m.select(transition_matrix(nodes[k].block));
            if (Q) *Q = m.select(process_noise(nodes[k].block, q));
            if (b) b->resize(0);
          },
          sites, adj.active(), adj.linearisation(), adj.anchor());
      grid_x[mi] = std::move(g.x);
      grid_P[mi] = std::move(g.P);
    }
    states.corrected = true;
  }
  for (std::size_t i = 0; i < sites.size(); ++i)
    if (adj.active()[i] && sites[i].kind == SiteKind::Control &&
        std::find(result.used_controls.begin(), result.used_controls.end(), sites[i].id) == result.used_controls.end())
      result.used_controls.push_back(sites[i].id);
  std::sort(result.used_controls.begin(), result.used_controls.end());
  {
    std::vector<DetectedStep>& all = result.statistics.steps;
    all.insert(all.end(), named_steps.begin(), named_steps.end());
    std::stable_sort(all.begin(), all.end(), [](const DetectedStep& a, const DetectedStep& b) { return a.time_s < b.time_s; });
  }
  result.anchor_nav = adj.anchor();
  for (Vec3& p : result.dead_reckoning.position_nav) p += adj.anchor();

  // Full error state and position covariance at every node; the error-state series.
  for (const Node& nd : nodes) result.state_time_s.push_back(nd.time_s);
  if (states.corrected) {
    for (std::size_t mi = 0; mi < models.size(); ++mi) {
      const FilterModel& m = models[mi];
      int pos_col[3];
      for (int a = 0; a < 3; ++a) pos_col[a] = m.col(static_cast<ErrorState>(a));
      for (std::size_t k = 0; k < nodes.size(); ++k) {
        for (int c = 0; c < m.size(); ++c) states.x[k](idx(m.states[static_cast<std::size_t>(c)])) = grid_x[mi][k](c);
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b)
            if (pos_col[a] >= 0 && pos_col[b] >= 0) states.P_position[k](a, b) = grid_P[mi][k](pos_col[a], pos_col[b]);
      }
    }
    for (const StateOutput& o : state_outputs())
      for (std::size_t mi = 0; mi < models.size(); ++mi) {
        const int c = models[mi].col(o.state);
        if (c < 0) continue;
        NamedSeries ser;
        ser.name = o.name;
        ser.value.reserve(nodes.size());
        ser.sigma.reserve(nodes.size());
        for (std::size_t k = 0; k < nodes.size(); ++k) {
          ser.value.push_back(grid_x[mi][k](c) * o.unit);
          ser.sigma.push_back(std::sqrt(std::max(grid_P[mi][k](c, c), 0.0)) * o.unit);
        }
        result.states.push_back(std::move(ser));
      }
    result.position_covariance_nav = states.P_position;
    const double s2 = result.statistics.sigma_scale * result.statistics.sigma_scale;  // 1 unless scaled
    for (Mat3& P : result.position_covariance_nav) P *= s2;
    // A constant state's estimate from the smoothed grid's first node: the declared value
    // less the error (sign -1), or the state itself (sign +1, nothing declared).
    auto constant_state = [&](ErrorState state, double declared, double sign, EstimatedQuantity& estimate) {
      estimate.declared = declared;
      estimate.value = declared;
      for (std::size_t mi = 0; mi < models.size(); ++mi) {
        const int c = models[mi].col(state);
        if (c < 0) continue;
        estimate.estimated = true;
        estimate.value = declared + sign * grid_x[mi][0](c);
        estimate.sigma = std::sqrt(std::max(grid_P[mi][0](c, c), 0.0));
      }
    };
    EstimatedQuantity& lever = result.statistics.odometer_lever_arm_y_m;
    constant_state(ErrorState::lever_arm_y, config.calibration.odometer_lever_arm_body.y(), -1.0, lever);
    if (lever.significant())
      warn(fmt::format("odometer lever arm: y = {:.3f} m +- {:.3f} m from the controls, {:.3f} m declared in "
                       "[calibration] odometer_lever_arm_m",
                       lever.value, lever.sigma, lever.declared));
    // The crab per curvature: none declared.
    constant_state(ErrorState::crab, 0.0, 1.0, result.statistics.crab_per_curvature_m);
    // The inclinometer's pitch zero (section 16).
    EstimatedQuantity& zero = result.statistics.inclinometer_zero_pitch_rad;
    constant_state(ErrorState::inclinometer_zero, config.calibration.inclinometer_zero_pitch_rad, -1.0, zero);
    if (zero.significant())
      warn(fmt::format("inclinometer zero: pitch {:.4f} deg +- {:.4f} deg from the controls and the inclinometer "
                       "in motion, {:.4f} deg declared in [calibration] inclinometer_zero_deg",
                       rad_to_deg(zero.value), rad_to_deg(zero.sigma), rad_to_deg(zero.declared)));
  }
  grid_x.clear();
  grid_P.clear();
  // The sensor time offsets, reported beside the adjustment's calibration (docs/estimator.md section 14).
  report_time_offsets(config, data, options.time_offsets, result.statistics, warn);

  TrajectoryCollector collector(result.trajectory);
  correction_pass(config, data, odometer, options, nodes, states, adj.anchor(), roll_fix, grid,
                  model_steps ? heading_corrections(heading_steps) : std::vector<HeadingCorrection>{},
                  sinks.trajectory ? *sinks.trajectory : collector, result, feedback);
  roll_diagnostics(config, data, obs.tilts, roll_fix, roll_probe, result);
  return result;
}

}  // namespace tmls::nav
