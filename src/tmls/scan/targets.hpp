#pragma once
// Target extraction from the scan (docs/pointcloud.md "Targets"):
//   1. points with intensity >= [targets] min_intensity, placed with the coarse
//      trajectory, grouped into clusters across consecutive profiles;
//   2. each cluster fitted as a disc of the known diameter (fit_disc) in a local
//      frame: the scanner frame frozen at the cluster's middle time, in which the
//      profiles are the planes x = -(distance travelled since then), i.e. the
//      (along-track distance, profile y, profile z) frame of the issue;
//   3. the centre carried back into the scanner frame at the time the profile plane
//      crosses it (x_m = 0, SPEC 2 target_observations);
//   4. the centres matched to targets.csv ids (target_matching.hpp).
// Only relative motion over the ~0.2 s of one crossing comes from the coarse
// trajectory, so its origin, heading and drift do not bias the centres.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tmls/core/feedback.hpp"
#include "tmls/core/trajectory.hpp"
#include "tmls/io/survey.hpp"
#include "tmls/scan/target_matching.hpp"
#include "tmls/scan/target_windows.hpp"

namespace tmls::scan {

struct ExtractedTarget {
  std::string id;                      // matched targets.csv id; "" = matches nothing
  double time_s = 0.0;                 // scanner time of the profile-plane crossing
  Vec3 position_scanner = Vec3::Zero();
  int points = 0;                      // points used in the fit
  double fit_residual_m = 0.0;         // RMS of the disc fit (boundary distance to the circle); < 0: no fit
  // Fit and matching details (diagnostics/, report):
  Vec3 position_coarse_nav = Vec3::Zero();  // centre placed with the coarse trajectory
  Vec3 normal_scanner = Vec3::Zero();  // disc normal at the crossing, towards the scanner
  int profiles = 0;                    // profiles across the disc
  double match_distance_m = -1.0;      // to its target after alignment; < 0: unmatched
  std::string problem;                 // why a cluster was not fitted ("" = fitted)
};

struct ExtractionResult {
  std::vector<TargetObservation> observations;  // matched ones (control and check), for the estimator
  std::vector<ExtractedTarget> found;           // matched, with fit details
  std::vector<ExtractedTarget> unmatched;       // bright clusters that match no target
  // Statistics of the extraction (report.json "targets"):
  std::uint64_t points_read = 0;                // records decoded, every attempt included
  std::uint64_t scan_points = 0;                // records in the scan files
  int windows = 0;                              // spans read near the targets after the lead-in; 0 = whole scan
  std::uint64_t bright_points = 0;
  int small_clusters = 0;                       // fewer than min_points / min_profiles: dropped as noise
  HorizontalRigid coarse_to_control;            // the alignment the matching started from
};

struct ExtractionOptions {
  int min_points = 8;               // a cluster smaller than this is noise
  int min_profiles = 3;
  double link_factor = 0.5;         // a point joins a cluster within link_factor x diameter of one of the
                                    // cluster's points in its last two profiles (connected components)
  double close_gap_s = 0.3;         // a cluster closes when unseen this long ...
  double close_distance_m = 0.5;    // ... and the scanner has moved this far since
  std::size_t max_bright_points = 4'000'000;  // memory bound of open clusters (~40 B each)
  std::size_t chunk_points = std::size_t{1} << 18;
  MatchOptions match;
  // Reading only near the targets (docs/pointcloud.md "Reading only near the targets").
  TargetWindowOptions windows;
  bool validate(std::string* error) const;
};

// `coarse`: a first trajectory (dead reckoning) used for the along-track frame and
// to match clusters to target ids by position.
ExtractionResult extract_targets(const SurveyConfig& config, const SurveyData& data,
                                 const Trajectory& coarse, Feedback& feedback = null_feedback());
ExtractionResult extract_targets(const SurveyConfig& config, const SurveyData& data, const Trajectory& coarse,
                                 const ExtractionOptions& options, Feedback& feedback = null_feedback());

// --- the pieces, for tests and tools ---

struct DiscFit {
  bool ok = false;
  std::string problem;
  Vec3 centre = Vec3::Zero();       // in the frame of the input points
  Vec3 normal = Vec3::Zero();       // unit, pointing towards the frame origin (the scanner)
  double residual_m = 0.0;          // RMS distance of the boundary points to the fitted circle
  double plane_rms_m = 0.0;         // RMS distance of all points to the fitted plane
  int boundary_points = 0;          // chord ends used in the circle fit
  int profiles = 0;
};

// A disc of known diameter from its bright points. `points`: in one rigid frame whose
// x axis is the profile-plane normal (the frozen scanner frame); `profile`: the profile
// of each point (points of a profile contiguous). A plane through all points; in it,
// each profile's chord ends (pushed out by half the point spacing: the true edge lies
// between the last bright and the first dark return), and a circle of the known
// radius fitted to them by Gauss-Newton with one outlier pass.
DiscFit fit_disc(std::span<const Vec3> points, std::span<const std::uint32_t> profile, double diameter_m);

}  // namespace tmls::scan
