#pragma once
// In-memory form of the survey's CSV files (SPEC 2). Radians and metres inside;
// the readers convert from the files' degrees. Series are structure-of-arrays so
// that a 2000 Hz, 10 km survey stays compact.
#include <limits>
#include <string>
#include <vector>

#include "tmls/core/rotation.hpp"
#include "tmls/io/imu_series.hpp"

namespace tmls {

// Cumulative signed distance (SPEC 2 `odometer`), as recorded (no scale applied).
struct OdometerSeries {
  std::vector<double> time_s;
  std::vector<double> distance_m;
  std::size_t size() const { return time_s.size(); }
};

// Tilt of b as the inclinometer reads it (SPEC 2 `inclinometer`): reading = true + zero.
struct InclinometerSeries {
  std::vector<double> time_s;
  std::vector<double> roll_rad;
  std::vector<double> pitch_rad;
  std::size_t size() const { return time_s.size(); }
};

enum class TargetRole { Control, Check };

const char* to_string(TargetRole role);

// A total-station target (SPEC 2 `targets`).
struct Target {
  std::string id;
  Vec3 position_nav = Vec3::Zero();
  TargetRole role = TargetRole::Control;
  double sigma_m = std::numeric_limits<double>::quiet_NaN();  // NaN: use [sensors] control_point_m
};

// A target centre in s at the profile-plane crossing, scanner time (SPEC 2).
struct TargetObservation {
  std::string id;
  double time_s = 0.0;  // scanner time
  Vec3 position_scanner = Vec3::Zero();
};

// An absolute fix of the prism point (SPEC 2 `position_fixes`).
struct PositionFix {
  double time_s = 0.0;
  Vec3 position_nav = Vec3::Zero();
  double sigma_h_m = 0.0;
  double sigma_v_m = 0.0;
};

}  // namespace tmls
