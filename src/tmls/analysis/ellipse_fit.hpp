#pragma once
// Ellipse fit in the section plane (docs/analysis.md#fits). The ellipse is
// (p - c)^T M (p - c) = 1 with M symmetric positive definite: five parameters
// (c_x, c_y, M_11, M_12, M_22) that stay well conditioned for a near circle (where
// semi-axes and angle are not), started from the fitted circle (M = I / R^2).
// Minimised: the sum of squared Sampson distances d_i = F(p_i) / |grad F(p_i)|,
// F = (p - c)^T M (p - c) - 1, the first-order geometric distance (its error is of
// order d^2 / R: below 1e-6 m for residuals of a few mm on a 2.7 m lining).
#include <Eigen/Core>
#include <cmath>
#include <optional>
#include <span>

#include "tmls/analysis/circle_fit.hpp"

namespace tmls::analysis {

struct Ellipse {
  Vec2 centre = Vec2::Zero();
  Eigen::Matrix2d M = Eigen::Matrix2d::Identity();
  double semi_major_m = 0.0, semi_minor_m = 0.0;
  double major_axis_rad = 0.0;   // from `across`, counter-clockwise, in [0, pi)
  // Sampson distance, + outside.
  double residual(const Vec2& p) const;
  // Distance from `from` (inside) to the ellipse along the unit direction u.
  double distance_along(const Vec2& from, const Vec2& u) const {
    const Vec2 q = from - centre;
    const double a = u.dot(M * u), b = u.dot(M * q), c = q.dot(M * q) - 1.0;
    return (-b + std::sqrt(b * b - a * c)) / a;
  }
};

// Semi-axes and angle from centre and M; nullopt when M is not positive definite.
std::optional<Ellipse> ellipse_from_matrix(const Vec2& centre, const Eigen::Matrix2d& M);

// d (Sampson distance) / d (c_x, c_y, M_11, M_12, M_22) at p (derivation in the .cpp;
// checked against central differences in the tests).
Eigen::Matrix<double, 1, 5> sampson_jacobian(const Ellipse& ellipse, const Vec2& p);

// Gauss-Newton on the Sampson distances from the circle `start` (or an ellipse).
// nullopt when fewer than 5 points or M leaves the positive definite cone.
std::optional<Ellipse> fit_ellipse(std::span<const Vec2> points, const Circle& start, int iterations = 20);
std::optional<Ellipse> fit_ellipse(std::span<const Vec2> points, const Ellipse& start, int iterations = 20);

}  // namespace tmls::analysis
