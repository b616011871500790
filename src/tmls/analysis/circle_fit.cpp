#include "tmls/analysis/circle_fit.hpp"

#include <Eigen/Dense>
#include <cmath>

namespace tmls::analysis {

std::optional<Circle> fit_circle_algebraic(std::span<const Vec2> points) {
  if (points.size() < 3) return std::nullopt;
  // Centred on the mean for conditioning.
  Vec2 mean = Vec2::Zero();
  for (const Vec2& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const Vec2& p0 : points) {
    const Vec2 p = p0 - mean;
    const Eigen::Vector3d row(p.x(), p.y(), 1.0);
    A += row * row.transpose();
    b -= row * p.squaredNorm();
  }
  Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
  if (ldlt.info() != Eigen::Success || std::abs(ldlt.vectorD().minCoeff()) < 1e-12 * std::abs(A.trace())) {
    return std::nullopt;
  }
  const Eigen::Vector3d x = ldlt.solve(b);
  const Vec2 c(-0.5 * x(0), -0.5 * x(1));
  const double r2 = c.squaredNorm() - x(2);
  if (!(r2 > 0.0) || !std::isfinite(r2)) return std::nullopt;
  return Circle{c + mean, std::sqrt(r2)};
}

std::optional<Circle> circle_through(const Vec2& a, const Vec2& b, const Vec2& c) {
  const Vec2 ab = b - a, ac = c - a;
  const double d = 2.0 * (ab.x() * ac.y() - ab.y() * ac.x());
  const double scale = ab.squaredNorm() * ac.norm();
  if (std::abs(d) < 1e-9 * std::max(scale, 1e-12)) return std::nullopt;
  const double ab2 = ab.squaredNorm(), ac2 = ac.squaredNorm();
  const Vec2 u((ac.y() * ab2 - ab.y() * ac2) / d, (ab.x() * ac2 - ac.x() * ab2) / d);
  return Circle{a + u, u.norm()};
}

Eigen::RowVector3d circle_residual_jacobian(const Circle& circle, const Vec2& p) {
  const Vec2 d = p - circle.centre;
  const double n = d.norm();
  return {-d.x() / n, -d.y() / n, -1.0};
}

Circle fit_circle_geometric(std::span<const Vec2> points, Circle start, int iterations) {
  Circle c = start;
  if (points.size() < 3) return c;
  for (int it = 0; it < iterations; ++it) {
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
    for (const Vec2& p : points) {
      const Vec2 d = p - c.centre;
      const double n = d.norm();
      if (n < 1e-12) continue;
      const Eigen::Vector3d J = circle_residual_jacobian(c, p).transpose();
      const double r = n - c.radius_m;
      JtJ += J * J.transpose();
      Jtr += J * r;
    }
    const Eigen::Vector3d step = JtJ.ldlt().solve(-Jtr);
    if (!step.allFinite()) break;
    c.centre += step.head<2>();
    c.radius_m += step(2);
    if (step.norm() < 1e-9) break;
  }
  return c;
}

}  // namespace tmls::analysis
