// Scanner-time spans near the surveyed targets (target_windows.hpp).
#include "tmls/scan/target_windows.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

#include "tmls/core/angles.hpp"

namespace tmls::scan {

bool TargetWindowOptions::validate(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(half_length_m > 0.0) || !std::isfinite(half_length_m)) return fail("target windows: half_length_m must be > 0");
  if (!(growth_per_m >= 0.0) || !std::isfinite(growth_per_m)) return fail("target windows: growth_per_m must be >= 0");
  if (!(max_target_offset_m > 0.0) || !std::isfinite(max_target_offset_m)) {
    return fail("target windows: max_target_offset_m must be > 0");
  }
  if (lead_in_matches < 2) return fail("target windows: lead_in_matches must be at least 2");
  if (!(pair_max_rotation_deg >= 0.0) || !(pair_max_rotation_deg < 90.0)) {
    return fail("target windows: pair_max_rotation_deg must be in [0, 90)");
  }
  if (local_neighbours < 1) return fail("target windows: local_neighbours must be at least 1");
  return true;
}

namespace {

// Neighbours spread less than this horizontally give no rotation (as in the matching).
constexpr double kMinSpreadForRotationM = 1.0;

// p_coarse = A^-1 (p_control).
Vec3 to_coarse(const HorizontalRigid& A, const Vec3& q) {
  const Vec3 d = q - A.translation;
  const double c = std::cos(A.rotation_rad), s = std::sin(A.rotation_rad);
  return Vec3(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
}

// The transform of the matched targets nearest to `q`, and the distance to the nearest.
HorizontalRigid local_alignment(const Vec3& q, const std::vector<Target>& targets,
                                const std::vector<MatchedTarget>& matched, const HorizontalRigid& fallback,
                                int neighbours, double* nearest_m) {
  std::vector<std::pair<double, std::size_t>> by_distance;
  by_distance.reserve(matched.size());
  for (std::size_t m = 0; m < matched.size(); ++m) {
    by_distance.emplace_back(horizontal_distance(q, targets[matched[m].target].position_nav), m);
  }
  const std::size_t n = std::min(by_distance.size(), static_cast<std::size_t>(neighbours));
  std::partial_sort(by_distance.begin(), by_distance.begin() + static_cast<std::ptrdiff_t>(n), by_distance.end());
  *nearest_m = by_distance.front().first;
  std::vector<Vec3> from, to;
  for (std::size_t k = 0; k < n; ++k) {
    from.push_back(matched[by_distance[k].second].centre_coarse);
    to.push_back(targets[matched[by_distance[k].second].target].position_nav);
  }
  double spread = 0.0;
  for (std::size_t k = 1; k < n; ++k) spread = std::max(spread, horizontal_distance(to[k], to[0]));
  if (spread >= kMinSpreadForRotationM) return fit_horizontal(from, to);
  // No rotation to be had from them: the fallback's, with their mean shift.
  HorizontalRigid A = fallback;
  Vec3 shift = Vec3::Zero();
  for (std::size_t k = 0; k < n; ++k) shift += to[k] - (A.apply(from[k]) - A.translation);
  A.translation = shift / static_cast<double>(n);
  return A;
}

}  // namespace

std::vector<TimeSpan> plan_target_windows(const Trajectory& coarse, double scanner_time_offset_s,
                                          const std::vector<Target>& targets, const std::vector<MatchedTarget>& matched,
                                          const HorizontalRigid& fallback, const TargetWindowOptions& options) {
  if (coarse.size() < 2 || targets.empty() || matched.empty()) return {};
  struct Place {
    Vec3 c;          // the target in the coarse frame
    double along_m;  // window half-length along the track
  };
  std::vector<Place> places;
  double longest = 0.0;
  for (const Target& t : targets) {
    double nearest = 0.0;
    const HorizontalRigid A =
        local_alignment(t.position_nav, targets, matched, fallback, options.local_neighbours, &nearest);
    places.push_back({to_coarse(A, t.position_nav), options.half_length_m + options.growth_per_m * nearest});
    longest = std::max(longest, places.back().along_m);
  }
  // The places hashed on a horizontal grid of cells no smaller than the reach of any
  // window (the half-diagonal of its rectangle), so that an epoch need look at its own
  // cell and the eight around it.
  const double cell = std::hypot(longest, options.max_target_offset_m);
  auto cell_of = [&](double v) { return static_cast<std::int64_t>(std::floor(v / cell)); };
  auto key = [](std::int64_t x, std::int64_t y) { return x * 73856093LL ^ y * 19349663LL; };
  std::unordered_map<std::int64_t, std::vector<std::size_t>> grid;
  for (std::size_t j = 0; j < places.size(); ++j) {
    grid[key(cell_of(places[j].c.x()), cell_of(places[j].c.y()))].push_back(j);
  }
  // The places in an epoch's cell and the eight around it, gathered again only when
  // the epoch moves to another cell (the epochs are millimetres apart, the cells metres).
  std::vector<std::size_t> near;
  std::int64_t near_x = 0, near_y = 0;
  bool near_valid = false;
  auto in_window = [&](std::size_t k) {
    const Vec3& p = coarse.position_nav[k];
    const std::int64_t cx = cell_of(p.x()), cy = cell_of(p.y());
    if (!near_valid || cx != near_x || cy != near_y) {
      near.clear();
      for (std::int64_t dx = -1; dx <= 1; ++dx) {
        for (std::int64_t dy = -1; dy <= 1; ++dy) {
          const auto it = grid.find(key(cx + dx, cy + dy));
          if (it != grid.end()) near.insert(near.end(), it->second.begin(), it->second.end());
        }
      }
      near_x = cx;
      near_y = cy;
      near_valid = true;
    }
    if (near.empty()) return false;
    const double h = coarse.attitude[k].heading;
    const double fe = std::sin(h), fn = std::cos(h);  // forward, clockwise from North (SPEC 1)
    for (std::size_t j : near) {
      const double de = places[j].c.x() - p.x(), dn = places[j].c.y() - p.y();
      if (std::fabs(de * fe + dn * fn) <= places[j].along_m &&
          std::fabs(de * fn - dn * fe) <= options.max_target_offset_m) {
        return true;
      }
    }
    return false;
  };
  // Runs of epochs in a window, widened to the epochs either side (the scan between
  // epochs belongs to both).
  std::vector<TimeSpan> spans;
  const std::size_t n = coarse.size();
  for (std::size_t k = 0; k < n;) {
    if (!in_window(k)) {
      ++k;
      continue;
    }
    const std::size_t first = k;
    while (k < n && in_window(k)) ++k;
    const double begin = coarse.time_s[first > 0 ? first - 1 : 0];
    const double end = coarse.time_s[k < n ? k : n - 1];
    spans.push_back({begin - scanner_time_offset_s, end - scanner_time_offset_s});
  }
  return merge_spans(std::move(spans));
}

std::optional<std::array<std::size_t, 2>> pair_with_heading(const std::vector<Target>& targets,
                                                            const Vec3& first_coarse, const Vec3& second_coarse,
                                                            const MatchOptions& match,
                                                            const TargetWindowOptions& options) {
  if (!(options.pair_max_rotation_deg > 0.0)) return std::nullopt;
  const Vec3 d_coarse = second_coarse - first_coarse;
  const double length = std::hypot(d_coarse.x(), d_coarse.y());
  if (!(length >= match.min_pair_distance_m)) return std::nullopt;
  const double tolerance = match.pair_tolerance_m + match.pair_tolerance_rel * length;
  const double max_rotation = deg_to_rad(options.pair_max_rotation_deg);
  std::optional<std::array<std::size_t, 2>> found;
  for (std::size_t a = 0; a < targets.size(); ++a) {
    for (std::size_t b = 0; b < targets.size(); ++b) {
      if (a == b) continue;
      const Vec3 d = targets[b].position_nav - targets[a].position_nav;
      if (std::fabs(std::hypot(d.x(), d.y()) - length) > tolerance) continue;
      if (std::fabs(d.z() - d_coarse.z()) > tolerance) continue;
      // The rotation about Up taking the centres' direction onto the targets'.
      const double rotation = std::atan2(d_coarse.x() * d.y() - d_coarse.y() * d.x(),
                                         d_coarse.x() * d.x() + d_coarse.y() * d.y());
      if (std::fabs(rotation) > max_rotation) continue;
      if (found) return std::nullopt;  // a second pair fits: ambiguous
      found = std::array<std::size_t, 2>{a, b};
    }
  }
  return found;
}

std::vector<TimeSpan> merge_spans(std::vector<TimeSpan> spans) {
  std::sort(spans.begin(), spans.end(), [](const TimeSpan& a, const TimeSpan& b) { return a.begin_s < b.begin_s; });
  std::vector<TimeSpan> out;
  for (const TimeSpan& s : spans) {
    if (!out.empty() && s.begin_s <= out.back().end_s) {
      out.back().end_s = std::max(out.back().end_s, s.end_s);
    } else {
      out.push_back(s);
    }
  }
  return out;
}

bool spans_cover(const std::vector<TimeSpan>& read, const std::vector<TimeSpan>& needed) {
  for (const TimeSpan& s : needed) {
    const bool inside = std::any_of(read.begin(), read.end(),
                                    [&](const TimeSpan& r) { return r.begin_s <= s.begin_s && s.end_s <= r.end_s; });
    if (!inside) return false;
  }
  return true;
}

}  // namespace tmls::scan
