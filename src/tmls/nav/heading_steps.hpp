#pragma once
// INS heading steps (docs/estimator.md section 13): an INS that re-aligns or jumps
// mid-survey changes its heading error between two samples, faster than any trolley
// turns. Between IMU epochs j-1 and j the measured heading may change by at most
//
//   |wrap(h_m(j) - h_m(j-1))| <= v kappa_max (t_j - t_(j-1)) + delta,
//   delta = max(delta_min, k sigma_d)                                                 (13.1)
//
// v the odometer speed around t_j, kappa_max the tightest curvature a trolley runs and
// delta the allowance for the INS's own sample-to-sample noise (white output noise,
// jitter, vibration): sigma_d = 1.4826 MAD of the heading differences, estimated from
// the data. A change beyond it is a step. Its size is measured by one least-squares
// fit through the samples either side (a common turn rate, the step as a jump):
//
//   h_m(t_k) - h_m(t_(j-1)) = a + b (t_k - t_j) + s [k >= j] + e_k,   |t_k - t_j| <= W   (13.2)
//
// with sigma(s)^2 = sigma_fit^2 + q_a 2W/3 (the fit's residual scatter and the angle
// random walk of the INS over the windows, leading term).
#include <cstddef>
#include <vector>

#include "tmls/io/sensor_data.hpp"
#include "tmls/nav/dead_reckoning.hpp"

namespace tmls::nav {

// The bounds of eq. 13.1 and the window of eq. 13.2 (SI units).
struct HeadingStepBounds {
  // The tightest curve a rail trolley runs: 1/50 m (depot and tram loops; metro
  // main lines keep R >= 300 m). At 1 m/s and 200 Hz that is 0.006 deg per sample.
  double max_curvature_per_m = 0.02;
  // The smallest heading step named, and the allowance for the INS's sample-to-sample
  // noise: a navigation-grade INS at 200 Hz scatters by 0.001-0.002 deg per sample
  // (white noise, jitter, vibration), so its differences stay below 0.01 deg over a
  // survey; 0.02 deg (0.35 mrad) leaves a factor of two. Smaller steps are left to the
  // controls (0.02 deg over 85 m is 30 mm lateral).
  double min_step_rad = 3.490658503988659e-04;
  // k of eq. 13.1: a noisier INS than that raises the allowance to k times its own
  // scatter (6 sigma: one false candidate in 10^9 samples of Gaussian noise).
  double noise_sigmas = 6.0;
  // W of eq. 13.2 (s) on each side, and of the odometer speed of eq. 13.1 (v is the
  // distance over [t - W, t + W] divided by 2W). 0.5 s averages the INS jitter (23 Hz)
  // over a dozen periods while the random walk of its heading stays below 0.0003 deg.
  double window_s = 0.5;
  // The fitted step must also exceed this many sigma of eq. 13.2 (a noise spike of one
  // sample is two opposite jumps and fits to no step).
  double min_significance = 5.0;
  // Jumps closer than this (s) are one event (a re-alignment that takes a few samples).
  double merge_s = 0.05;
  bool validate(const char** error) const;
};

// A heading step found in the INS output.
struct HeadingStep {
  std::size_t epoch = 0;     // first IMU epoch after the step (the correction applies from it on)
  double time_s = 0.0;       // survey time of that epoch
  double size_rad = 0.0;     // the measured heading's jump (= the INS heading error's change), s of eq. 13.2
  double sigma_rad = 0.0;    // its 1-sigma
  double bound_rad = 0.0;    // the bound of eq. 13.1 at that sample (its turn and noise allowance)
};

// Eq. 13.1 on every pair of consecutive INS samples, eq. 13.2 on each candidate.
// The odometer reading at survey time t is the one stamped t - odometer_time_offset_s,
// times grid_scale_factor. heading_walk_rad2_per_s: q_a, the INS angle random walk
// squared ([sensors] angle_random_walk_deg_per_sqrt_h). In time order; deterministic.
std::vector<HeadingStep> find_heading_steps(const ImuSeries& imu, const OdometerSeries& odometer,
                                            double odometer_time_offset_s, double grid_scale_factor,
                                            double heading_walk_rad2_per_s, const HeadingStepBounds& bounds);

// The corrections that remove the steps from the INS heading (DeadReckoningStream).
std::vector<HeadingCorrection> heading_corrections(const std::vector<HeadingStep>& steps);

}  // namespace tmls::nav
