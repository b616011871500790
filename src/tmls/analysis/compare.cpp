#include "tmls/analysis/compare.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "tmls/core/chainage.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/atomic_file.hpp"
#include "tmls/io/csv.hpp"

namespace tmls::analysis {

namespace fs = std::filesystem;

Vec3 StoredSection::across_nav() const { return {-std::cos(heading_rad), std::sin(heading_rad), 0.0}; }

std::vector<StoredSection> read_stored_sections(const fs::path& out_dir) {
  const fs::path dir = out_dir / "sections";
  const fs::path csv_path = dir / "sections.csv", status_path = dir / "section_status.csv";
  for (const fs::path& p : {csv_path, status_path}) {
    if (!fs::exists(p)) throw InputError(p.string(), 0, "", "no such file (run `tmls sections` on this output folder first)");
  }
  std::map<long long, StoredSection> by_mm;
  auto key = [](double c) { return std::llround(c * 1000.0); };
  {
    CsvReader csv(status_path, {"chainage_m", "status", "origin_east_m", "origin_north_m", "origin_height_m", "heading_deg",
                                "ellipse_centre_across_m", "ellipse_centre_up_m"});
    while (csv.next()) {
      StoredSection s;
      s.chainage_m = csv.number(0);
      s.status = std::string(csv.text(1));
      s.ok = s.status == "ok";
      s.origin_nav = Vec3(csv.number(2), csv.number(3), csv.number(4));
      s.heading_rad = csv.number(5) * std::numbers::pi / 180.0;
      if (s.ok) s.ellipse_centre = Vec2(csv.number(6), csv.number(7));
      by_mm[key(s.chainage_m)] = s;
    }
  }
  CsvReader csv(csv_path, {"chainage_m", "centre_across_m", "centre_up_m", "radius_m", "horizontal_diameter_m",
                           "vertical_diameter_m", "ovality"});
  while (csv.next()) {
    auto it = by_mm.find(key(csv.number(0)));
    if (it == by_mm.end()) csv.fail(0, "this chainage is not in section_status.csv");
    StoredSection& s = it->second;
    if (!s.ok) continue;
    for (std::size_t k = 1; k <= 6; ++k) {
      if (csv.is_empty(k)) {
        s.ok = false;  // e.g. a diameter the points could not give
        s.status = "incomplete";
      }
    }
    if (!s.ok) continue;
    s.centre = Vec2(csv.number(1), csv.number(2));
    s.radius_m = csv.number(3);
    s.horizontal_diameter_m = csv.number(4);
    s.vertical_diameter_m = csv.number(5);
    s.ovality = csv.number(6);
  }
  std::vector<StoredSection> out;
  for (auto& [k, s] : by_mm) out.push_back(s);
  return out;
}

std::vector<Vec2> read_lining_points(const fs::path& out_dir, double chainage_m) {
  const fs::path p = out_dir / "sections" / "points" / (format_chainage(chainage_m) + ".csv");
  if (!fs::exists(p)) throw InputError(p.string(), 0, "", "no such file (the points of a section)");
  CsvReader csv(p, {"across_m", "up_m", "lining"});
  std::vector<Vec2> out;
  while (csv.next()) {
    if (csv.text(2) == "1") out.emplace_back(csv.number(0), csv.number(1));
  }
  return out;
}

namespace {

// Mean distance from `centre` per angle bin (NaN where too few points).
std::vector<double> mean_radius_by_bin(const std::vector<Vec2>& points, const Vec2& centre, const CompareOptions& o) {
  std::vector<double> sum(o.bins, 0.0);
  std::vector<std::size_t> n(o.bins, 0);
  for (const Vec2& p : points) {
    const Vec2 d = p - centre;
    double a = std::atan2(d.y(), d.x());
    if (a < 0.0) a += 2.0 * std::numbers::pi;
    const std::size_t k = std::min(o.bins - 1, static_cast<std::size_t>(a / (2.0 * std::numbers::pi) * static_cast<double>(o.bins)));
    sum[k] += d.norm();
    ++n[k];
  }
  std::vector<double> out(o.bins, NAN);
  for (std::size_t k = 0; k < o.bins; ++k)
    if (n[k] >= o.min_points_per_bin) out[k] = sum[k] / static_cast<double>(n[k]);
  return out;
}

}  // namespace

std::vector<SectionChange> compare_surveys(const fs::path& out_a, const fs::path& out_b, const CompareOptions& o) {
  const std::vector<StoredSection> a = read_stored_sections(out_a);
  const std::vector<StoredSection> b = read_stored_sections(out_b);
  std::map<long long, const StoredSection*> b_by_mm;
  for (const StoredSection& s : b) b_by_mm[std::llround(s.chainage_m * 1000.0)] = &s;
  std::vector<SectionChange> out;
  std::size_t matched = 0;
  for (const StoredSection& sa : a) {
    SectionChange c;
    c.chainage_m = sa.chainage_m;
    const auto it = b_by_mm.find(std::llround(sa.chainage_m * 1000.0));
    if (it == b_by_mm.end()) {
      c.status = "missing_in_b";
      out.push_back(c);
      continue;
    }
    ++matched;
    const StoredSection& sb = *it->second;
    if (!sa.ok || !sb.ok) {
      c.status = !sa.ok ? "not_fitted_a" : "not_fitted_b";
      out.push_back(c);
      continue;
    }
    c.status = "ok";
    c.horizontal_a_m = sa.horizontal_diameter_m;
    c.horizontal_b_m = sb.horizontal_diameter_m;
    c.vertical_a_m = sa.vertical_diameter_m;
    c.vertical_b_m = sb.vertical_diameter_m;
    c.radius_change_m = sb.radius_m - sa.radius_m;
    c.ovality_change = sb.ovality - sa.ovality;
    // Axis shift: both ellipse centres in n, B's expressed in A's section frame.
    c.axis_shift = sa.from_nav(sb.to_nav(sb.ellipse_centre)) - sa.ellipse_centre;
    // Radial change round A's ellipse centre, B's points carried into A's frame.
    std::vector<Vec2> pb = read_lining_points(out_b, sb.chainage_m);
    for (Vec2& p : pb) p = sa.from_nav(sb.to_nav(p));
    const std::vector<double> ra = mean_radius_by_bin(read_lining_points(out_a, sa.chainage_m), sa.ellipse_centre, o);
    const std::vector<double> rb = mean_radius_by_bin(pb, sa.ellipse_centre, o);
    double sum = 0.0, lo = INFINITY, hi = -INFINITY;
    std::size_t n = 0;
    for (std::size_t k = 0; k < o.bins; ++k) {
      if (!std::isfinite(ra[k]) || !std::isfinite(rb[k])) continue;
      const double d = rb[k] - ra[k];
      c.radial_by_angle.push_back({(static_cast<double>(k) + 0.5) * 2.0 * std::numbers::pi / static_cast<double>(o.bins), d});
      sum += d;
      lo = std::min(lo, d);
      hi = std::max(hi, d);
      ++n;
    }
    if (n) {
      c.radial_mean_m = sum / static_cast<double>(n);
      c.radial_min_m = lo;
      c.radial_max_m = hi;
    }
    out.push_back(c);
  }
  if (matched == 0) {
    throw InputError((out_b / "sections" / "sections.csv").string(), 0, "chainage_m",
                     "no section at the chainages of " + (out_a / "sections" / "sections.csv").string() +
                         " (run `tmls sections` on both with the same --at or --every)");
  }
  return out;
}

void write_compare_csv(const fs::path& dir, const std::vector<SectionChange>& changes, const fs::path& out_a, const fs::path& out_b) {
  auto num = [](fmt::memory_buffer& b, double v, int decimals) {
    b.push_back(',');
    if (std::isfinite(v)) fmt::format_to(std::back_inserter(b), "{:.{}f}", v, decimals);
  };
  fmt::memory_buffer b, map;
  fmt::format_to(std::back_inserter(b), "# A = {}\n# B = {}\n", out_a.string(), out_b.string());
  fmt::format_to(std::back_inserter(b),
                 "chainage_m,status,horizontal_diameter_a_m,horizontal_diameter_b_m,horizontal_diameter_change_m,"
                 "vertical_diameter_a_m,vertical_diameter_b_m,vertical_diameter_change_m,radius_change_m,ovality_change,"
                 "axis_shift_across_m,axis_shift_up_m,radial_change_mean_m,radial_change_min_m,radial_change_max_m\n");
  fmt::format_to(std::back_inserter(map), "chainage_m,angle_deg,radial_change_m\n");
  for (const SectionChange& c : changes) {
    fmt::format_to(std::back_inserter(b), "{:.3f},{}", c.chainage_m, c.status);
    for (double v : {c.horizontal_a_m, c.horizontal_b_m, c.horizontal_b_m - c.horizontal_a_m, c.vertical_a_m, c.vertical_b_m,
                     c.vertical_b_m - c.vertical_a_m, c.radius_change_m}) {
      num(b, v, 5);
    }
    num(b, c.ovality_change, 7);
    for (double v : {c.axis_shift.x(), c.axis_shift.y(), c.radial_mean_m, c.radial_min_m, c.radial_max_m}) num(b, v, 5);
    b.push_back('\n');
    for (const auto& [angle, d] : c.radial_by_angle) {
      fmt::format_to(std::back_inserter(map), "{:.3f},{:.2f},{:.5f}\n", c.chainage_m, angle * 180.0 / std::numbers::pi, d);
    }
  }
  write_file_atomically(dir / "compare.csv", std::string_view(b.data(), b.size()));
  write_file_atomically(dir / "compare_map.csv", std::string_view(map.data(), map.size()));
}

}  // namespace tmls::analysis
