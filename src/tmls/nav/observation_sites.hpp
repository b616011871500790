#pragma once
// Observation sites of the estimator (docs/estimator.md section 4): control targets and
// position fixes (observations of the track centre through a lever arm, Han 2022
// eq. 17-21 in SPEC 1's form), static pitch (the inclinometer in a static span) and
// moving pitch (the inclinometer in a window of steady travel, section 16).
#include <cstddef>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "tmls/core/rotation.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/nav/attitude_filters.hpp"
#include "tmls/nav/dead_reckoning.hpp"
#include "tmls/nav/inclinometer_motion.hpp"

namespace tmls::nav {

enum class SiteKind { Control, Fix, StaticPitch, MovingPitch };

// The smallest sigma of a site's position (m, per axis): guards the filter against a
// zero sigma in the input.
inline constexpr double kMinSiteSigmaM = 1e-4;
// Inclinometer static sigma when [sensors] gives 0 (rad): 0.01 deg.
inline constexpr double kFallbackInclinometerStaticRad = 1.7453292519943295e-4;

struct Site {
  SiteKind kind = SiteKind::Control;
  std::string id;                     // target id; a fix or a static span has none
  std::size_t source = 0;             // index of the fix in SurveyData::position_fixes, of the tilt span or of the moving tilt
  double time_s = 0.0;                // survey time
  std::size_t epoch = 0, node = 0;    // nearest IMU epoch, filter node at that epoch
  Vec3 position_dr = Vec3::Zero();    // dead reckoning (from 0) at time_s
  double distance_dr = 0.0;           // track-centre distance at time_s (grid scale applied)
  double heading_unwrapped_dr = 0.0;  // continuous heading at time_s (rad)
  Attitude attitude_dr;               // body attitude at time_s (roll corrected after the first pass)
  Vec3 target_nav = Vec3::Zero();
  Vec3 lever_body = Vec3::Zero();     // l_b + C_s^b p_s, or the prism lever arm
  Vec3 sigma_nav = Vec3::Zero();      // per axis
  double pitch_observed = 0.0, pitch_sigma = 0.0;  // Static/MovingPitch: IMU pitch - inclinometer pitch
  bool filled = false;                // the dead reckoning reached time_s (and, static pitch, had samples)
  // The name of a control in messages and in used_controls: the target id, or
  // "fix at t = ... s".
  std::string label() const;
  bool is_position() const { return kind == SiteKind::Control || kind == SiteKind::Fix; }
  bool is_pitch() const { return kind == SiteKind::StaticPitch || kind == SiteKind::MovingPitch; }
};

struct ObservationSites {
  std::vector<Site> sites;                       // in time order
  std::vector<StaticTilt> tilts;                 // static spans (Site::source of StaticPitch)
  std::vector<MovingTilt> moving;                // windows of steady travel (Site::source of MovingPitch)
  std::vector<std::pair<std::string, std::string>> rejected;  // id, reason (before the estimation)
};

// The sites of a survey within [t_first, t_last], each with its nearest IMU epoch.
// Check targets never become sites; unknown ids and times outside the IMU span are
// rejected by name; fixes outside it are warned about. `odometer` is the one the dead
// reckoning reads (the windows of steady travel are found in it).
ObservationSites collect_sites(const SurveyConfig& config, const SurveyData& data, const OdometerSeries& odometer,
                               const std::vector<TargetObservation>& observations, double target_pick_sigma_m,
                               const InclinometerMotionOptions& motion,
                               const std::function<void(const std::string&)>& warn);

// Fills the sites in (t(prev), t(cur)] (or at t(0)) from the dead reckoning; `next` is
// the first site not yet filled.
void fill_sites(std::vector<Site>& sites, std::size_t& next, const DeadReckoningEpoch& prev,
                const DeadReckoningEpoch& cur);

// After the first pass: roll correction on the sites' attitude, and the static and
// moving pitch from the tilt means.
void finish_sites(ObservationSites& s, const PiecewiseLinear& roll_fix);

}  // namespace tmls::nav
