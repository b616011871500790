#pragma once
// The odometer (docs/simulator.md "Odometer"): the distance its wheel runs, SPEC 2,
//
//     d_wheel(t) = d(t) + integral of (omega_b x l)_x dt,
//
// d the track centre's 3D distance, omega_b the body's angular rate in b, l the wheel's
// contact point in b (CalibrationSetup::odometer_lever_arm_body): for l = (0, y, 0) on a
// level track ds_wheel = ds + y dpsi (psi the heading, clockwise), so a wheel on the left
// rail (y > 0) counts less in a curve to the left. The reading stamped t (odometer time)
// is that of survey time t + odometer_time_offset_s - latency_s, with slip, slip events
// and a wandering scale:
//
//     X(t) = d_wheel(t) - slip(t) + events(t)
//     reading(t) = quantise(((1 + e) X(t) + integral of eps dX) / grid_scale_factor)
//
// e the drawn scale error, eps(t) = Gauss-Markov wander + wear * distance.
#include <filesystem>
#include <string>
#include <vector>

#include "tmls/sim/sensors.hpp"

namespace tmls::sim {

// (theta x l)_x with theta the rotation vector of R_nav_body_from^T R_nav_body_to: the
// distance along x that the point l of b gains over a step by turning (omega x l) dt.
double wheel_turn_increment(const Mat3& R_nav_body_from, const Mat3& R_nav_body_to, const Vec3& lever_arm_body);

// Accumulated size of the slip events at survey time t: each is a smooth (cosine) step of
// size_m over [time_s, time_s + duration_s].
double slip_event_offset(const std::vector<SlipEvent>& events, double t);

// The slip events of a survey: the given ones (kind "given") and those drawn per seed
// ("start": a spin in the start ramp, "stop": a skid in the stop ramp, "wet_rail": either
// sign in cruise), sorted by time, with the chainage of the trolley at their time.
std::vector<SlipEvent> make_slip_events(const ScenarioConfig& config, const MotionProfile& motion);

// odometer.csv (SPEC 2) and truth/odometer.csv: survey time_s, track_distance_m,
// wheel_distance_m, counted_minus_run_m (slip and events, before the scale),
// scale_error (e + eps), every tenth sample.
void write_odometer_csv(const std::filesystem::path& path, const std::filesystem::path& truth_path,
                        const ScenarioConfig& config, const TruthModel& truth, const InjectedErrors& errors,
                        Span span);

}  // namespace tmls::sim
