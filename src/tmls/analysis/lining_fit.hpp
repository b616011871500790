#pragma once
// The lining of one cross-section: which points are lining (the outlier rule), the
// robust circle and ellipse, the tape diameters, and whether the points form a
// lining at all (docs/analysis.md#outlier-rule). Never a made-up fit: a section
// that fails a check gets a status and no numbers.
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "tmls/analysis/circle_fit.hpp"
#include "tmls/analysis/ellipse_fit.hpp"

namespace tmls::analysis {

struct LiningFitOptions {
  // 1. Candidates: points at least this high above the track centre (drops the
  //    track bed, sleepers and rails).
  double min_up_m = 0.30;
  // 2. RANSAC start: circles through 3 candidates, fixed seed (same input => same output).
  int ransac_trials = 100;
  double ransac_band_m = 0.03;
  double min_radius_m = 0.5, max_radius_m = 20.0;
  // 3. Rejection: |r - median(r)| > max(k * 1.4826 * MAD, floor), repeated to a fixed point.
  double rejection_k = 3.0;
  double rejection_floor_m = 0.002;
  int rejection_rounds = 10;
  // 4. Checks.
  std::size_t min_points = 50;          // lining points
  double min_inlier_fraction = 0.5;     // of the candidates
  double min_coverage_rad = 3.141592653589793;  // round the centre: 2 pi - largest gap
  double max_rms_m = 0.02;
  // Tape diameters: points within this band of the line through the centre.
  double diameter_band_m = 0.10;

  bool is_valid(std::string* error = nullptr) const;
};

enum class SectionStatus : std::uint8_t { Ok, TooFewPoints, NoLining };
const char* status_name(SectionStatus status);  // "ok", "too_few_points", "no_lining"

struct LiningFit {
  SectionStatus status = SectionStatus::TooFewPoints;
  std::string reason;                    // why, when not ok
  std::size_t points = 0;                // all points of the section
  std::size_t candidates = 0;            // after the height rule
  std::size_t inliers = 0;               // lining points
  Circle circle;
  Ellipse ellipse;
  double horizontal_diameter_m = std::numeric_limits<double>::quiet_NaN();
  double vertical_diameter_m = std::numeric_limits<double>::quiet_NaN();
  bool invert_from_points = false;       // else the invert of the vertical diameter is the ellipse's
  double coverage_rad = 0.0;
  double rms_m = 0.0;                    // of the lining points' circle residuals
  double max_residual_m = 0.0;           // largest |circle residual| of a lining point
  double ovality() const { return (ellipse.semi_major_m - ellipse.semi_minor_m) / circle.radius_m; }
  // Per point (same order as the input): circle residual (m, + outside) and lining flag.
  std::vector<float> residual_m;
  std::vector<std::uint8_t> lining;
};

LiningFit fit_lining(std::span<const Vec2> points, const LiningFitOptions& options = {});

// The largest angular gap of the points round `centre`, radians: 2 pi - coverage.
double largest_angular_gap(std::span<const Vec2> points, const Vec2& centre);

// Where the lining crosses the line through the centre in direction u (unit): a
// quadratic fit of the distance along u against the offset across u, of the lining
// points within `band` of the line on the + side. NaN with fewer than 6 points or
// an offset span under a quarter of the band.
double lining_distance_along(std::span<const Vec2> points, std::span<const std::uint8_t> lining,
                             const Vec2& centre, const Vec2& u, double band_m);

}  // namespace tmls::analysis
