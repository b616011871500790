#pragma once
// The inclinometer in motion as an observation of the pitch error (docs/estimator.md
// section 16). In motion the inclinometer feels the specific force, the trolley's
// along-track acceleration a beside gravity; over windows of steady travel the
// odometer gives a, and the reading compensated for it is the pitch of b, less the
// declared zero's error (a constant common to every window, an error state of its own).
#include <cstddef>
#include <string>
#include <vector>

#include "tmls/io/sensor_data.hpp"
#include "tmls/io/static_spans.hpp"

namespace tmls::nav {

// Standard gravity (m/s^2): the specific force at rest that the inclinometer's tilt is read against.
inline constexpr double kStandardGravity_m_s2 = 9.80665;

struct InclinometerMotionOptions {
  bool enabled = true;
  double window_s = 2.0;                 // length of a window of steady travel
  double min_speed_m_s = 0.3;            // slower: the start and stop ramps, no window
  double max_acceleration_m_s2 = 0.05;   // |a| in either half of a window: steady travel only
  double speed_half_window_s = 0.25;     // the odometer speed as a central difference over +- this
  // The compensation's model error per window (rad, 1 sigma), beside the readings'
  // scatter: the odometer's acceleration and the time constant's mismatch.
  double model_sigma_rad = 1.7453292519943296e-05;  // 0.001 deg
  // The windows' variance components (eq. 16.6): in groups of sigma_rescaling_group
  // consecutive windows, the sigmas are scaled up while the sum of their forward
  // innovations' nu^2 / S exceeds its chi-square quantile at this probability, at most
  // max_sigma_rescaling times.
  int sigma_rescaling_group = 30;
  double sigma_rescaling_probability = 0.999;
  int max_sigma_rescaling = 3;
  bool validate(std::string* error) const;
};

// One window of steady travel (survey time).
struct MovingTilt {
  TimeSpan window;                   // of the IMU and the odometer
  double acceleration_m_s2 = 0.0;    // mean along-track acceleration over the window
  double incl_pitch_rad = 0.0;       // the inclinometer's pitch compensated for it, zero removed (eq. 16.3)
  double incl_sigma_rad = 0.0;       // its sigma (eq. 16.4)
  std::size_t incl_samples = 0;
  double imu_pitch_rad = 0.0;        // body pitch from the INS, mean over the window
  std::size_t imu_samples = 0;
};

// Pitch from the mean tangent of the inclinometer's pitch (zero removed) and the
// along-track acceleration: tan(p) = tan(theta) - a / (g cos p) (eq. 16.2).
double compensated_pitch(double mean_tan_tilt, double acceleration_m_s2);

// The windows of steady travel in [t_first, t_last] (survey time) with their
// compensated inclinometer pitch. The odometer's times are its own (survey time =
// odometer time + odometer_offset_s); the inclinometer reads the pitch of time_constant_s
// before (a first-order sensing element), so its window lies that much later.
std::vector<MovingTilt> find_moving_tilts(const OdometerSeries& odometer, double odometer_offset_s,
                                          const InclinometerSeries& inclinometer, double zero_pitch_rad,
                                          double time_constant_s, double t_first, double t_last,
                                          const InclinometerMotionOptions& options);

}  // namespace tmls::nav
