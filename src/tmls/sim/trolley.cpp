#include "tmls/sim/trolley.hpp"

#include <algorithm>
#include <cmath>

#include "tmls/core/angles.hpp"
#include "tmls/sim/random_streams.hpp"

namespace tmls::sim {

CrabModel::CrabModel(const TrolleyConfig& config, std::uint64_t seed, double s_begin, double s_end)
    : k_(config.crab_per_curvature_m), s_begin_(s_begin) {
  if (!(config.crab_wander_sigma_rad > 0.0)) return;
  std::mt19937_64 rng(stream_seed(seed, Stream::Crab));
  GaussMarkov wander(config.crab_wander_sigma_rad, config.crab_wander_correlation_m, rng);
  const auto n = static_cast<std::size_t>(std::ceil((s_end - s_begin) / kCrabStep_m)) + 2;
  wander_.reserve(n);
  wander_.push_back(wander.value());
  for (std::size_t i = 1; i < n; ++i) wander_.push_back(wander.next(kCrabStep_m));
}

double CrabModel::wander_rad(double s) const {
  if (wander_.empty()) return 0.0;
  const double u = std::clamp((s - s_begin_) / kCrabStep_m, 0.0, static_cast<double>(wander_.size() - 1));
  const auto i = std::min(static_cast<std::size_t>(u), wander_.size() - 2);
  const double w = u - static_cast<double>(i);
  return wander_[i] + w * (wander_[i + 1] - wander_[i]);
}

void set_trolley_model(ScenarioConfig& c, TrolleyModel model) {
  c.trolley.model = model;
  const bool real = model == TrolleyModel::Realistic;
  // Odometer wheel on the left rail head (SPEC 2: y = +0.75 m for standard gauge).
  c.calibration.odometer_lever_arm_body = real ? Vec3(0.0, 0.5 * c.alignment.rail_head_distance_m, 0.0) : Vec3::Zero();
  c.calibration.odometer_time_offset_s = real ? -0.02 : 0.0;  // the odometer stamps lag by 20 ms
  OdometerConfig& o = c.odometer;
  o.slips_at_start = real ? 1 : 0;
  o.slips_at_stop = real ? 1 : 0;
  o.slips_on_wet_rail = real ? 1 : 0;
  o.scale_wander_sigma = real ? 1.0e-4 : 0.0;
  o.scale_wander_correlation_s = 300.0;
  o.scale_wear_per_km = real ? 2.0e-5 : 0.0;
  c.trolley.crab_per_curvature_m = real ? 0.13 : 0.0;
  c.trolley.crab_wander_sigma_rad = real ? deg_to_rad(0.004) : 0.0;
  c.trolley.crab_wander_correlation_m = 20.0;
  c.imu.attitude_wander_sigma_rad = real ? deg_to_rad(0.006) : 0.0;
  c.imu.attitude_wander_correlation_s = 30.0;
}

}  // namespace tmls::sim
