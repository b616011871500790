#include "tmls/io/survey_summary.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "tmls/core/angles.hpp"
#include "tmls/core/chainage.hpp"

namespace tmls {

void ScanProfileCounter::add(std::span<const LasPoint> points) {
  constexpr float kSmallStepDeg = 10.0f;
  for (const LasPoint& p : points) {
    if (points_ == 0) {
      begin_s_ = p.gps_time;
      profile_start_s_.push_back(p.gps_time);
    } else {
      if (p.gps_time < end_s_) ++time_reversals_;
      const float step = p.scan_angle_deg - previous_angle_;
      if (std::abs(step) < kSmallStepDeg) {
        if (step > 0.0f) ++rising_steps_;
        if (step < 0.0f) ++falling_steps_;
      } else {
        const bool rising = rising_steps_ >= falling_steps_;
        const bool against = rising ? step < 0.0f : step > 0.0f;
        if (against && std::abs(step) > wrap_threshold_deg_) profile_start_s_.push_back(p.gps_time);
      }
    }
    previous_angle_ = p.scan_angle_deg;
    end_s_ = p.gps_time;
    ++points_;
  }
}

ScanSummary summarize_scan(const std::filesystem::path& las_path, Feedback& feedback, double gap_factor) {
  LasReader reader(las_path);
  ScanSummary s;
  s.path = las_path;
  s.header = reader.header();
  ScanProfileCounter counter;
  ProgressScope progress(feedback, "reading " + las_path.filename().string(), s.header.point_count);
  std::vector<LasPoint> chunk;
  while (reader.read(chunk, 1 << 18) > 0) {
    counter.add(chunk);
    progress.update(reader.points_read());
  }
  s.points = counter.points();
  s.profiles = counter.profiles();
  s.begin_s = counter.begin_s();
  s.end_s = counter.end_s();
  s.time_reversals = counter.time_reversals();
  const auto& starts = counter.profile_start_times();
  s.median_profile_period_s = median_interval(starts);
  if (s.median_profile_period_s > 0.0) s.gaps = find_gaps(starts, gap_factor * s.median_profile_period_s);
  return s;
}

SurveySummary summarize_survey(const SurveyConfig& config, Feedback& feedback) {
  SurveySummary s;
  s.config = config;
  const SurveyData data = read_survey_data(config, feedback);
  s.imu = summarize_series(data.imu.time_s);
  s.odometer = summarize_series(data.odometer.time_s);
  const auto& d = data.odometer.distance_m;
  if (!d.empty()) {
    s.odometer_min_m = *std::min_element(d.begin(), d.end());
    s.odometer_max_m = *std::max_element(d.begin(), d.end());
    s.odometer_first_m = d.front();
    s.odometer_last_m = d.back();
  }
  s.static_spans = find_static_spans(data.odometer);
  if (data.inclinometer) {
    s.has_inclinometer = true;
    s.inclinometer = summarize_series(data.inclinometer->time_s);
  }
  if (data.reference) {
    s.has_reference = true;
    s.reference = summarize_series(data.reference->time_s);
  }
  for (const auto& t : data.targets) (t.role == TargetRole::Control ? s.control_ids : s.check_ids).push_back(t.id);
  s.target_observations = data.target_observations.size();
  s.position_fixes = data.position_fixes.size();
  for (const auto& scan : config.files.scan) s.scans.push_back(summarize_scan(scan, feedback));
  return s;
}

namespace {

std::string span_text(double begin_s, double end_s) {
  return fmt::format("{:.3f} .. {:.3f} s ({:.3f} s)", begin_s, end_s, end_s - begin_s);
}

void series_lines(std::string& out, const char* name, const SeriesSummary& s, const std::filesystem::path& file) {
  out += fmt::format("  {:<13}{:>9} samples  {:8.1f} Hz  {}  {}\n", name, s.samples, s.rate_hz(),
                     span_text(s.begin_s, s.end_s), file.filename().string());
  if (s.gaps.empty()) return;
  out += fmt::format("    {} gap{} longer than 5 sample intervals ({:.4f} s):\n", s.gaps.size(),
                     s.gaps.size() == 1 ? "" : "s", 5 * s.median_interval_s);
  const std::size_t shown = std::min<std::size_t>(s.gaps.size(), 10);
  for (std::size_t i = 0; i < shown; ++i) {
    out += fmt::format("      {:.4f} .. {:.4f} s ({:.4f} s)\n", s.gaps[i].begin_s, s.gaps[i].end_s,
                       s.gaps[i].duration_s());
  }
  if (shown < s.gaps.size()) out += fmt::format("      ... and {} more\n", s.gaps.size() - shown);
}

std::string join(const std::vector<std::string>& ids) {
  std::string out;
  for (const auto& id : ids) out += (out.empty() ? "" : " ") + id;
  return out;
}

}  // namespace

std::string format_survey_summary(const SurveySummary& s) {
  const SurveyConfig& c = s.config;
  std::string out;
  out += fmt::format("survey {}  ({})\n", c.survey.name, c.toml_path.string());
  out += fmt::format("  crs: {}\n", c.survey.crs.empty() ? "local grid" : c.survey.crs.substr(0, 60));
  out += fmt::format("  start chainage {}, direction {:+d}, grid convergence {:.4f} deg, scale factor {}\n",
                     format_chainage(c.survey.start_chainage_m), c.survey.chainage_direction,
                     rad_to_deg(c.survey.grid_convergence_rad), c.survey.grid_scale_factor);
  out += "\nsensors (survey time)\n";
  series_lines(out, "imu", s.imu, c.files.imu);
  series_lines(out, "odometer", s.odometer, c.files.odometer);
  if (s.has_inclinometer) {
    series_lines(out, "inclinometer", s.inclinometer, c.files.inclinometer);
  } else {
    out += "  inclinometer  none\n";
  }
  if (s.has_reference) series_lines(out, "reference", s.reference, c.files.reference);
  out += fmt::format("  odometer distance {:.3f} .. {:.3f} m (first {:.3f}, last {:.3f}, travelled {:.3f} m)\n",
                     s.odometer_min_m, s.odometer_max_m, s.odometer_first_m, s.odometer_last_m,
                     s.odometer_last_m - s.odometer_first_m);

  out += fmt::format("\nstatic spans (odometer within 2 mm for 3 s or more): {}\n", s.static_spans.size());
  for (const auto& span : s.static_spans) out += fmt::format("  {}\n", span_text(span.begin_s, span.end_s));

  out += fmt::format("\ntargets: {} control, {} check  ({})\n", s.control_ids.size(), s.check_ids.size(),
                     c.files.targets.filename().string());
  if (!s.control_ids.empty()) out += fmt::format("  control: {}\n", join(s.control_ids));
  if (!s.check_ids.empty()) out += fmt::format("  check:   {}\n", join(s.check_ids));
  if (!c.files.target_observations.empty()) {
    out += fmt::format("  target observations: {}\n", s.target_observations);
  } else {
    out += "  target observations: none (extracted from the scan)\n";
  }
  if (!c.files.position_fixes.empty()) out += fmt::format("  position fixes: {}\n", s.position_fixes);

  const double offset = c.calibration.scanner_time_offset_s;
  std::uint64_t total_points = 0, total_profiles = 0;
  out += fmt::format("\nscans: {} file{}\n", s.scans.size(), s.scans.size() == 1 ? "" : "s");
  for (const auto& scan : s.scans) {
    total_points += scan.points;
    total_profiles += scan.profiles;
    const LasHeaderInfo& h = scan.header;
    out += fmt::format("  {}  LAS {}.{} format {}, {} bytes/point{}{}\n", scan.path.filename().string(),
                       h.version_major, h.version_minor, h.point_format, h.point_record_length,
                       h.has_chainage ? ", chainage extra bytes" : "", h.wkt.empty() ? "" : ", WKT");
    out += fmt::format("    points {}  profiles {}  ({:.0f} points/profile, {:.1f} profiles/s)\n", scan.points,
                       scan.profiles, scan.profiles ? double(scan.points) / double(scan.profiles) : 0.0,
                       scan.profile_rate_hz());
    if (scan.points == 0) continue;
    out += fmt::format("    bounds  x {:.4f} .. {:.4f}  y {:.4f} .. {:.4f}  z {:.4f} .. {:.4f} m\n", h.min.x(),
                       h.max.x(), h.min.y(), h.max.y(), h.min.z(), h.max.z());
    const double b = scan.begin_s + offset, e = scan.end_s + offset;
    out += fmt::format("    time    {} (survey time)\n", span_text(b, e));
    // Time coverage: the IMU and the odometer must cover the scan (SPEC 2 time base).
    const double lo = std::max(s.imu.begin_s, s.odometer.begin_s);
    const double hi = std::min(s.imu.end_s, s.odometer.end_s);
    if (b >= lo && e <= hi) {
      out += "    covered by the imu and odometer\n";
    } else {
      out += fmt::format("    NOT covered by the imu and odometer ({}): {:.3f} s before, {:.3f} s after\n",
                         span_text(lo, hi), std::max(0.0, lo - b), std::max(0.0, e - hi));
    }
    if (!scan.gaps.empty()) {
      out += fmt::format("    {} gap{} longer than 5 profile periods:\n", scan.gaps.size(), scan.gaps.size() == 1 ? "" : "s");
      for (std::size_t i = 0; i < std::min<std::size_t>(scan.gaps.size(), 10); ++i) {
        out += fmt::format("      {}\n", span_text(scan.gaps[i].begin_s + offset, scan.gaps[i].end_s + offset));
      }
    }
    if (scan.time_reversals > 0) {
      out += fmt::format("    WARNING: {} points are earlier than the point before them (SPEC 2: time order)\n",
                         scan.time_reversals);
    }
  }
  if (s.scans.size() > 1) out += fmt::format("  total: {} points, {} profiles\n", total_points, total_profiles);
  return out;
}

}  // namespace tmls
