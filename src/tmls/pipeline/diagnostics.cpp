#include "tmls/pipeline/diagnostics.hpp"

#include <fmt/format.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <optional>

#include "tmls/core/angles.hpp"
#include "tmls/core/pose_cursor.hpp"
#include "tmls/io/atomic_file.hpp"
#include "tmls/io/fixed_text.hpp"
#include "tmls/io/trajectory_csv.hpp"

namespace tmls::pipeline {

void write_deviations_csv(const std::filesystem::path& path, const Evaluation& e) {
  // Written a megabyte at a time: a row per reference epoch, 1 M rows at 100 Hz over 3 h.
  AtomicFile file(path);
  std::string out =
      "time_s,chainage_m,lateral_before_m,vertical_before_m,along_before_m,lateral_m,vertical_m,along_m\n";
  // Both series are at the reference epochs inside each trajectory's span; pair by time.
  std::size_t j = 0;
  for (const nav::DeviationSample& a : e.after) {
    while (j < e.before.size() && e.before[j].time_s < a.time_s - 1e-9) ++j;
    const bool has_before = j < e.before.size() && std::fabs(e.before[j].time_s - a.time_s) < 1e-9;
    // "{:.4f}" and "{:.5f}" by append_fixed (io/fixed_text.hpp: the same characters).
    append_fixed(out, a.time_s, 4);
    out += ',';
    append_fixed(out, a.chainage_m, 4);
    if (has_before) {
      const nav::DeviationSample& b = e.before[j];
      for (double v : {b.lateral_m, b.vertical_m, b.along_m}) {
        out += ',';
        append_fixed(out, v, 5);
      }
    } else {
      out += ",,,";
    }
    for (double v : {a.lateral_m, a.vertical_m, a.along_m}) {
      out += ',';
      append_fixed(out, v, 5);
    }
    out += '\n';
    if (out.size() >= (1u << 20)) {
      file.write(out);
      out.clear();
    }
  }
  file.write(out);
  file.commit();
}

namespace {

void write_error_states(const std::filesystem::path& path, const nav::SolverResult& r, TrajectorySource& trajectory) {
  std::string out = "time_s,chainage_m";
  for (const nav::NamedSeries& s : r.states) {
    out += "," + s.name;
    if (!s.sigma.empty()) out += ",sigma_" + s.name;
  }
  out += "\n";
  std::optional<PoseCursor> cursor;
  if (trajectory.layout().chainage && trajectory.size() > 0) cursor.emplace(trajectory);
  for (std::size_t k = 0; k < r.state_time_s.size(); ++k) {
    const double t = r.state_time_s[k];
    double chainage = std::nan("");
    if (cursor) chainage = cursor->at(t).chainage_m;
    append_fixed(out, t, 4);
    out += ',';
    append_fixed(out, chainage, 4);
    for (const nav::NamedSeries& s : r.states) {
      fmt::format_to(std::back_inserter(out), ",{:.9g}", k < s.value.size() ? s.value[k] : std::nan(""));
      if (!s.sigma.empty()) {
        fmt::format_to(std::back_inserter(out), ",{:.9g}", k < s.sigma.size() ? s.sigma[k] : std::nan(""));
      }
    }
    out += '\n';
  }
  write_file_atomically(path, out);
}

// IMU roll against the inclinometer roll with its zero removed, at the inclinometer
// epochs, the static spans marked, and the roll after eq. 32 (Han 2022 Fig. 15).
void write_roll(const std::filesystem::path& path, const nav::RollDiagnostics& roll) {
  if (roll.time_s.empty()) return;
  std::string out = "time_s,imu_roll_deg,inclinometer_roll_deg,corrected_roll_deg,static\n";
  // At most ~20000 rows: a long survey's inclinometer stream is decimated.
  const std::size_t step = std::max<std::size_t>(1, roll.time_s.size() / 20000);
  for (std::size_t k = 0; k < roll.time_s.size(); k += step) {
    append_fixed(out, roll.time_s[k], 4);
    for (double v : {roll.imu_roll_rad[k], roll.inclinometer_roll_rad[k], roll.corrected_roll_rad[k]}) {
      out += ',';
      append_fixed(out, rad_to_deg(v), 6);
    }
    out += roll.is_static[k] ? ",1\n" : ",0\n";
  }
  write_file_atomically(path, out);
}

// Attitude before and after smoothing over a short window (Han 2022 Fig. 16).
void write_smoothing(const std::filesystem::path& path, const nav::SmoothingWindow& w) {
  if (w.time_s.empty()) return;
  std::string out =
      "time_s,heading_raw_deg,heading_smoothed_deg,pitch_raw_deg,pitch_smoothed_deg,roll_raw_deg,roll_smoothed_deg\n";
  for (std::size_t k = 0; k < w.time_s.size(); ++k) {
    const Attitude& r = w.raw[k];
    const Attitude& s = w.smoothed[k];
    append_fixed(out, w.time_s[k], 5);
    for (double v : {r.heading, s.heading, r.pitch, s.pitch, r.roll, s.roll}) {
      out += ',';
      append_fixed(out, rad_to_deg(v), 7);
    }
    out += '\n';
  }
  write_file_atomically(path, out);
}

}  // namespace

void write_diagnostics(const std::filesystem::path& folder, const nav::SolverResult& result,
                       const SpilledTrajectories& trajectories) {
  std::filesystem::create_directories(folder);
  // Four independent files, written side by side.
  tbb::parallel_invoke(
      [&] {
        if (trajectories.dead_reckoning.size() > 0)
          write_trajectory_csv(folder / "dead_reckoning.csv", *trajectories.open_dead_reckoning());
      },
      [&] {
        if (!result.states.empty()) write_error_states(folder / "error_states.csv", result, *trajectories.open_trajectory());
      },
      [&] {
        write_roll(folder / "roll.csv", result.roll);
        write_smoothing(folder / "attitude_smoothing.csv", result.attitude_smoothing);
      });
}

}  // namespace tmls::pipeline
