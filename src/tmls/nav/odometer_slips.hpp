#pragma once
// Wheel slips found in the odometer itself (docs/estimator.md section 15): a wheel
// that spins or skids for a moment counts millimetres the trolley's body never ran,
// within a fraction of a second. The body is heavy and pushed or driven smoothly: its
// distance over a second or two follows a cubic in time (constant jerk) to a small
// fraction of a millimetre, starts and stops included. So around a candidate time t_c
// the odometer distance d is fitted on two windows either side of a gap,
//
//   d(t_i) = c0 + c1 tau + c2 tau^2 + c3 tau^3 + A [tau > 0] + e_i,   tau = t_i - t_c,
//   g <= |tau| <= g + W                                                               (15.1)
//
// (the gap [-g, g] is left out: a slip lasting up to 2g lies inside it whatever its
// shape), and A is the distance the wheel counted across the gap beyond the body's
// smooth motion. Its sigma is the fit's scatter, sigma_A^2 = s^2 [(X'X)^-1]_AA, plus the
// smooth-motion model's own error sigma_m^2 (the jerk is not quite constant):
//
//   sigma_A^2 = s^2 [(X'X)^-1]_AA + sigma_m^2                                          (15.2)
//
// A step is named where |A| >= min_step and |A| >= min_significance sigma_A; the
// candidates of one event are merged, the event is measured once more centred on the
// time at which the odometer has run half the step beyond the smooth motion. What the
// test cannot see: a slow creep (a slip spread over more than 2g, or the slip of the
// wheel in proportion to the acceleration of the ramps), which stays with the
// along-track random walk and the odometer scale.
#include <cstddef>
#include <string>
#include <vector>

#include "tmls/io/sensor_data.hpp"

namespace tmls::nav {

struct OdometerSlipOptions {
  // The smallest step named and removed (m, odometer units); 0 switches the test off
  // ([sensors] odometer_slip_min_m).
  double min_step_m = 0.002;
  // g of eq. 15.1 (s): a slip lasting up to 2g is seen whole (a spin or skid of a
  // trolley wheel lasts a tenth to a few tenths of a second).
  double gap_half_width_s = 0.2;
  // W of eq. 15.1 (s) on each side: long enough to average the encoder's ticks, short
  // enough that a cubic follows the body through a start or a stop (see sigma_m).
  double window_s = 0.6;
  // sigma_m of eq. 15.2 (m): the cubic's error across the gap where the body's jerk
  // changes (the ends of a start or stop ramp; 0.1 mm at 0.11 m/s^3, docs/estimator.md 15).
  double model_sigma_m = 1.0e-4;
  // |A| / sigma_A of a named step, beyond min_step.
  double min_significance = 6.0;
  // Candidate centres every this (s); at most g / 2, so that a slip of up to g lies
  // wholly in the gap of one candidate.
  double stride_s = 0.05;
  bool validate(std::string* error) const;
};

// A step of the odometer against the body's smooth motion.
struct OdometerSlip {
  double time_s = 0.0;       // odometer time at which half the step is counted
  double size_m = 0.0;       // A of eq. 15.1: counted - run (> 0 a spin), odometer units
  double sigma_m = 0.0;      // eq. 15.2
  double begin_s = 0.0;      // the gap of the final fit: the odometer is replaced by the
  double end_s = 0.0;        //   smooth motion in [begin_s, end_s] and shifted by -A after
};

// Eq. 15.1-15.2 over the series; in time order, deterministic. Fewer than 4 samples on
// either side of a candidate: no test there.
std::vector<OdometerSlip> find_odometer_slips(const OdometerSeries& odometer, const OdometerSlipOptions& options);

// The odometer with the steps removed: the smooth motion of each step's own fit inside
// its gap, the reading less the steps before it after the gap.
OdometerSeries remove_odometer_slips(const OdometerSeries& odometer, const std::vector<OdometerSlip>& slips,
                                     const OdometerSlipOptions& options);

}  // namespace tmls::nav
