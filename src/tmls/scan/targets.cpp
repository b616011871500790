#include "tmls/scan/targets.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <list>
#include <memory>
#include <stdexcept>

#include "tmls/core/error.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/scan_time_base.hpp"
#include "tmls/scan/georeference.hpp"

namespace tmls::scan {

bool ExtractionOptions::validate(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (min_points < 6) return fail("target extraction: min_points must be at least 6");
  if (min_profiles < 3) return fail("target extraction: min_profiles must be at least 3");
  if (!(link_factor > 0.0)) return fail("target extraction: link_factor must be > 0");
  if (!(close_gap_s > 0.0) || !(close_distance_m >= 0.0)) return fail("target extraction: bad closing rule");
  if (chunk_points < 1024) return fail("target extraction: chunk_points must be at least 1024");
  if (!(match.gate_m > 0.0)) return fail("target extraction: match gate must be > 0");
  return true;
}

namespace {

// Two points of one sweep are less than this apart in time (a profile scanner sweeps
// at 50 to 250 Hz); a larger step between consecutive points in a file is a jump to
// another part of the scan, not a profile start.
constexpr double kProfileGapS = 0.1;

struct BrightPoint {
  double time_s;          // scanner time
  Vec3 position_coarse;   // placed with the coarse trajectory
  std::uint32_t profile;
};

struct Cluster {
  std::vector<BrightPoint> points;
  std::size_t latest_begin = 0;     // first point of the latest profile seen
  std::size_t previous_begin = 0;   // first point of the profile before it
  Vec3 sum = Vec3::Zero();
  double last_time_s = 0.0;
  Vec3 last_scanner_origin = Vec3::Zero();
  Vec3 centroid() const { return sum / static_cast<double>(points.size()); }
};

// Scanner-frame x of a fixed point at time t (scanner time): zero when the profile
// plane contains it.
double plane_offset(const Georeferencer& geo, const Vec3& p_nav, double t) {
  const ScannerPose pose = geo.pose_at(t);
  return (pose.R_nav_scanner.transpose() * (p_nav - pose.origin_nav)).x();
}

// Fits one closed cluster; the centre at its profile-plane crossing.
ExtractedTarget fit_cluster(const Cluster& cluster, const Georeferencer& geo, double diameter_m) {
  ExtractedTarget out;
  out.points = static_cast<int>(cluster.points.size());
  out.fit_residual_m = -1.0;
  const double t_ref = cluster.points[cluster.points.size() / 2].time_s;
  const ScannerPose ref = geo.pose_at(t_ref);
  // Local frame: the scanner frame frozen at t_ref (SPEC 1 frames; only the coarse
  // trajectory's relative motion over this crossing enters).
  const Mat3 R_ref_nav = ref.R_nav_scanner.transpose();
  std::vector<Vec3> local;
  std::vector<std::uint32_t> profile;
  local.reserve(cluster.points.size());
  profile.reserve(cluster.points.size());
  for (const BrightPoint& p : cluster.points) {
    local.push_back(R_ref_nav * (p.position_coarse - ref.origin_nav));
    profile.push_back(p.profile);
  }
  const DiscFit disc = fit_disc(local, profile, diameter_m);
  out.profiles = disc.profiles;
  out.time_s = t_ref;
  if (!disc.ok) {
    out.problem = disc.problem;
    out.position_coarse_nav = cluster.centroid();
    out.position_scanner = R_ref_nav * (out.position_coarse_nav - ref.origin_nav);
    return out;
  }
  const Vec3 centre_nav = ref.origin_nav + ref.R_nav_scanner * disc.centre;
  out.position_coarse_nav = centre_nav;
  out.fit_residual_m = disc.residual_m;

  // Crossing time: secant on x_scanner(t) = 0, bracketed by the cluster's span.
  const double t_lo = cluster.points.front().time_s - 0.5, t_hi = cluster.points.back().time_s + 0.5;
  double ta = t_ref, fa = plane_offset(geo, centre_nav, ta);
  double tb = t_ref + 0.01, fb = plane_offset(geo, centre_nav, tb);
  for (int iter = 0; iter < 30 && std::fabs(fb) > 1e-7; ++iter) {
    if (fb == fa) break;  // standing still: no crossing to find
    const double tc = std::clamp(tb - fb * (tb - ta) / (fb - fa), t_lo, t_hi);
    ta = tb;
    fa = fb;
    tb = tc;
    fb = plane_offset(geo, centre_nav, tb);
  }
  if (!(std::fabs(fb) < std::fabs(plane_offset(geo, centre_nav, t_ref)) + 1e-12)) tb = t_ref;
  const ScannerPose at = geo.pose_at(tb);
  out.time_s = tb;
  out.position_scanner = at.R_nav_scanner.transpose() * (centre_nav - at.origin_nav);
  out.normal_scanner = at.R_nav_scanner.transpose() * (ref.R_nav_scanner * disc.normal);
  return out;
}

}  // namespace

ExtractionResult extract_targets(const SurveyConfig& config, const SurveyData& data, const Trajectory& coarse,
                                 Feedback& feedback) {
  return extract_targets(config, data, coarse, ExtractionOptions{}, feedback);
}

ExtractionResult extract_targets(const SurveyConfig& config, const SurveyData& data, const Trajectory& coarse,
                                 const ExtractionOptions& options, Feedback& feedback) {
  std::string error;
  if (!options.validate(&error)) throw std::invalid_argument(error);
  ExtractionResult result;
  if (coarse.empty() || config.files.scan.empty()) return result;
  const Georeferencer geo(coarse, config.calibration, config.survey.start_chainage_m,
                          config.survey.chainage_direction);
  const double diameter = config.targets.diameter_m;
  const double min_intensity = config.targets.min_intensity;
  const double link_m = options.link_factor * diameter;
  const double link2 = link_m * link_m;

  std::vector<ExtractedTarget> fitted;
  std::list<Cluster> open;
  std::size_t open_points = 0;
  bool capped = false;

  auto close = [&](std::list<Cluster>::iterator it) {
    Cluster& c = *it;
    std::uint32_t profiles = 0, last = std::numeric_limits<std::uint32_t>::max();
    for (const BrightPoint& p : c.points) {
      if (p.profile != last) ++profiles;
      last = p.profile;
    }
    if (static_cast<int>(c.points.size()) < options.min_points || static_cast<int>(profiles) < options.min_profiles) {
      ++result.small_clusters;
    } else {
      fitted.push_back(fit_cluster(c, geo, diameter));
    }
    open_points -= c.points.size();
    return open.erase(it);
  };

  // Closes the clusters left behind at the start of a profile (at most once per profile).
  Georeferencer::Cursor cursor;
  auto close_stale = [&](double t_scanner) {
    if (open.empty()) return;
    const ScannerPose now = geo.pose_at(t_scanner, cursor);
    for (auto it = open.begin(); it != open.end();) {
      if (t_scanner - it->last_time_s > options.close_gap_s &&
          (now.origin_nav - it->last_scanner_origin).norm() > options.close_distance_m) {
        it = close(it);
      } else {
        ++it;
      }
    }
  };
  // One bright point, in time order, into the clusters.
  auto add_bright = [&](double t_scanner, const Vec3& p_scanner, std::uint32_t profile) {
    const Vec3 p_nav = geo.to_nav(t_scanner, p_scanner, cursor);
    // Connected components, linked through the last two profiles of each cluster.
    Cluster* home = nullptr;
    for (Cluster& c : open) {
      // Newest first: the point just before is nearly always the link.
      for (std::size_t k = c.points.size(); k > c.previous_begin && !home; --k) {
        if ((c.points[k - 1].position_coarse - p_nav).squaredNorm() < link2) home = &c;
      }
      if (home) break;
    }
    if (!home) {
      open.emplace_back();
      home = &open.back();
    }
    if (!home->points.empty() && home->points.back().profile != profile) {
      home->previous_begin = home->latest_begin;
      home->latest_begin = home->points.size();
    }
    home->points.push_back({t_scanner, p_nav, profile});
    home->sum += p_nav;
    home->last_time_s = t_scanner;
    home->last_scanner_origin = geo.pose_at(t_scanner, cursor).origin_nav;
    ++open_points;
  };

  std::uint64_t total = 0;
  std::vector<std::unique_ptr<LasReader>> readers;
  for (const auto& path : config.files.scan) {
    readers.push_back(std::make_unique<LasReader>(path));
    total += readers.back()->header().point_count;
  }
  ProgressScope progress(feedback, "target extraction", total);
  // A scan in time order (the usual case) streams straight through. A scan that is
  // not (a tile-wise export, files listed out of order) is read again from the start:
  // the profile starts are found wherever two points follow each other closely in
  // time in the file, the bright points are kept, and both are sorted by time
  // (docs/formats.md#scan-files), so the clusters do not depend on the order.
  std::vector<double> profile_starts;
  struct Stored {
    double time_s;
    Vec3 p_scanner;
  };
  std::vector<Stored> stored;
  struct RunEnd {
    double time_s;
    double angle_deg;
    double wrap_deg;
    bool start;
  };
  std::vector<RunEnd> run_ends;
  double previous_time_in_run = std::numeric_limits<double>::quiet_NaN(), last_angle = 0.0;
  std::vector<LasPoint> chunk;
  // The scan's time span against the trajectory's, in scanner time.
  double scan_first = std::numeric_limits<double>::infinity(), scan_last = -scan_first;
  const double inside_from = geo.start_time_scanner_s(), inside_to = geo.end_time_scanner_s();
  std::uint64_t inside = 0;
  // Returns false when `ordered` and a point goes back in time.
  auto read_all = [&](bool ordered) {
    std::uint32_t profile = 0;
    double previous_angle = std::numeric_limits<double>::quiet_NaN();
    double previous_time = -std::numeric_limits<double>::infinity();
    for (auto& reader : readers) {
      reader->rewind();
      // The angle wraps by a full turn in formats 6-10 (-180 to 180 degrees); the
      // legacy formats' 8-bit angle (-90 to 90) by half a turn at most.
      const double wrap_deg = reader->header().point_format >= 6 ? 180.0 : 90.0;
      while (reader->read(chunk, options.chunk_points) > 0) {
        for (const LasPoint& pt : chunk) {
          const double angle = pt.scan_angle_deg;
          const double dt = pt.gps_time - previous_time;
          scan_first = std::min(scan_first, pt.gps_time);
          scan_last = std::max(scan_last, pt.gps_time);
          inside += (pt.gps_time >= inside_from && pt.gps_time <= inside_to) ? 1 : 0;
          if (ordered && dt < 0.0) return false;
          // SPEC 2: a profile begins where the scan angle wraps round.
          const bool wrap = std::fabs(angle - previous_angle) > wrap_deg;
          previous_angle = angle;
          previous_time = pt.gps_time;
          if (ordered && wrap) {
            ++profile;
            close_stale(pt.gps_time);
          } else if (!ordered) {
            if (!(dt >= 0.0 && dt < kProfileGapS)) {
              // A jump: the previous run ends, a new one starts (the wrap between
              // them, if any, is decided once the runs are sorted by time).
              if (run_ends.size() < 2 * options.max_bright_points) {  // memory bound
                if (std::isfinite(previous_time_in_run)) {
                  run_ends.push_back({previous_time_in_run, last_angle, wrap_deg, false});
                }
                run_ends.push_back({pt.gps_time, angle, wrap_deg, true});
              }
            } else if (wrap) {
              profile_starts.push_back(pt.gps_time);
            }
            previous_time_in_run = pt.gps_time;
            last_angle = angle;
          }
          if (pt.intensity < min_intensity) continue;
          ++result.bright_points;
          const std::size_t held = ordered ? open_points : stored.size();
          if (held >= options.max_bright_points) {
            capped = true;
          } else if (ordered) {
            add_bright(pt.gps_time, Vec3(pt.x, pt.y, pt.z), profile);
          } else {
            stored.push_back({pt.gps_time, Vec3(pt.x, pt.y, pt.z)});
          }
        }
        result.points_read += chunk.size();
        progress.update(result.points_read);
      }
    }
    return true;
  };
  if (!read_all(true)) {
    feedback.info("target extraction: the scan is not in time order; reading it again to sort its bright points");
    open.clear();
    fitted.clear();
    open_points = 0;
    capped = false;
    result.points_read = result.bright_points = 0;
    result.small_clusters = 0;
    progress.update(0);
    read_all(false);
    std::stable_sort(stored.begin(), stored.end(),
                     [](const Stored& a, const Stored& b) { return a.time_s < b.time_s; });
    if (std::isfinite(previous_time_in_run)) run_ends.push_back({previous_time_in_run, last_angle, 180.0, false});
    // A run that starts where another one ended, with the angle wrapped between the
    // two, starts a profile (a tile-wise export splits between profiles).
    std::stable_sort(run_ends.begin(), run_ends.end(),
                     [](const RunEnd& a, const RunEnd& b) { return a.time_s < b.time_s; });
    for (std::size_t k = 1; k < run_ends.size(); ++k) {
      const RunEnd& before = run_ends[k - 1];
      const RunEnd& now = run_ends[k];
      if (now.start && !before.start && now.time_s - before.time_s < kProfileGapS &&
          std::fabs(now.angle_deg - before.angle_deg) > std::min(now.wrap_deg, before.wrap_deg)) {
        profile_starts.push_back(now.time_s);
      }
    }
    std::sort(profile_starts.begin(), profile_starts.end());
    std::uint32_t last_profile = 0;
    for (const Stored& b : stored) {
      const auto profile = static_cast<std::uint32_t>(
          std::upper_bound(profile_starts.begin(), profile_starts.end(), b.time_s) - profile_starts.begin());
      if (profile != last_profile) close_stale(b.time_s);
      last_profile = profile;
      add_bright(b.time_s, b.p_scanner, profile);
    }
  }
  while (!open.empty()) close(open.begin());
  if (result.points_read > 0 && inside == 0) {
    // No scan time falls in the trajectory: not a run with no targets, but the
    // time bases apart (docs/formats.md#scan-files).
    const double offset = config.calibration.scanner_time_offset_s;
    const double ins_first = data.imu.time_s.empty() ? coarse.time_s.front() : data.imu.time_s.front();
    const double ins_last = data.imu.time_s.empty() ? coarse.time_s.back() : data.imu.time_s.back();
    throw InputError(config.files.scan.front().string(), 0, "",
                     fmt::format("the scan's times [{:.3f}, {:.3f}] s (scanner time; + scanner_time_offset_s {} s = "
                                 "[{:.3f}, {:.3f}] s) do not overlap the INS's [{:.3f}, {:.3f}] s; {}",
                                 scan_first, scan_last, offset, scan_first + offset, scan_last + offset, ins_first,
                                 ins_last,
                                 scan_time_mismatch_cause(scan_first, scan_last, ins_first, ins_last, offset,
                                                          readers.front()->header().adjusted_standard_gps_time())));
  }
  if (capped) {
    feedback.warn(fmt::format("target extraction: more than {} bright points at once; the rest were ignored "
                              "(is [targets] min_intensity = {} too low?)",
                              options.max_bright_points, min_intensity));
  }

  // Matching to targets.csv ids (target_matching.hpp), fitted clusters only.
  std::sort(fitted.begin(), fitted.end(),
            [](const ExtractedTarget& a, const ExtractedTarget& b) { return a.time_s < b.time_s; });
  std::vector<Vec3> centres;
  std::vector<double> times;
  std::vector<std::size_t> which;
  for (std::size_t k = 0; k < fitted.size(); ++k) {
    if (!fitted[k].problem.empty()) continue;
    centres.push_back(fitted[k].position_coarse_nav);
    times.push_back(fitted[k].time_s);
    which.push_back(k);
  }
  const MatchResult match = match_targets(centres, times, data.targets, options.match);
  result.coarse_to_control = match.seed;
  for (std::size_t m = 0; m < which.size(); ++m) {
    if (match.target_of[m] < 0) continue;
    ExtractedTarget& t = fitted[which[m]];
    t.id = data.targets[static_cast<std::size_t>(match.target_of[m])].id;
    t.match_distance_m = match.distance_m[m];
  }
  for (ExtractedTarget& t : fitted) {
    if (t.id.empty()) {
      result.unmatched.push_back(std::move(t));
    } else {
      result.observations.push_back({t.id, t.time_s, t.position_scanner});
      result.found.push_back(std::move(t));
    }
  }
  feedback.info(fmt::format("target extraction: {} bright points, {} clusters fitted, {} matched to targets.csv, "
                            "{} unmatched, {} too small (noise)",
                            result.bright_points, fitted.size(), result.found.size(), result.unmatched.size(),
                            result.small_clusters));
  return result;
}

}  // namespace tmls::scan
