// Stage 5 of `tmls sections`: the files of OUT/sections (docs/formats.md#sections).
#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>

#include "tmls/analysis/dxf.hpp"
#include "tmls/analysis/sections.hpp"
#include "tmls/core/chainage.hpp"
#include "tmls/io/atomic_file.hpp"
#include "tmls/io/staged_folder.hpp"

namespace tmls::analysis {

namespace fs = std::filesystem;

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// A number with `decimals` (<= 9) by integer formatting, several times faster than
// fmt's "{:.Nf}" on the millions of values of the points files; the same digits except
// that a value rounding to zero has no minus sign.
void fixed(fmt::memory_buffer& b, double v, int decimals) {
  static constexpr long long kPow[] = {1, 10, 100, 1000, 10000, 100000, 1000000, 10000000, 100000000, 1000000000};
  if (!(std::abs(v) < 1e9)) {
    fmt::format_to(std::back_inserter(b), "{:.{}f}", v, decimals);
    return;
  }
  long long scaled = std::llround(v * static_cast<double>(kPow[decimals]));
  if (scaled < 0) {
    b.push_back('-');
    scaled = -scaled;
  }
  const fmt::format_int whole(scaled / kPow[decimals]);
  b.append(whole.data(), whole.data() + whole.size());
  if (decimals == 0) return;
  b.push_back('.');
  char digits[10];
  long long frac = scaled % kPow[decimals];
  for (int i = decimals - 1; i >= 0; --i) {
    digits[i] = static_cast<char>('0' + frac % 10);
    frac /= 10;
  }
  b.append(digits, digits + decimals);
}

// A number with `decimals`, or an empty field when not finite.
void num(fmt::memory_buffer& b, double v, int decimals) {
  if (std::isfinite(v)) fixed(b, v, decimals);
}

void sections_csv(const fs::path& dir, const SectionsRun& run) {
  fmt::memory_buffer b;
  fmt::format_to(std::back_inserter(b),
                 "chainage_m,points,centre_across_m,centre_up_m,radius_m,horizontal_diameter_m,vertical_diameter_m,"
                 "semi_major_m,semi_minor_m,major_axis_deg,ovality,rms_m,max_residual_m\n");
  for (const SectionResult& s : run.sections) {
    fmt::format_to(std::back_inserter(b), "{:.3f},{}", s.frame.chainage_m, s.fit.points);
    if (s.fit.status == SectionStatus::Ok) {
      const LiningFit& f = s.fit;
      for (double v : {f.circle.centre.x(), f.circle.centre.y(), f.circle.radius_m, f.horizontal_diameter_m,
                       f.vertical_diameter_m, f.ellipse.semi_major_m, f.ellipse.semi_minor_m}) {
        b.push_back(',');
        num(b, v, 5);
      }
      b.push_back(',');
      num(b, f.ellipse.major_axis_rad * kRadToDeg, 3);
      b.push_back(',');
      num(b, f.ovality(), 7);
      b.push_back(',');
      num(b, f.rms_m, 5);
      b.push_back(',');
      num(b, f.max_residual_m, 5);
      b.push_back('\n');
    } else {
      fmt::format_to(std::back_inserter(b), ",,,,,,,,,,,\n");
    }
  }
  write_file_atomically(dir / "sections.csv", std::string_view(b.data(), b.size()));
}

// Free text in a CSV field (no quoting: SPEC 2 CSV has none): commas become semicolons.
std::string csv_text(std::string text) {
  for (char& c : text)
    if (c == ',' || c == '\n' || c == '"') c = ';';
  return text;
}

void status_csv(const fs::path& dir, const SectionsRun& run) {
  fmt::memory_buffer b;
  fmt::format_to(std::back_inserter(b),
                 "chainage_m,status,points,lining_points,coverage_deg,invert,ellipse_centre_across_m,ellipse_centre_up_m,"
                 "origin_east_m,origin_north_m,origin_height_m,heading_deg,roll_deg,reason\n");
  for (const SectionResult& s : run.sections) {
    const bool ok = s.fit.status == SectionStatus::Ok;
    fmt::format_to(std::back_inserter(b), "{:.3f},{},{},{},", s.frame.chainage_m, status_name(s.fit.status), s.fit.points, s.fit.inliers);
    if (ok) num(b, s.fit.coverage_rad * kRadToDeg, 1);
    fmt::format_to(std::back_inserter(b), ",{},", ok ? (s.fit.invert_from_points ? "points" : "ellipse") : "");
    if (ok) fmt::format_to(std::back_inserter(b), "{:.5f},{:.5f}", s.fit.ellipse.centre.x(), s.fit.ellipse.centre.y());
    else b.push_back(',');
    fmt::format_to(std::back_inserter(b), ",{:.4f},{:.4f},{:.4f},{:.7f},{:.4f},{}\n", s.frame.origin_nav.x(), s.frame.origin_nav.y(),
                   s.frame.origin_nav.z(), s.frame.heading_rad * kRadToDeg, s.frame.roll_rad * kRadToDeg, csv_text(s.fit.reason));
  }
  write_file_atomically(dir / "section_status.csv", std::string_view(b.data(), b.size()));
}

void points_files(const fs::path& dir, const SectionsRun& run) {
  fs::create_directories(dir / "points");
  tbb::parallel_for(std::size_t{0}, run.sections.size(), [&](std::size_t k) {
    const SectionResult& s = run.sections[k];
    fmt::memory_buffer b;
    const bool design = !s.design_deviation_m.empty();
    fmt::format_to(std::back_inserter(b), "across_m,up_m,along_m,residual_m,lining{}\n", design ? ",design_deviation_m" : "");
    const bool ok = s.fit.status == SectionStatus::Ok;
    for (std::size_t i = 0; i < s.cut.points.size(); ++i) {
      const Vec2& p = s.cut.points[i];
      fixed(b, p.x(), 4);
      b.push_back(',');
      fixed(b, p.y(), 4);
      b.push_back(',');
      fixed(b, s.cut.along_m[i], 4);
      b.push_back(',');
      if (ok) num(b, s.fit.residual_m[i], 4);
      b.push_back(',');
      b.push_back(ok && s.fit.lining[i] ? '1' : '0');
      if (design) {
        b.push_back(',');
        num(b, s.design_deviation_m[i], 4);
      }
      b.push_back('\n');
    }
    write_file_atomically(dir / "points" / (format_chainage(s.frame.chainage_m) + ".csv"), std::string_view(b.data(), b.size()));
  });
}

void design_files(const fs::path& dir, const SectionsRun& run, std::size_t bins) {
  fmt::memory_buffer b, map;
  fmt::format_to(std::back_inserter(b),
                 "chainage_m,station_m,design_centre_across_m,design_centre_up_m,axis_offset_across_m,axis_offset_up_m,"
                 "deviation_mean_m,deviation_min_m,deviation_max_m\n");
  fmt::format_to(std::back_inserter(map), "chainage_m,angle_deg,deviation_m,points\n");
  for (const SectionResult& s : run.sections) {
    fmt::format_to(std::back_inserter(b), "{:.3f},", s.frame.chainage_m);
    if (!s.design_axis) {
      fmt::format_to(std::back_inserter(b), ",,,,,,,\n");
      continue;
    }
    const DesignAxis& a = *s.design_axis;
    num(b, a.station_m, 3);
    fmt::format_to(std::back_inserter(b), ",{:.5f},{:.5f},", a.centre.x(), a.centre.y());
    if (s.fit.status != SectionStatus::Ok) {
      fmt::format_to(std::back_inserter(b), ",,,,\n");
      continue;
    }
    const Vec2 offset = s.fit.circle.centre - a.centre;
    std::vector<double> sum(bins, 0.0);
    std::vector<std::size_t> count(bins, 0);
    double total = 0.0, lo = INFINITY, hi = -INFINITY;
    std::size_t n = 0;
    for (std::size_t i = 0; i < s.cut.points.size(); ++i) {
      const double d = s.design_deviation_m[i];
      if (!std::isfinite(d)) continue;
      const Vec2 q = s.cut.points[i] - a.centre;
      double ang = std::atan2(q.y(), q.x());
      if (ang < 0.0) ang += 2.0 * std::numbers::pi;
      const std::size_t k = std::min(bins - 1, static_cast<std::size_t>(ang / (2.0 * std::numbers::pi) * static_cast<double>(bins)));
      sum[k] += d;
      ++count[k];
      total += d;
      lo = std::min(lo, d);
      hi = std::max(hi, d);
      ++n;
    }
    fmt::format_to(std::back_inserter(b), "{:.5f},{:.5f},", offset.x(), offset.y());
    num(b, n ? total / static_cast<double>(n) : NAN, 5);
    b.push_back(',');
    num(b, n ? lo : NAN, 5);
    b.push_back(',');
    num(b, n ? hi : NAN, 5);
    b.push_back('\n');
    for (std::size_t k = 0; k < bins; ++k) {
      if (!count[k]) continue;
      fmt::format_to(std::back_inserter(map), "{:.3f},{:.2f},{:.5f},{}\n", s.frame.chainage_m,
                     (static_cast<double>(k) + 0.5) * 360.0 / static_cast<double>(bins), sum[k] / static_cast<double>(count[k]), count[k]);
    }
  }
  write_file_atomically(dir / "design.csv", std::string_view(b.data(), b.size()));
  write_file_atomically(dir / "deviation_map.csv", std::string_view(map.data(), map.size()));
}

void clearance_files(const fs::path& dir, const SectionsRun& run) {
  fmt::memory_buffer b, v, env;
  fmt::format_to(std::back_inserter(b),
                 "chainage_m,roll_deg,points,min_clearance_m,across_m,up_m,track_across_m,above_rail_m,violations\n");
  fmt::format_to(std::back_inserter(v), "chainage_m,across_m,up_m,track_across_m,above_rail_m,clearance_m\n");
  for (const SectionResult& s : run.sections) {
    const SectionClearance& c = *s.clearance;
    fmt::format_to(std::back_inserter(b), "{:.3f},{:.4f},{},", s.frame.chainage_m, s.frame.roll_rad * kRadToDeg, c.points);
    if (c.points) {
      fmt::format_to(std::back_inserter(b), "{:.5f},{:.4f},{:.4f},{:.4f},{:.4f},{}\n", c.min_clearance_m, c.where_section.x(),
                     c.where_section.y(), c.where_track.x(), c.where_track.y(), c.violations.size());
    } else {
      fmt::format_to(std::back_inserter(b), ",,,,,0\n");
    }
    for (const ClearanceViolation& x : c.violations) {
      fmt::format_to(std::back_inserter(v), "{:.3f},{:.4f},{:.4f},{:.4f},{:.4f},{:.5f}\n", s.frame.chainage_m, x.section.x(),
                     x.section.y(), x.track.x(), x.track.y(), x.clearance_m);
    }
  }
  fmt::format_to(std::back_inserter(env), "across_m,above_rail_m\n");
  for (const Vec2& p : run.envelope->vertices) fmt::format_to(std::back_inserter(env), "{:.5f},{:.5f}\n", p.x(), p.y());
  write_file_atomically(dir / "clearance.csv", std::string_view(b.data(), b.size()));
  write_file_atomically(dir / "clearance_violations.csv", std::string_view(v.data(), v.size()));
  write_file_atomically(dir / "envelope.csv", std::string_view(env.data(), env.size()));
}

void summary_json(const fs::path& dir, const SectionsRun& run) {
  nlohmann::ordered_json j;
  j["thickness_m"] = run.thickness_m;
  std::map<std::string, int> counts;
  for (const SectionResult& s : run.sections) ++counts[status_name(s.fit.status)];
  j["sections"] = run.sections.size();
  j["status"] = counts;
  if (run.design) {
    j["design"] = {{"file", run.design->file.string()},
                   {"radius_m", run.design->radius_m},
                   {"axis_height_m", run.design->axis_height_m},
                   {"alignment", run.design->alignment ? run.design->alignment->name : ""},
                   {"profile", run.design->alignment && run.design->alignment->has_profile()}};
  } else {
    j["design"] = nullptr;
  }
  j["envelope"] = run.envelope.has_value();
  write_file_atomically(dir / "sections.json", j.dump(2) + "\n");
}

}  // namespace

void write_sections(const fs::path& out_dir, const SectionsRun& run, const SectionsOptions& options) {
  StagedFolder folder(out_dir / "sections", "sections.csv");
  const fs::path& stage = folder.path();
  sections_csv(stage, run);
  status_csv(stage, run);
  points_files(stage, run);
  if (run.design) design_files(stage, run, options.map_bins);
  if (run.envelope) clearance_files(stage, run);
  write_sections_dxf(stage / "sections.dxf", run);
  summary_json(stage, run);
  folder.commit();
}

}  // namespace tmls::analysis
