#pragma once
// Circle fits in the section plane (docs/analysis.md#fits): the algebraic fit of
// Kasa (1976) as a start, the circle through three points (RANSAC samples) and the
// geometric least-squares fit, minimising sum (|p_i - c| - R)^2 by Gauss-Newton.
#include <optional>
#include <span>

#include "tmls/analysis/section_frame.hpp"

namespace tmls::analysis {

struct Circle {
  Vec2 centre = Vec2::Zero();
  double radius_m = 0.0;
  // Signed distance of p from the circle, + outside.
  double residual(const Vec2& p) const { return (p - centre).norm() - radius_m; }
};

// x^2 + y^2 + D x + E y + F = 0 in the least-squares sense; nullopt with < 3 points
// or points on a line.
std::optional<Circle> fit_circle_algebraic(std::span<const Vec2> points);

// The circle through a, b, c; nullopt when they are (nearly) collinear.
std::optional<Circle> circle_through(const Vec2& a, const Vec2& b, const Vec2& c);

// d residual / d (c_x, c_y, R) at p: (-(p - c)/|p - c|, -1).
Eigen::RowVector3d circle_residual_jacobian(const Circle& circle, const Vec2& p);

// Geometric fit from `start`: residual r_i = |p_i - c| - R, Jacobian
// dr/dc = -(p_i - c)/|p_i - c|, dr/dR = -1 (checked numerically in the tests).
// Stops when the step is below 1e-9 m or after `iterations`.
Circle fit_circle_geometric(std::span<const Vec2> points, Circle start, int iterations = 20);

}  // namespace tmls::analysis
