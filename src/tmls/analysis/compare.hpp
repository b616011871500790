#pragma once
// Change between two surveys of one tunnel (docs/analysis.md#change-between-surveys):
// the sections of OUT_A/sections and OUT_B/sections at the same chainages (within
// 1 mm), the change (B - A) of the tape diameters, radius and ovality, the shift of
// the axis (the fitted ellipse's centre: a circle fitted to an oval ring without its
// invert moves with the ovality), and the radial change round the lining. Both folders are read,
// nothing else: run `tmls sections` on each first (same --at / --every).
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "tmls/analysis/section_frame.hpp"

namespace tmls::analysis {

// One section as `tmls sections` wrote it.
struct StoredSection {
  double chainage_m = 0.0;
  bool ok = false;
  std::string status;
  Vec2 centre = Vec2::Zero();           // circle
  Vec2 ellipse_centre = Vec2::Zero();   // the axis for the change: unbiased on an oval ring
  double radius_m = 0.0, horizontal_diameter_m = 0.0, vertical_diameter_m = 0.0, ovality = 0.0;
  Vec3 origin_nav = Vec3::Zero();
  double heading_rad = 0.0;
  Vec3 across_nav() const;
  Vec3 to_nav(const Vec2& p) const { return origin_nav + p.x() * across_nav() + Vec3(0.0, 0.0, p.y()); }
  Vec2 from_nav(const Vec3& p) const {
    const Vec3 d = p - origin_nav;
    return {d.dot(across_nav()), d.z()};
  }
};

// OUT/sections/sections.csv and section_status.csv. InputError naming what is missing.
std::vector<StoredSection> read_stored_sections(const std::filesystem::path& out_dir);
// The lining points of one section (points/<chainage>.csv).
std::vector<Vec2> read_lining_points(const std::filesystem::path& out_dir, double chainage_m);

struct SectionChange {
  double chainage_m = 0.0;
  std::string status;             // "ok", "missing_in_b", "not_fitted_a", "not_fitted_b"
  double horizontal_a_m = NAN, horizontal_b_m = NAN, vertical_a_m = NAN, vertical_b_m = NAN;
  double radius_change_m = NAN, ovality_change = NAN;
  Vec2 axis_shift = Vec2::Constant(NAN);   // B's ellipse centre - A's, in A's section frame
  double radial_mean_m = NAN, radial_min_m = NAN, radial_max_m = NAN;
  std::vector<std::pair<double, double>> radial_by_angle;   // (angle rad from across, change m)
  bool ok() const { return status == "ok"; }
};

struct CompareOptions {
  std::size_t bins = 72;          // radial change map: bins round the lining (5 deg)
  std::size_t min_points_per_bin = 3;
};

std::vector<SectionChange> compare_surveys(const std::filesystem::path& out_a, const std::filesystem::path& out_b,
                                           const CompareOptions& options = {});

// dir/compare.csv and dir/compare_map.csv (files: docs/formats.md#compare).
void write_compare_csv(const std::filesystem::path& dir, const std::vector<SectionChange>& changes,
                       const std::filesystem::path& out_a, const std::filesystem::path& out_b);

}  // namespace tmls::analysis
