#include "tmls/io/trajectory_csv.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <iterator>
#include <stdexcept>

#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/atomic_file.hpp"
#include "tmls/io/csv.hpp"
#include "tmls/io/fixed_text.hpp"

namespace tmls {
namespace {

// Degrees with 7 decimals (2e-9 rad); a heading that rounds to 360 is written as 0.
double heading_deg_for_file(double heading_rad) {
  const double deg = rad_to_deg(wrap_two_pi(heading_rad));
  return deg >= 359.99999995 ? deg - 360.0 : deg;
}

}  // namespace

void write_trajectory_csv(const std::filesystem::path& path, const Trajectory& trajectory, std::size_t decimation) {
  const std::size_t n = trajectory.size();
  const bool chainage = trajectory.has_chainage();
  const bool sigma = trajectory.has_sigma();
  if (trajectory.position_nav.size() != n || trajectory.attitude.size() != n ||
      (chainage && trajectory.chainage_m.size() != n) || (sigma && trajectory.sigma_nav.size() != n)) {
    throw std::invalid_argument("write_trajectory_csv: trajectory arrays of different lengths");
  }
  if (decimation == 0) decimation = 1;

  AtomicFile file(path);
  fmt::memory_buffer out;
  fmt::format_to(std::back_inserter(out), "time_s,{}east_m,north_m,height_m,heading_deg,pitch_deg,roll_deg{}\n",
                 chainage ? "chainage_m," : "", sigma ? ",sigma_east_m,sigma_north_m,sigma_height_m" : "");
  // Columns in fixed point (docs/formats.md#trajectory): the fast formatter gives the
  // same characters as "{:.Nf}" at a fraction of the cost (io/fixed_text.hpp).
  auto row = [&](std::size_t i) {
    const Vec3& p = trajectory.position_nav[i];
    const Attitude& a = trajectory.attitude[i];
    append_fixed(out, trajectory.time_s[i], 6);
    out.push_back(',');
    if (chainage) {
      append_fixed(out, trajectory.chainage_m[i], 4);
      out.push_back(',');
    }
    for (int k = 0; k < 3; ++k) {
      append_fixed(out, p[k], 4);
      out.push_back(',');
    }
    append_fixed(out, heading_deg_for_file(a.heading), 7);
    out.push_back(',');
    append_fixed(out, rad_to_deg(a.pitch), 7);
    out.push_back(',');
    append_fixed(out, rad_to_deg(a.roll), 7);
    if (sigma) {
      const Vec3& s = trajectory.sigma_nav[i];
      for (int k = 0; k < 3; ++k) {
        out.push_back(',');
        append_fixed(out, s[k], 5);
      }
    }
    out.push_back('\n');
    if (out.size() > (1u << 20)) {
      file.write(out.data(), out.size());
      out.clear();
    }
  };
  for (std::size_t i = 0; i < n; i += decimation) row(i);
  if (n > 0 && (n - 1) % decimation != 0) row(n - 1);  // always the last epoch
  file.write(out.data(), out.size());
  file.commit();
}

Trajectory read_trajectory_csv(const std::filesystem::path& path) {
  enum Col : std::size_t { Time, East, North, Height, Heading, Pitch, Roll, Chainage, SigmaE, SigmaN, SigmaH };
  CsvReader csv(path, {"time_s", "east_m", "north_m", "height_m", "heading_deg", "pitch_deg", "roll_deg"},
                {"chainage_m", "sigma_east_m", "sigma_north_m", "sigma_height_m"});
  const bool chainage = csv.has_column(Chainage);
  const bool sigma = csv.has_column(SigmaE) && csv.has_column(SigmaN) && csv.has_column(SigmaH);
  Trajectory t;
  RisingTimeCheck rising;
  while (csv.next()) {
    t.time_s.push_back(rising.check(csv, Time));
    if (chainage) t.chainage_m.push_back(csv.number(Chainage));
    t.position_nav.emplace_back(csv.number(East), csv.number(North), csv.number(Height));
    t.attitude.push_back(
        Attitude{wrap_two_pi(deg_to_rad(csv.number(Heading))), deg_to_rad(csv.number(Pitch)), deg_to_rad(csv.number(Roll))});
    if (sigma) t.sigma_nav.emplace_back(csv.number(SigmaE), csv.number(SigmaN), csv.number(SigmaH));
  }
  if (t.empty()) throw InputError(path.string(), 0, "", "no data rows after the header");
  return t;
}

}  // namespace tmls
