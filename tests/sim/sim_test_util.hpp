#pragma once
// Helpers for the simulator tests: a small survey and exact distances to the tunnel.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "tmls/sim/simulator.hpp"
#include "tmls/sim/tunnel.hpp"

namespace tmls::sim::test {

namespace fs = std::filesystem;

inline fs::path scratch_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("tmls-sim-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// A short survey: 60 m through a spiral into a 300 m arc to the right, small scan.
inline ScenarioConfig small_scenario(std::uint64_t seed = 7) {
  using Kind = HorizontalElement::Kind;
  ScenarioConfig c = make_scenario("paper-260m", seed);
  set_trolley_model(c, TrolleyModel::Ideal);  // one effect at a time: each test turns on its own
  c.name = "small";
  c.alignment.horizontal = {{Kind::Straight, 15.0}, {Kind::Spiral, 20.0}, {Kind::Arc, 100.0, 300.0, 1, 0.06}};
  c.alignment.vertical = {{20.0, -0.01, 3000.0}};
  c.motion.travel_length_m = 60.0;
  c.motion.static_start_s = 6.0;
  c.motion.static_end_s = 6.0;
  c.scanner.record_static_s = 1.0;
  c.scan_profiles_per_s = 10.0;
  c.scan_points_per_profile = 1000;
  c.targets = {{"C1", 5.0, TargetSide::Left, 1.6, true},
               {"K1", 25.0, TargetSide::Right, 2.2, false},
               {"C2", 45.0, TargetSide::Right, 1.2, true},
               {"C3", 50.0, TargetSide::Left, 2.0, true}};
  return c;
}

// Exact distance from p to the tunnel axis (a canal surface around the alignment
// shifted up by axis_height): s* with (p - a(s*)) . t(s*) = 0 by Newton.
struct AxisDistance {
  double s = 0.0;
  double radial_m = 0.0;  // |p - a(s*)|
  double up_m = 0.0;      // component along the cross-section up axis
};
inline AxisDistance axis_distance(const Tunnel& tunnel, const Alignment& alignment, const Vec3& p, double s0) {
  double s = s0;
  for (int it = 0; it < 20; ++it) {
    const TunnelFrame f = tunnel.frame(s);
    const double along = (p - f.axis_nav).dot(f.tangent);
    s += along;
    if (std::abs(along) < 1e-12) break;
  }
  (void)alignment;
  const TunnelFrame f = tunnel.frame(s);
  return {s, (p - f.axis_nav).norm(), (p - f.axis_nav).dot(f.up)};
}

}  // namespace tmls::sim::test
