#include "tmls/scan/targets.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <list>
#include <memory>
#include <span>
#include <stdexcept>
#include <vector>

#include "tmls/core/error.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/scan_time_range.hpp"
#include "tmls/io/scan_time_base.hpp"
#include "tmls/scan/georeference.hpp"

namespace tmls::scan {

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

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The angle wraps by a full turn in formats 6-10 (-180 to 180 degrees); the legacy
// formats' 8-bit angle (-90 to 90) by half a turn at most.
double wrap_deg_of(const LasReader& reader) { return reader.header().point_format >= 6 ? 180.0 : 90.0; }

// Clusters of bright points fed in time order (docs/pointcloud.md "Clusters"), closed
// and fitted as the scan moves on.
class ClusterSet {
 public:
  ClusterSet(const Georeferencer& geo, const ExtractionOptions& options, double diameter_m, ExtractionResult& result)
      : geo_(geo),
        options_(options),
        diameter_m_(diameter_m),
        link2_(options.link_factor * diameter_m * options.link_factor * diameter_m),
        result_(result) {}

  // A run of points read on its own (the scan from its start, or a time span of it):
  // its first point begins no profile.
  void begin_run() { previous_angle_ = kNaN; }
  // The angle of the point before the next one next_point sees (NaN: none in the run),
  // when the points between were not given to it.
  void set_previous_angle(double angle_deg) { previous_angle_ = angle_deg; }

  // The next point of a time-ordered run. SPEC 2: a profile begins where the scan
  // angle wraps round; the clusters left behind close then. Returns whether it began one.
  bool next_point(double t_scanner, double angle_deg, double wrap_deg) {
    const bool wrap = std::fabs(angle_deg - previous_angle_) > wrap_deg;
    previous_angle_ = angle_deg;
    if (wrap) {
      ++profile_;
      close_stale(t_scanner);
    }
    return wrap;
  }

  // A bright point of the profile next_point last saw.
  void take_bright(double t_scanner, const Vec3& p_scanner) {
    ++result_.bright_points;
    if (open_points_ >= options_.max_bright_points) {
      capped_ = true;
    } else {
      add_bright(t_scanner, p_scanner, profile_);
    }
  }

  // One bright point, in time order, into the clusters: connected components, linked
  // through the last two profiles of each cluster.
  void add_bright(double t_scanner, const Vec3& p_scanner, std::uint32_t profile) {
    const Vec3 p_nav = geo_.to_nav(t_scanner, p_scanner, cursor_);
    Cluster* home = nullptr;
    for (Cluster& c : open_) {
      // Newest first: the point just before is nearly always the link.
      for (std::size_t k = c.points.size(); k > c.previous_begin && !home; --k) {
        if ((c.points[k - 1].position_coarse - p_nav).squaredNorm() < link2_) home = &c;
      }
      if (home) break;
    }
    if (!home) {
      open_.emplace_back();
      home = &open_.back();
    }
    if (!home->points.empty() && home->points.back().profile != profile) {
      home->previous_begin = home->latest_begin;
      home->latest_begin = home->points.size();
    }
    home->points.push_back({t_scanner, p_nav, profile});
    home->sum += p_nav;
    home->last_time_s = t_scanner;
    home->last_scanner_origin = geo_.pose_at(t_scanner, cursor_).origin_nav;
    ++open_points_;
  }

  // Closes the clusters left behind at the start of a profile (at most once per profile).
  void close_stale(double t_scanner) {
    if (open_.empty()) return;
    const ScannerPose now = geo_.pose_at(t_scanner, cursor_);
    for (auto it = open_.begin(); it != open_.end();) {
      if (t_scanner - it->last_time_s > options_.close_gap_s &&
          (now.origin_nav - it->last_scanner_origin).norm() > options_.close_distance_m) {
        it = close(it);
      } else {
        ++it;
      }
    }
  }

  void close_all() {
    while (!open_.empty()) close(open_.begin());
  }

  bool none_open() const { return open_.empty(); }
  bool capped() const { return capped_; }
  std::vector<ExtractedTarget>& fitted() { return fitted_; }

 private:
  std::list<Cluster>::iterator close(std::list<Cluster>::iterator it) {
    Cluster& c = *it;
    std::uint32_t profiles = 0, last = std::numeric_limits<std::uint32_t>::max();
    for (const BrightPoint& p : c.points) {
      if (p.profile != last) ++profiles;
      last = p.profile;
    }
    if (static_cast<int>(c.points.size()) < options_.min_points ||
        static_cast<int>(profiles) < options_.min_profiles) {
      ++result_.small_clusters;
    } else {
      fitted_.push_back(fit_cluster(c, geo_, diameter_m_));
    }
    open_points_ -= c.points.size();
    return open_.erase(it);
  }

  const Georeferencer& geo_;
  const ExtractionOptions& options_;
  double diameter_m_;
  double link2_;
  ExtractionResult& result_;
  std::list<Cluster> open_;
  std::size_t open_points_ = 0;
  std::vector<ExtractedTarget> fitted_;
  bool capped_ = false;
  Georeferencer::Cursor cursor_;
  std::uint32_t profile_ = 0;
  double previous_angle_ = kNaN;
};

// The scan's time span against the trajectory's, in scanner time.
struct ScanTimes {
  double inside_from = 0.0, inside_to = 0.0;  // the trajectory's span
  double first = kInf, last = -kInf;
  std::uint64_t inside = 0;
  void see(double t) {
    first = std::min(first, t);
    last = std::max(last, t);
    inside += (t >= inside_from && t <= inside_to) ? 1 : 0;
  }
  // Records [0, count) of a piece in time order: as see() on each of them.
  void see(const ScanTimeRange::RecordPiece& piece, std::size_t count) {
    if (count == 0) return;
    first = std::min(first, piece.time_s(0));
    last = std::max(last, piece.time_s(count - 1));
    const std::size_t from = std::min(piece.lower_bound(inside_from), count);
    const std::size_t to = std::min(piece.upper_bound(inside_to), count);
    inside += to > from ? to - from : 0;
  }
};

void sort_by_time(std::vector<ExtractedTarget>& fitted) {
  std::sort(fitted.begin(), fitted.end(),
            [](const ExtractedTarget& a, const ExtractedTarget& b) { return a.time_s < b.time_s; });
}

// The fitted centres (no `problem`) in time order matched to the survey's targets;
// `which[m]` is the index into `fitted` of centre m.
MatchResult match_fitted(const std::vector<ExtractedTarget>& fitted, const std::vector<Target>& targets,
                         const MatchOptions& options, std::vector<std::size_t>* which) {
  which->clear();
  for (std::size_t k = 0; k < fitted.size(); ++k) {
    if (fitted[k].problem.empty()) which->push_back(k);
  }
  std::stable_sort(which->begin(), which->end(),
                   [&](std::size_t a, std::size_t b) { return fitted[a].time_s < fitted[b].time_s; });
  std::vector<Vec3> centres;
  std::vector<double> times;
  for (std::size_t k : *which) {
    centres.push_back(fitted[k].position_coarse_nav);
    times.push_back(fitted[k].time_s);
  }
  return match_targets(centres, times, targets, options);
}

std::vector<MatchedTarget> matched_targets(const MatchResult& match, const std::vector<std::size_t>& which,
                                           const std::vector<ExtractedTarget>& fitted) {
  std::vector<MatchedTarget> out;
  for (std::size_t m = 0; m < which.size(); ++m) {
    if (match.target_of[m] >= 0) {
      out.push_back({static_cast<std::size_t>(match.target_of[m]), fitted[which[m]].position_coarse_nav});
    }
  }
  return out;
}

// The first two fitted centres of the lead-in, in time order and within
// match.pair_window of each other, that one pair of targets fits with the INS heading
// (pair_with_heading), on those targets; empty if none.
std::vector<MatchedTarget> pair_in_lead_in(const std::vector<ExtractedTarget>& fitted,
                                           const std::vector<Target>& targets, const ExtractionOptions& options) {
  std::vector<std::size_t> order;
  for (std::size_t k = 0; k < fitted.size(); ++k) {
    if (fitted[k].problem.empty()) order.push_back(k);
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return fitted[a].time_s < fitted[b].time_s; });
  const std::size_t window = static_cast<std::size_t>(std::max(1, options.match.pair_window));
  for (std::size_t i = 0; i < order.size(); ++i) {
    for (std::size_t k = i + 1; k < order.size() && k <= i + window; ++k) {
      const Vec3& first = fitted[order[i]].position_coarse_nav;
      const Vec3& second = fitted[order[k]].position_coarse_nav;
      if (const auto pair = pair_with_heading(targets, first, second, options.match, options.windows)) {
        return {{(*pair)[0], first}, {(*pair)[1], second}};
      }
    }
  }
  return {};
}

bool inside_any(const std::vector<TimeSpan>& spans, double t) {
  return std::any_of(spans.begin(), spans.end(), [&](const TimeSpan& s) { return s.begin_s <= t && t <= s.end_s; });
}

// What reading only near the targets did.
struct WindowedRead {
  bool used = false;                 // false: nothing was kept, the scan is to be read in full
  bool whole_scan = false;           // the lead-in reached the end: a full read, in time order
  std::vector<TimeSpan> spans_read;  // the lead-in from the scan's start, then the windows
  std::string why_not;               // when !used
  // The two targets the windows were planned from, when two sufficed
  // (pair_in_lead_in); empty when lead_in_matches were matched.
  std::vector<MatchedTarget> planned_from_pair;
};

// Whether the final matching bears out windows planned from two targets: it keeps
// both (the same centres on the same targets) and matches a third.
bool confirms_pair(const std::vector<MatchedTarget>& matched, const std::vector<MatchedTarget>& pair) {
  if (matched.size() < 3) return false;
  return std::all_of(pair.begin(), pair.end(), [&](const MatchedTarget& p) {
    return std::any_of(matched.begin(), matched.end(), [&](const MatchedTarget& m) {
      return m.target == p.target && m.centre_coarse == p.centre_coarse;
    });
  });
}

// docs/pointcloud.md "Reading only near the targets": the scan from its start until
// `lead_in_matches` targets are matched, or two centres fix the alignment with the INS
// heading (pair_in_lead_in); then the windows planned from them
// (target_windows.hpp), each as a run of its own. `set` holds the clusters.
WindowedRead read_near_targets(ScanTimeRange& range, const SurveyConfig& config, const SurveyData& data,
                               const Trajectory& coarse, const ExtractionOptions& options, ClusterSet& set,
                               ScanTimes& times, ProgressScope& progress) {
  WindowedRead out;
  auto disordered = [&]() {
    out.used = false;
    out.why_not = "not in time order (" + range.disorder() + ")";
    return out;
  };
  if (!range.ordered()) return disordered();
  const double min_intensity = config.targets.min_intensity;
  const double wrap_deg = wrap_deg_of(range.reader(0));
  std::vector<TimeSpan> windows;
  std::size_t fitted_seen = 0;
  double lead_in_end = kInf;
  std::vector<std::size_t> which;
  auto plan = [&]() {
    fitted_seen = set.fitted().size();
    const MatchResult match = match_fitted(set.fitted(), data.targets, options.match, &which);
    const double offset = config.calibration.scanner_time_offset_s;
    if (match.matched >= options.windows.lead_in_matches) {
      windows = plan_target_windows(coarse, offset, data.targets, matched_targets(match, which, set.fitted()),
                                    match.seed, options.windows);
      out.planned_from_pair.clear();
      return;
    }
    std::vector<MatchedTarget> pair = pair_in_lead_in(set.fitted(), data.targets, options);
    if (pair.empty()) return;
    const HorizontalRigid A = fit_horizontal({pair[0].centre_coarse, pair[1].centre_coarse},
                                             {data.targets[pair[0].target].position_nav,
                                              data.targets[pair[1].target].position_nav});
    windows = plan_target_windows(coarse, offset, data.targets, pair, A, options.windows);
    out.planned_from_pair = std::move(pair);
  };
  // The records read narrow (ScanTimeRange::RecordFilter): marked are those that may
  // be bright or begin a profile, a superset (below), each tested again where it is
  // decoded exactly as a full decode would be. Of the others, the clusters would note
  // only the angle (no profile starts there: next_point does nothing else) and the
  // time (ScanTimes, from the piece's times).
  //   bright: intensity >= floor(min_intensity) (an integer field);
  //   profile start: the angle steps by at least wrap_deg less two units of the field
  //   (decoded, an angle is within 1e-5 degree of its units x unit).
  const int bright_from = !(min_intensity > 0.0) ? (min_intensity <= 0.0 ? 0 : 65536)
                          : min_intensity > 65535.0 ? 65536
                                                    : static_cast<int>(std::floor(min_intensity));
  const ScanTimeRange::RecordFilter filter = [bright_from, wrap_deg](std::span<const std::uint8_t> records,
                                                                      const ScanTimeRange::RecordFields& f,
                                                                      std::vector<std::uint32_t>& marks) {
    const std::size_t n = records.size() / f.length;
    if (n == 0) return;
    const int wrap_from = static_cast<int>(std::floor(wrap_deg / f.angle_unit_deg)) - 1;
    // The field offsets and thresholds held as locals (marks' stores cannot alias them).
    auto mark = [&records, &marks, n, fields = f, wrap = wrap_from, bright = bright_from]<bool Wide>() {
      // |step| >= wrap as one unsigned comparison: step + (wrap - 1) outside [0, 2 (wrap - 1)].
      using Fields = ScanTimeRange::RecordFields;
      const auto reach = static_cast<unsigned>(wrap - 1);
      const std::size_t length = fields.length;
      const std::uint8_t* const first = records.data();
      const std::uint8_t* const end = first + n * length;
      int previous = Fields::angle_units<Wide>(first);
      for (const std::uint8_t* r = first; r != end; r += length) {
        const int angle = Fields::angle_units<Wide>(r);
        const bool step = static_cast<unsigned>(angle - previous) + reach > 2 * reach;
        previous = angle;
        if (step || Fields::intensity(r) >= bright) marks.push_back(static_cast<std::uint32_t>((r - first) / length));
      }
    };
    if (f.angle_16bit) mark.template operator()<true>();
    else mark.template operator()<false>();
  };
  double run_angle = kNaN;  // the angle of the run's last record so far (NaN: none yet)
  // A piece of a run: its first record (against the run's last) and its marked ones go
  // through the clusters, as every record would. `lead`: the lead-in's end is looked
  // for. Returns false where the lead-in ends.
  auto take_piece = [&](const ScanTimeRange::RecordPiece& piece, bool lead) {
    const std::size_t n = piece.size();
    auto visit = [&](std::size_t i, double previous_angle) {
      const LasPoint pt = piece.point(i);
      set.set_previous_angle(previous_angle);
      const bool profile_start = set.next_point(pt.gps_time, pt.scan_angle_deg, wrap_deg);
      if (lead) {
        if (windows.empty() && set.fitted().size() != fitted_seen) plan();
        // The lead-in ends at a profile start with no cluster open, outside every
        // window: the clusters so far are those of a full read.
        if (!windows.empty() && profile_start && set.none_open() && !inside_any(windows, pt.gps_time)) {
          lead_in_end = pt.gps_time;
          return false;
        }
      }
      if (pt.intensity >= min_intensity) set.take_bright(pt.gps_time, Vec3(pt.x, pt.y, pt.z));
      return true;
    };
    std::size_t taken = n;  // records [0, taken) went through the clusters
    if (!visit(0, run_angle)) {
      taken = 0;
    } else {
      for (const std::uint32_t i : piece.marks()) {
        if (i > 0 && !visit(i, piece.angle_deg(i - 1))) {
          taken = i;
          break;
        }
      }
    }
    times.see(piece, taken);
    if (taken < n) return false;
    run_angle = piece.angle_deg(n - 1);
    progress.update(range.points_read());
    return true;
  };
  auto lead_in = [&](const ScanTimeRange::RecordPiece& piece) { return take_piece(piece, true); };
  auto window = [&](const ScanTimeRange::RecordPiece& piece) { return take_piece(piece, false); };
  set.begin_run();
  run_angle = kNaN;
  if (!range.read_span(-kInf, kInf, options.chunk_points, filter, lead_in)) return disordered();
  out.used = true;
  if (lead_in_end == kInf) {
    out.whole_scan = true;
    return out;
  }
  out.spans_read.push_back({-kInf, lead_in_end});
  for (const TimeSpan& w : windows) {
    if (w.begin_s <= lead_in_end) continue;  // read by the lead-in (lead_in_end lies in no window)
    set.begin_run();
    run_angle = kNaN;
    if (!range.read_span(w.begin_s, w.end_s, options.chunk_points, filter, window)) return disordered();
    // A window ends a run: what is still open is cut by its end.
    set.close_all();
    out.spans_read.push_back(w);
  }
  return out;
}

}  // namespace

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
  return windows.validate(error);
}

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
  const double min_intensity = config.targets.min_intensity;
  ScanTimes times;
  times.inside_from = geo.start_time_scanner_s();
  times.inside_to = geo.end_time_scanner_s();
  auto set = std::make_unique<ClusterSet>(geo, options, config.targets.diameter_m, result);

  std::uint64_t total = 0;
  std::vector<std::unique_ptr<LasReader>> readers;
  for (const auto& path : config.files.scan) {
    readers.push_back(std::make_unique<LasReader>(path));
    total += readers.back()->header().point_count;
  }
  result.scan_points = total;
  ProgressScope progress(feedback, "target extraction", total);

  // Reading only near the targets, when the survey lists them and the scan is in
  // time order; otherwise, or when that proves unsafe, the whole scan.
  std::uint64_t windowed_points = 0;
  WindowedRead windowed;
  if (options.windows.enabled && !data.targets.empty()) {
    ScanTimeRange range(config.files.scan);
    windowed = read_near_targets(range, config, data, coarse, options, *set, times, progress);
    windowed_points = range.points_read();
    if (!windowed.used) {
      feedback.info("target extraction: the scan is " + windowed.why_not + "; reading all of it");
    }
  }
  auto start_again = [&]() {
    result.bright_points = 0;
    result.small_clusters = 0;
    set = std::make_unique<ClusterSet>(geo, options, config.targets.diameter_m, result);
    times = ScanTimes{times.inside_from, times.inside_to};
    progress.update(0);
  };

  std::vector<ExtractedTarget> fitted;
  MatchResult match;
  std::vector<std::size_t> which;
  bool done = false;
  if (windowed.used) {
    set->close_all();
    fitted = std::move(set->fitted());
    sort_by_time(fitted);
    match = match_fitted(fitted, data.targets, options.match, &which);
    result.points_read = windowed_points;
    done = true;
    if (!windowed.whole_scan) {
      result.windows = static_cast<int>(windowed.spans_read.size()) - 1;
      // Every target must lie well inside what was read by the final alignment too
      // (half the windows' lengths around its place predicted from the targets matched
      // now), and windows planned from two targets must be borne out by the final
      // matching: else a window may have missed a target, and the scan is read in full.
      TargetWindowOptions check = options.windows;
      check.half_length_m *= 0.5;
      check.growth_per_m *= 0.5;
      const std::vector<MatchedTarget> matched = matched_targets(match, which, fitted);
      const std::vector<TimeSpan> needed =
          matched.empty() ? std::vector<TimeSpan>{}
                          : plan_target_windows(coarse, config.calibration.scanner_time_offset_s, data.targets,
                                                matched, match.seed, check);
      const bool confirmed = windowed.planned_from_pair.empty() || confirms_pair(matched, windowed.planned_from_pair);
      const bool covered = !matched.empty() && spans_cover(windowed.spans_read, needed);
      if (!confirmed) {
        feedback.info("target extraction: the two targets the windows were planned from are not borne out by a "
                      "third; reading the whole scan");
      } else if (!covered) {
        feedback.info("target extraction: the targets matched place some target outside the spans read near them; "
                      "reading the whole scan");
      }
      if (!confirmed || !covered) {
        done = false;
        result.windows = 0;
        fitted.clear();
        start_again();
      }
    }
  } else if (windowed_points > 0) {
    start_again();
  }

  if (!done) {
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
    double previous_time_in_run = kNaN, last_angle = 0.0;
    std::vector<LasPoint> chunk;
    bool stored_capped = false;
    // Returns false when `ordered` and a point goes back in time.
    auto read_all = [&](bool ordered) {
      double previous_time = -kInf;
      set->begin_run();
      double previous_angle = kNaN;  // for the unordered pass's profile starts
      for (auto& reader : readers) {
        reader->rewind();
        const double wrap_deg = wrap_deg_of(*reader);
        while (reader->read(chunk, options.chunk_points) > 0) {
          result.points_read += chunk.size();  // decoded, whether used or not
          for (const LasPoint& pt : chunk) {
            const double angle = pt.scan_angle_deg;
            const double dt = pt.gps_time - previous_time;
            times.see(pt.gps_time);
            if (ordered && dt < 0.0) return false;
            previous_time = pt.gps_time;
            if (ordered) {
              set->next_point(pt.gps_time, angle, wrap_deg);
              if (pt.intensity >= min_intensity) set->take_bright(pt.gps_time, Vec3(pt.x, pt.y, pt.z));
              continue;
            }
            // SPEC 2: a profile begins where the scan angle wraps round.
            const bool wrap = std::fabs(angle - previous_angle) > wrap_deg;
            previous_angle = angle;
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
            if (pt.intensity < min_intensity) continue;
            ++result.bright_points;
            if (stored.size() >= options.max_bright_points) {
              stored_capped = true;
            } else {
              stored.push_back({pt.gps_time, Vec3(pt.x, pt.y, pt.z)});
            }
          }
          progress.update(windowed_points + result.points_read);
        }
      }
      return true;
    };
    result.points_read = 0;
    if (!read_all(true)) {
      feedback.info("target extraction: the scan is not in time order; reading it again to sort its bright points");
      windowed_points += result.points_read;
      start_again();
      result.points_read = 0;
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
        if (profile != last_profile) set->close_stale(b.time_s);
        last_profile = profile;
        set->add_bright(b.time_s, b.p_scanner, profile);
      }
    }
    set->close_all();
    fitted = std::move(set->fitted());
    if (stored_capped) {
      feedback.warn(fmt::format("target extraction: more than {} bright points at once; the rest were ignored "
                                "(is [targets] min_intensity = {} too low?)",
                                options.max_bright_points, min_intensity));
    }
    // Everything read counts, the attempts before included.
    result.points_read += windowed_points;
    sort_by_time(fitted);
    match = match_fitted(fitted, data.targets, options.match, &which);
  }

  if (times.first <= times.last && times.inside == 0 && (windowed.whole_scan || !done)) {
    // No scan time falls in the trajectory: not a run with no targets, but the
    // time bases apart (docs/formats.md#scan-files).
    const double offset = config.calibration.scanner_time_offset_s;
    const double ins_first = data.imu.time_s.empty() ? coarse.time_s.front() : data.imu.time_s.front();
    const double ins_last = data.imu.time_s.empty() ? coarse.time_s.back() : data.imu.time_s.back();
    throw InputError(config.files.scan.front().string(), 0, "",
                     fmt::format("the scan's times [{:.3f}, {:.3f}] s (scanner time; + scanner_time_offset_s {} s = "
                                 "[{:.3f}, {:.3f}] s) do not overlap the INS's [{:.3f}, {:.3f}] s; {}",
                                 times.first, times.last, offset, times.first + offset, times.last + offset, ins_first,
                                 ins_last,
                                 scan_time_mismatch_cause(times.first, times.last, ins_first, ins_last, offset,
                                                          readers.front()->header().adjusted_standard_gps_time())));
  }
  if (set->capped()) {
    feedback.warn(fmt::format("target extraction: more than {} bright points at once; the rest were ignored "
                              "(is [targets] min_intensity = {} too low?)",
                              options.max_bright_points, min_intensity));
  }

  // Matching to targets.csv ids (target_matching.hpp), fitted clusters only.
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
  if (result.windows > 0) {
    feedback.info(fmt::format("target extraction: read {} of {} scan points, in {} windows near the targets after "
                              "the scan's first {:.1f} s",
                              result.points_read, result.scan_points, result.windows,
                              windowed.spans_read.front().end_s - times.first));
  }
  feedback.info(fmt::format("target extraction: {} bright points, {} clusters fitted, {} matched to targets.csv, "
                            "{} unmatched, {} too small (noise)",
                            result.bright_points, result.found.size() + result.unmatched.size(), result.found.size(),
                            result.unmatched.size(), result.small_clusters));
  return result;
}

}  // namespace tmls::scan
