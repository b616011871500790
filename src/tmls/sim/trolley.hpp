#pragma once
// The trolley's body against its track (docs/simulator.md "Trolley"): the crab angle,
// heading of b minus heading of the track tangent,
//
//     crab(s) = k * curvature(s) + w(s),
//
// k = TrolleyConfig::crab_per_curvature_m and w a first-order Gauss-Markov process
// along the track (sigma crab_wander_sigma_rad, correlation crab_wander_correlation_m),
// sampled every kCrabStep_m and linear in between, so that a trolley standing still
// keeps its crab. A pure function of s: poses are asked for in any order and from
// several threads.
#include <vector>

#include "tmls/sim/simulator.hpp"

namespace tmls::sim {

class CrabModel {
 public:
  static constexpr double kCrabStep_m = 0.5;
  // The wander covers [s_begin, s_end] (the trolley's travel) and is held outside.
  CrabModel(const TrolleyConfig& config, std::uint64_t seed, double s_begin, double s_end);
  double crab_rad(double s, double curvature_per_m) const { return k_ * curvature_per_m + wander_rad(s); }
  double wander_rad(double s) const;

 private:
  double k_ = 0.0;
  double s_begin_ = 0.0;
  std::vector<double> wander_;
};

}  // namespace tmls::sim
