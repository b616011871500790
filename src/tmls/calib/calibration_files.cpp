#include "tmls/calib/calibration_files.hpp"

#include <fmt/format.h>

#include <cmath>
#include <map>
#include <set>
#include <utility>

#include "tmls/core/angles.hpp"
#include "tmls/io/csv.hpp"

namespace tmls::calib {

const char* frame_name(ScannerFrame frame) {
  switch (frame) {
    case ScannerFrame::station: return "station";
    case ScannerFrame::scanner: return "scanner";
    case ScannerFrame::body: return "body";
  }
  return "?";
}

namespace {
Vec3 read_point(const CsvReader& csv, std::size_t x, std::size_t y, std::size_t z) {
  return {csv.number(x), csv.number(y), csv.number(z)};
}
}  // namespace

std::vector<ScannerPoint> read_scanner_calibration_csv(const std::filesystem::path& path) {
  enum Col : std::size_t { id, frame, x, y, z, sigma };
  CsvReader csv(path, {"id", "frame", "x_m", "y_m", "z_m"}, {"sigma_m"});
  std::vector<ScannerPoint> points;
  std::set<std::pair<std::string, ScannerFrame>> seen;
  while (csv.next()) {
    ScannerPoint p;
    p.id = std::string(csv.text(id));
    if (p.id.empty()) csv.fail(id, "empty reflector id");
    const std::string_view f = csv.text(frame);
    if (f == "station") p.frame = ScannerFrame::station;
    else if (f == "scanner") p.frame = ScannerFrame::scanner;
    else if (f == "body") p.frame = ScannerFrame::body;
    else csv.fail(frame, fmt::format("frame '{}' is none of station, scanner, body (SPEC 5)", f));
    p.p_m = read_point(csv, x, y, z);
    if (csv.has_column(sigma) && !csv.is_empty(sigma)) {
      p.sigma_m = csv.number(sigma);
      if (!(p.sigma_m > 0.0)) csv.fail(sigma, "sigma_m must be positive");
    }
    p.line = csv.line();
    if (!seen.emplace(p.id, p.frame).second)
      csv.fail(id, fmt::format("reflector '{}' given twice in frame {}", p.id, frame_name(p.frame)));
    points.push_back(std::move(p));
  }
  return points;
}

std::vector<ImuSetup> read_imu_calibration_csv(const std::filesystem::path& path, double grid_convergence_rad) {
  enum Col : std::size_t { setup, ae, an, ah, be, bn, bh, ce, cn, ch, heading, pitch, roll };
  CsvReader csv(path, {"setup", "a_east_m", "a_north_m", "a_height_m", "b_east_m", "b_north_m", "b_height_m",
                       "c_east_m", "c_north_m", "c_height_m", "heading_deg", "pitch_deg", "roll_deg"});
  std::vector<ImuSetup> setups;
  std::set<std::string> seen;
  while (csv.next()) {
    ImuSetup s;
    s.setup = std::string(csv.text(setup));
    if (s.setup.empty()) csv.fail(setup, "empty setup id");
    if (!seen.insert(s.setup).second) csv.fail(setup, fmt::format("setup '{}' given twice", s.setup));
    s.a_nav = read_point(csv, ae, an, ah);
    s.b_nav = read_point(csv, be, bn, bh);
    s.c_nav = read_point(csv, ce, cn, ch);
    s.attitude_nav_imu.heading =
        wrap_two_pi(deg_to_rad(csv.number_in(heading, -360.0, 360.0, "deg")) - grid_convergence_rad);
    s.attitude_nav_imu.pitch = deg_to_rad(csv.number_in(pitch, -90.0, 90.0, "deg"));
    s.attitude_nav_imu.roll = deg_to_rad(csv.number_in(roll, -180.0, 180.0, "deg"));
    if (std::abs(s.attitude_nav_imu.pitch) >= 0.5 * kPi) csv.fail(pitch, "pitch must be within (-90, 90) degrees");
    s.line = csv.line();
    setups.push_back(std::move(s));
  }
  return setups;
}

std::vector<InclinometerReading> read_inclinometer_calibration_csv(const std::filesystem::path& path) {
  enum Col : std::size_t { face, roll, pitch };
  CsvReader csv(path, {"face", "roll_deg", "pitch_deg"});
  std::vector<InclinometerReading> readings;
  while (csv.next()) {
    InclinometerReading r;
    const std::string_view f = csv.text(face);
    if (f == "forward") r.face = Face::forward;
    else if (f == "reverse") r.face = Face::reverse;
    else csv.fail(face, fmt::format("face '{}' is neither forward nor reverse (SPEC 5)", f));
    // An inclinometer reads a few degrees of tilt; beyond 90 deg it is no reading.
    r.roll_rad = deg_to_rad(csv.number_in(roll, -90.0, 90.0, "deg"));
    r.pitch_rad = deg_to_rad(csv.number_in(pitch, -90.0, 90.0, "deg"));
    r.line = csv.line();
    readings.push_back(r);
  }
  return readings;
}

}  // namespace tmls::calib
