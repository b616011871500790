#pragma once
// The trolley's motion and the true pose of b at any time: the
// distance s(t) along the alignment (standing, cosine speed ramp, cruise with small
// speed changes, cosine stop, standing) plus a small vibration of the attitude and
// the height while moving.
#include <cstdint>
#include <vector>

#include "tmls/core/trajectory.hpp"
#include "tmls/sim/alignment.hpp"
#include "tmls/sim/trolley.hpp"

namespace tmls::sim {

class MotionProfile {
 public:
  MotionProfile(const MotionConfig& config, double cruise_speed_m_s);

  // Distance travelled since the start (>= 0), speed and acceleration along the track.
  double distance(double t) const;
  double speed(double t) const;
  double acceleration(double t) const;
  double duration_s() const { return duration_; }
  double motion_begin_s() const { return config_.static_start_s; }
  double motion_end_s() const { return motion_end_; }
  double cruise_begin_s() const { return cruise_begin_; }  // end of the start ramp
  double cruise_end_s() const { return cruise_end_; }      // beginning of the stop ramp
  double travel_length_m() const { return config_.travel_length_m; }
  double cruise_speed_m_s() const { return cruise_; }

 private:
  // Cruise: v = V (1 + A sin(w1 u) + A/2 sin(w2 u)), u = time since cruise began.
  double cruise_distance(double u) const;
  double cruise_speed(double u) const;
  double cruise_acceleration(double u) const;
  MotionConfig config_;
  double cruise_ = 1.0;
  double w1_ = 0.0, w2_ = 0.0;
  double accel_time_ = 0.0, accel_distance_ = 0.0;
  double cruise_begin_ = 0.0, cruise_end_ = 0.0;  // the stop ramp begins at cruise_end_
  double cruise_end_distance_ = 0.0;
  double decel_v0_ = 0.0, decel_time_ = 0.0;       // speed at the start of the stop ramp
  double motion_end_ = 0.0, duration_ = 0.0;
};

// The true pose of b (SPEC 1) at any time, chainage included: the position is the track
// centre's, the attitude the body's (the track's turned by the crab, plus vibration).
class TruthModel {
 public:
  TruthModel(const ScenarioConfig& config);
  Pose pose(double t) const;
  // The alignment position at the trolley's s (no vibration), and s itself.
  double alignment_s(double t) const { return start_s_ + motion_.distance(t); }
  double chainage_of_s(double s) const;
  double s_of_chainage(double chainage_m) const;
  const Alignment& alignment() const { return alignment_; }
  const MotionProfile& motion() const { return motion_; }
  // Heading of b minus that of the track at t (docs/simulator.md "Trolley").
  double crab_rad(double t) const;
  // Acceleration of a point fixed in b at lever arm l_body, in n (numerical, 2nd order).
  Vec3 acceleration_nav(double t, const Vec3& lever_arm_body) const;

 private:
  Alignment alignment_;
  MotionProfile motion_;
  CrabModel crab_;
  MotionConfig motion_config_;
  SurveyMeta meta_;
  double start_s_ = 0.0;
  std::uint64_t seed_ = 1;
  double phase_[6] = {};
};

}  // namespace tmls::sim
