#include "tmls/analysis/lining_fit.hpp"
#include "tmls/core/numbers.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

namespace tmls::analysis {
namespace {

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

std::vector<Vec2> pick(std::span<const Vec2> points, const std::vector<std::uint8_t>& flag) {
  std::vector<Vec2> out;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (flag[i]) out.push_back(points[i]);
  return out;
}

// Stage 2: the best of `trials` circles through 3 random candidates, by the number of
// candidates within the band.
std::optional<Circle> ransac_circle(const std::vector<Vec2>& cand, const LiningFitOptions& o) {
  std::mt19937_64 rng(0x7365637469ULL);  // fixed: same input => same output
  std::uniform_int_distribution<std::size_t> any(0, cand.size() - 1);
  std::optional<Circle> best;
  std::size_t best_count = 0;
  // Count on a subsample of at most 1000 candidates: enough to rank circles.
  const std::size_t stride = std::max<std::size_t>(1, cand.size() / 1000);
  for (int t = 0; t < o.ransac_trials; ++t) {
    const auto c = circle_through(cand[any(rng)], cand[any(rng)], cand[any(rng)]);
    if (!c || c->radius_m < o.min_radius_m || c->radius_m > o.max_radius_m) continue;
    std::size_t count = 0;
    for (std::size_t i = 0; i < cand.size(); i += stride)
      if (std::abs(c->residual(cand[i])) < o.ransac_band_m) ++count;
    if (count > best_count) {
      best_count = count;
      best = c;
    }
  }
  return best;
}

// rms_m and max_residual_m of `fit`: the circle's residuals over the lining points.
void set_circle_residuals(LiningFit& fit, std::span<const Vec2> lining, const Circle& circle) {
  double ss = 0.0, worst = 0.0;
  for (const Vec2& p : lining) {
    const double r = circle.residual(p);
    ss += r * r;
    worst = std::max(worst, std::abs(r));
  }
  fit.rms_m = std::sqrt(ss / static_cast<double>(lining.size()));
  fit.max_residual_m = worst;
}

}  // namespace

bool LiningFitOptions::is_valid(std::string* error) const {
  auto fail = [&](const char* what) {
    if (error) *error = what;
    return false;
  };
  if (!(ransac_trials > 0)) return fail("ransac_trials must be > 0");
  if (!(ransac_band_m > 0.0)) return fail("ransac_band_m must be > 0");
  if (!(min_radius_m > 0.0 && max_radius_m > min_radius_m)) return fail("0 < min_radius_m < max_radius_m");
  if (!(rejection_k > 0.0 && rejection_floor_m >= 0.0)) return fail("rejection_k > 0, rejection_floor_m >= 0");
  if (!(min_points >= 6)) return fail("min_points must be >= 6");
  if (!(diameter_band_m > 0.0)) return fail("diameter_band_m must be > 0");
  return true;
}

const char* status_name(SectionStatus status) {
  switch (status) {
    case SectionStatus::Ok: return "ok";
    case SectionStatus::TooFewPoints: return "too_few_points";
    case SectionStatus::NoLining: return "no_lining";
  }
  return "?";
}

double largest_angular_gap(std::span<const Vec2> points, const Vec2& centre) {
  if (points.empty()) return 2.0 * std::numbers::pi;
  std::vector<double> a;
  a.reserve(points.size());
  for (const Vec2& p : points) a.push_back(std::atan2(p.y() - centre.y(), p.x() - centre.x()));
  std::sort(a.begin(), a.end());
  double gap = a.front() + 2.0 * std::numbers::pi - a.back();
  for (std::size_t i = 1; i < a.size(); ++i) gap = std::max(gap, a[i] - a[i - 1]);
  return gap;
}

double lining_distance_along(std::span<const Vec2> points, std::span<const std::uint8_t> lining,
                             const Vec2& centre, const Vec2& u, double band_m) {
  const Vec2 v(-u.y(), u.x());
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  double lo = band_m, hi = -band_m;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!lining[i]) continue;
    const Vec2 d = points[i] - centre;
    const double s = d.dot(u), o = d.dot(v);
    if (s <= 0.0 || std::abs(o) > band_m) continue;
    const Eigen::Vector3d row(1.0, o, o * o);
    A += row * row.transpose();
    b += row * s;
    ++n;
    lo = std::min(lo, o);
    hi = std::max(hi, o);
  }
  if (n < 6 || hi - lo < 0.25 * band_m) return kNaN;
  const Eigen::Vector3d x = A.ldlt().solve(b);
  return x.allFinite() ? x(0) : kNaN;
}

LiningFit fit_lining(std::span<const Vec2> points, const LiningFitOptions& o) {
  LiningFit fit;
  fit.points = points.size();
  fit.residual_m.assign(points.size(), 0.0f);
  fit.lining.assign(points.size(), 0);
  auto refuse = [&](SectionStatus status, std::string reason) {
    fit.status = status;
    fit.reason = std::move(reason);
    fit.inliers = 0;
    std::fill(fit.lining.begin(), fit.lining.end(), 0);
    return fit;
  };

  // 1. Candidates: above the track bed.
  std::vector<std::uint8_t> candidate(points.size(), 0);
  for (std::size_t i = 0; i < points.size(); ++i) candidate[i] = points[i].y() >= o.min_up_m;
  const std::vector<Vec2> cand = pick(points, candidate);
  fit.candidates = cand.size();
  if (cand.size() < o.min_points) {
    return refuse(SectionStatus::TooFewPoints,
                  fmt::format("{} points above the track bed, {} needed", cand.size(), o.min_points));
  }

  // 2. RANSAC start, then the geometric fit of the points within its band.
  const auto start = ransac_circle(cand, o);
  if (!start) return refuse(SectionStatus::NoLining, "no circle of a plausible radius through the points");
  Circle circle = *start;
  std::vector<std::uint8_t> in(points.size(), 0);
  for (std::size_t i = 0; i < points.size(); ++i)
    in[i] = candidate[i] && std::abs(circle.residual(points[i])) < o.ransac_band_m;

  // 3. Rejection rounds to a fixed point.
  for (int round = 0; round < o.rejection_rounds; ++round) {
    const std::vector<Vec2> lining = pick(points, in);
    if (lining.size() < 3) break;
    circle = fit_circle_geometric(lining, circle);
    std::vector<double> r;
    r.reserve(lining.size());
    for (const Vec2& p : lining) r.push_back(circle.residual(p));
    const double med = median_of(r);
    for (double& x : r) x = std::abs(x - med);
    const double sigma = 1.4826 * median_of(r);
    const double limit = std::max(o.rejection_k * sigma, o.rejection_floor_m);
    bool changed = false;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const std::uint8_t now = candidate[i] && std::abs(circle.residual(points[i]) - med) <= limit;
      changed |= now != in[i];
      in[i] = now;
    }
    if (!changed) break;
  }
  std::vector<Vec2> lining = pick(points, in);
  fit.inliers = lining.size();
  if (lining.size() < o.min_points) {
    return refuse(SectionStatus::TooFewPoints, fmt::format("{} lining points, {} needed", lining.size(), o.min_points));
  }
  if (static_cast<double>(lining.size()) < o.min_inlier_fraction * static_cast<double>(cand.size())) {
    return refuse(SectionStatus::NoLining, fmt::format("only {} of {} points lie on one circle", lining.size(), cand.size()));
  }
  if (circle.radius_m < o.min_radius_m || circle.radius_m > o.max_radius_m) {
    return refuse(SectionStatus::NoLining, fmt::format("radius {:.3f} m is not plausible", circle.radius_m));
  }
  fit.coverage_rad = 2.0 * std::numbers::pi - largest_angular_gap(lining, circle.centre);
  if (fit.coverage_rad < o.min_coverage_rad) {
    return refuse(SectionStatus::NoLining,
                  fmt::format("the lining points cover {:.0f} deg round the centre, {:.0f} needed",
                              fit.coverage_rad * 180.0 / std::numbers::pi, o.min_coverage_rad * 180.0 / std::numbers::pi));
  }
  set_circle_residuals(fit, lining, circle);
  if (fit.rms_m > o.max_rms_m) {
    return refuse(SectionStatus::NoLining, fmt::format("the circle's RMS residual {:.1f} mm is too large", fit.rms_m * 1e3));
  }
  // 3b. The same rejection on the ellipse's residuals: on an oval ring the circle's
  // residuals carry the ovality (+-4 mm for +-4 mm semi-axes), which widens the circle's
  // limit enough to keep ring joints and trays close to the wall.
  auto ellipse = fit_ellipse(lining, circle);
  if (!ellipse) return refuse(SectionStatus::NoLining, "the ellipse fit did not converge");
  for (int round = 0; round < o.rejection_rounds; ++round) {
    std::vector<double> r;
    for (std::size_t i = 0; i < points.size(); ++i)
      if (in[i]) r.push_back(ellipse->residual(points[i]));
    const double med = median_of(r);
    for (double& x : r) x = std::abs(x - med);
    const double limit = std::max(o.rejection_k * 1.4826 * median_of(r), o.rejection_floor_m);
    bool changed = false;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const std::uint8_t now = candidate[i] && std::abs(ellipse->residual(points[i]) - med) <= limit;
      changed |= now != in[i];
      in[i] = now;
    }
    if (!changed) break;
    lining = pick(points, in);
    if (lining.size() < o.min_points) break;
    circle = fit_circle_geometric(lining, circle);
    ellipse = fit_ellipse(lining, *ellipse);
    if (!ellipse) return refuse(SectionStatus::NoLining, "the ellipse fit did not converge");
  }
  fit.inliers = lining.size();
  if (lining.size() < o.min_points) {
    return refuse(SectionStatus::TooFewPoints, fmt::format("{} lining points, {} needed", lining.size(), o.min_points));
  }
  set_circle_residuals(fit, lining, circle);
  fit.coverage_rad = 2.0 * std::numbers::pi - largest_angular_gap(lining, circle.centre);

  fit.status = SectionStatus::Ok;
  fit.circle = circle;
  fit.ellipse = *ellipse;
  fit.lining = in;
  for (std::size_t i = 0; i < points.size(); ++i) fit.residual_m[i] = static_cast<float>(circle.residual(points[i]));

  // Tape diameters through the fitted centre, from the points.
  const Vec2 c = circle.centre;
  const double left = lining_distance_along(points, fit.lining, c, Vec2(1, 0), o.diameter_band_m);
  const double right = lining_distance_along(points, fit.lining, c, Vec2(-1, 0), o.diameter_band_m);
  const double crown = lining_distance_along(points, fit.lining, c, Vec2(0, 1), o.diameter_band_m);
  double invert = lining_distance_along(points, fit.lining, c, Vec2(0, -1), o.diameter_band_m);
  fit.invert_from_points = std::isfinite(invert);
  if (!fit.invert_from_points) invert = fit.ellipse.distance_along(c, Vec2(0, -1));
  fit.horizontal_diameter_m = left + right;
  fit.vertical_diameter_m = crown + invert;
  return fit;
}

}  // namespace tmls::analysis
