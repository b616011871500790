// The per-file CSV readers of a survey (SPEC 2) and read_survey_data.
#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cmath>
#include <unordered_map>

#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/csv.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/io/time_steps.hpp"

namespace tmls {
namespace {

void require_rows(const CsvReader& csv, std::size_t rows) {
  if (rows == 0) throw InputError(csv.path().string(), 0, "", "no data rows after the header");
}

// Rows a file may hold, to reserve once: reserving does not touch memory, growing
// a vector does (and page faults are what a big series costs most).
std::size_t row_estimate(const fs::path& path, std::size_t min_row_bytes) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  return ec ? 0 : static_cast<std::size_t>(std::min<std::uintmax_t>(size / min_row_bytes, std::uintmax_t{1} << 28));
}

// Angles in degrees, in radians (SPEC 1: heading [0, 360); a signed [-180, 180) or
// [-360, 360] heading is accepted too; pitch [-90, 90]).
double pitch_rad_checked(const CsvReader& csv, std::size_t k) { return deg_to_rad(csv.number_in(k, -90.0, 90.0, "deg")); }
double roll_rad_checked(const CsvReader& csv, std::size_t k) { return deg_to_rad(csv.number_in(k, -180.0, 180.0, "deg")); }
double heading_rad_checked(const CsvReader& csv, std::size_t k) {
  return deg_to_rad(csv.number_in(k, -360.0, 360.0, "deg"));
}

// Faster than any rail trolley runs (pushed ~1.5 m/s, motorised ~3 m/s); the speed is
// taken over at least kSpeedWindow_s so that encoder ticks do not count as speed.
constexpr double kMaxTrolleySpeed_m_per_s = 5.0;
constexpr double kSpeedWindow_s = 0.1;

// A survey lasts hours, not days: a longer span is a time column in ms or ns.
constexpr double kMaxSurveySpan_s = 7.0 * 86400.0;
// SPEC 2: an INS gives 100 to 2000 Hz; below 5 Hz the time column is not seconds.
constexpr double kMinImuRate_hz = 5.0;

template <class Times>
void check_span(const fs::path& path, const Times& t) {
  if (t.size() < 2) return;
  const double span = t.back() - t.front();
  if (span > kMaxSurveySpan_s) {
    throw InputError(path.string(), 0, "time_s",
                     fmt::format("the times span {:.6g} s ({:.1f} days): a survey lasts hours; time_s must be in "
                                 "seconds (milliseconds or nanoseconds?)",
                                 span, span / 86400.0));
  }
}

// Two series of one survey share its time base (SPEC 2) and are logged over the same
// survey: their overlap covers at least half of each (a file in ms beside one in s
// spans 1000 times longer).
template <class TimesA, class TimesB>
void check_overlap(const fs::path& a_path, const TimesA& a, const fs::path& b_path, const TimesB& b) {
  if (a.size() < 2 || b.size() < 2) return;
  const double inside = std::min(a.back(), b.back()) - std::max(a.front(), b.front());
  const double longer = std::max(a.back() - a.front(), b.back() - b.front());
  if (inside < 0.5 * longer) {
    throw InputError(b_path.string(), 0, "time_s",
                     fmt::format("its times [{:.6g}, {:.6g}] s hardly overlap those of {} [{:.6g}, {:.6g}] s; the "
                                 "files of a survey share one time base in seconds",
                                 b.front(), b.back(), a_path.string(), a.front(), a.back()));
  }
}

}  // namespace

const char* to_string(TargetRole role) {
  switch (role) {
    case TargetRole::Control: return "control";
    case TargetRole::Check: return "check";
  }
  return "?";
}

ImuSeries read_imu_csv(const fs::path& path, double grid_convergence_rad) {
  enum Col : std::size_t { Time, Heading, Pitch, Roll };
  CsvReader csv(path, {"time_s", "heading_deg", "pitch_deg", "roll_deg"});
  ImuSeries imu;
  const std::size_t rows = row_estimate(path, 16);
  imu.reserve(rows);
  RisingTimeCheck rising;
  while (csv.next()) {
    // The angles in degrees, range-checked as heading_rad_checked and the others do;
    // the series turns them into radians when they are read (SPEC 1: grid heading =
    // true heading - convergence).
    const double t = rising.check(csv, Time);
    const double heading_deg = csv.number_in(Heading, -360.0, 360.0, "deg");
    const double pitch_deg = csv.number_in(Pitch, -90.0, 90.0, "deg");
    const double roll_deg = csv.number_in(Roll, -180.0, 180.0, "deg");
    imu.push_back_degrees(t, heading_deg, pitch_deg, roll_deg, grid_convergence_rad);
  }
  require_rows(csv, imu.size());
  check_span(path, imu.time_s);
  if (const double step = median_step(imu.time_s); step > 1.0 / kMinImuRate_hz) {
    throw InputError(path.string(), 0, "time_s",
                     fmt::format("the times rise by {:.6g} per sample ({:.3g} Hz); an INS gives 100 to 2000 "
                                 "samples a second: time_s must be in seconds (milliseconds?)",
                                 step, 1.0 / step));
  }
  return imu;
}

OdometerSeries read_odometer_csv(const fs::path& path) {
  enum Col : std::size_t { Time, Distance };
  CsvReader csv(path, {"time_s", "distance_m"});
  OdometerSeries odo;
  const std::size_t rows = row_estimate(path, 8);
  odo.time_s.reserve(rows);
  odo.distance_m.reserve(rows);
  RisingTimeCheck rising;
  double anchor_t = 0.0, anchor_d = 0.0;
  std::size_t anchor_line = 0;
  while (csv.next()) {
    const double t = rising.check(csv, Time);
    const double d = csv.number(Distance);
    if (anchor_line == 0) {
      anchor_t = t, anchor_d = d, anchor_line = csv.line();
    } else if (t - anchor_t >= kSpeedWindow_s) {
      const double speed = std::fabs(d - anchor_d) / (t - anchor_t);
      if (speed > kMaxTrolleySpeed_m_per_s) {
        csv.fail(Distance, fmt::format("the distance changes by {:.6g} m in {:.6g} s since line {} ({:.3g} m/s), "
                                       "faster than a trolley runs (at most {} m/s): a jump, or not metres?",
                                       d - anchor_d, t - anchor_t, anchor_line, speed, kMaxTrolleySpeed_m_per_s));
      }
      anchor_t = t, anchor_d = d, anchor_line = csv.line();
    }
    odo.time_s.push_back(t);
    odo.distance_m.push_back(d);
  }
  require_rows(csv, odo.size());
  check_span(path, odo.time_s);
  // SPEC 1: b's x axis points in the direction of travel, so the distance rises over a
  // survey (it falls only while backing up). Falling overall = a negated odometer.
  if (const double net = odo.distance_m.back() - odo.distance_m.front(); net < -1.0) {
    throw InputError(path.string(), 0, "distance_m",
                     fmt::format("the distance falls by {:.3f} m over the survey: the trolley's x axis points in "
                                 "its direction of travel (docs/conventions.md), so the odometer's sign is "
                                 "negated (wiring or setup); negate distance_m",
                                 -net));
  }
  return odo;
}

InclinometerSeries read_inclinometer_csv(const fs::path& path) {
  enum Col : std::size_t { Time, Roll, Pitch };
  CsvReader csv(path, {"time_s", "roll_deg", "pitch_deg"});
  InclinometerSeries inc;
  const std::size_t rows = row_estimate(path, 12);
  inc.time_s.reserve(rows);
  inc.roll_rad.reserve(rows);
  inc.pitch_rad.reserve(rows);
  RisingTimeCheck rising;
  while (csv.next()) {
    inc.time_s.push_back(rising.check(csv, Time));
    inc.roll_rad.push_back(deg_to_rad(csv.number_in(Roll, -90.0, 90.0, "deg")));
    inc.pitch_rad.push_back(pitch_rad_checked(csv, Pitch));
  }
  require_rows(csv, inc.size());
  check_span(path, inc.time_s);
  return inc;
}

std::vector<Target> read_targets_csv(const fs::path& path) {
  enum Col : std::size_t { Id, East, North, Height, Role, Sigma };
  CsvReader csv(path, {"id", "east_m", "north_m", "height_m", "role"}, {"sigma_m"});
  std::vector<Target> targets;
  std::unordered_map<std::string, std::size_t> line_of_id;
  while (csv.next()) {
    Target t;
    t.id = std::string(csv.text(Id));
    if (t.id.empty()) csv.fail(Id, "empty target id");
    if (const auto [it, inserted] = line_of_id.emplace(t.id, csv.line()); !inserted) {
      csv.fail(Id, fmt::format("target id '{}' already given at line {} (ids must be unique)", t.id, it->second));
    }
    t.position_nav = Vec3(csv.number(East), csv.number(North), csv.number(Height));
    const std::string_view role = csv.text(Role);
    if (role == "control") {
      t.role = TargetRole::Control;
    } else if (role == "check") {
      t.role = TargetRole::Check;
    } else {
      csv.fail(Role, fmt::format("role '{}', expected 'control' or 'check'", role));
    }
    if (!csv.is_empty(Sigma)) {
      t.sigma_m = csv.number(Sigma);
      if (!(t.sigma_m > 0.0)) csv.fail(Sigma, fmt::format("sigma {} must be positive", t.sigma_m));
    }
    targets.push_back(std::move(t));
  }
  return targets;
}

std::vector<TargetObservation> read_target_observations_csv(const fs::path& path) {
  enum Col : std::size_t { Id, Time, X, Y, Z };
  CsvReader csv(path, {"id", "time_s", "x_m", "y_m", "z_m"});
  std::vector<TargetObservation> observations;
  RisingTimeCheck rising;
  while (csv.next()) {
    TargetObservation o;
    o.id = std::string(csv.text(Id));
    if (o.id.empty()) csv.fail(Id, "empty target id");
    o.time_s = rising.check(csv, Time);
    o.position_scanner = Vec3(csv.number(X), csv.number(Y), csv.number(Z));
    observations.push_back(std::move(o));
  }
  return observations;
}

std::vector<PositionFix> read_position_fixes_csv(const fs::path& path) {
  enum Col : std::size_t { Time, East, North, Height, SigmaH, SigmaV };
  CsvReader csv(path, {"time_s", "east_m", "north_m", "height_m", "sigma_h_m", "sigma_v_m"});
  std::vector<PositionFix> fixes;
  RisingTimeCheck rising;
  while (csv.next()) {
    PositionFix f;
    f.time_s = rising.check(csv, Time);
    f.position_nav = Vec3(csv.number(East), csv.number(North), csv.number(Height));
    f.sigma_h_m = csv.number(SigmaH);
    f.sigma_v_m = csv.number(SigmaV);
    if (!(f.sigma_h_m > 0.0)) csv.fail(SigmaH, fmt::format("sigma {} must be positive", f.sigma_h_m));
    if (!(f.sigma_v_m > 0.0)) csv.fail(SigmaV, fmt::format("sigma {} must be positive", f.sigma_v_m));
    fixes.push_back(f);
  }
  return fixes;
}

Trajectory read_reference_csv(const fs::path& path) {
  enum Col : std::size_t { Time, East, North, Height, Heading, Pitch, Roll };
  CsvReader csv(path, {"time_s", "east_m", "north_m", "height_m", "heading_deg", "pitch_deg", "roll_deg"});
  Trajectory traj;
  RisingTimeCheck rising;
  while (csv.next()) {
    traj.time_s.push_back(rising.check(csv, Time));
    traj.position_nav.emplace_back(csv.number(East), csv.number(North), csv.number(Height));
    Attitude a;
    a.heading = wrap_two_pi(heading_rad_checked(csv, Heading));
    a.pitch = pitch_rad_checked(csv, Pitch);
    a.roll = roll_rad_checked(csv, Roll);
    traj.attitude.push_back(a);
  }
  require_rows(csv, traj.size());
  return traj;
}

SurveyData read_survey_data(const SurveyConfig& config, Feedback& feedback) {
  const SurveyFiles& f = config.files;
  SurveyData data;
  auto need = [&](const fs::path& p, const char* key) {
    if (p.empty()) {
      throw InputError(config.toml_path.string(), 0, std::string("files.") + key, "no file given");
    }
  };
  need(f.imu, "imu");
  need(f.odometer, "odometer");
  need(f.targets, "targets");
  data.imu = read_imu_csv(f.imu, config.survey.grid_convergence_rad);
  data.odometer = read_odometer_csv(f.odometer);
  check_overlap(f.imu, data.imu.time_s, f.odometer, data.odometer.time_s);
  if (!f.inclinometer.empty()) {
    data.inclinometer = read_inclinometer_csv(f.inclinometer);
    check_overlap(f.imu, data.imu.time_s, f.inclinometer, data.inclinometer->time_s);
  }
  data.targets = read_targets_csv(f.targets);
  if (!f.target_observations.empty()) {
    data.target_observations = read_target_observations_csv(f.target_observations);
    std::unordered_map<std::string, int> known;
    for (const auto& t : data.targets) known.emplace(t.id, 0);
    for (const auto& o : data.target_observations) {
      if (!known.contains(o.id)) {
        feedback.warn(fmt::format("{}: target '{}' is observed but not in {}", f.target_observations.string(),
                                  o.id, f.targets.string()));
        known.emplace(o.id, 0);  // warn once
      }
    }
  }
  if (!f.position_fixes.empty()) data.position_fixes = read_position_fixes_csv(f.position_fixes);
  if (!f.reference.empty()) data.reference = read_reference_csv(f.reference);
  return data;
}

}  // namespace tmls
