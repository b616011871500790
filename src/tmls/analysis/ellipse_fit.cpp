#include "tmls/analysis/ellipse_fit.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <numbers>

namespace tmls::analysis {
namespace {

using Params = Eigen::Matrix<double, 5, 1>;  // c_x, c_y, M_11, M_12, M_22

double sampson(const Params& x, const Vec2& p) {
  const Vec2 q(p.x() - x(0), p.y() - x(1));
  const Vec2 g(x(2) * q.x() + x(3) * q.y(), x(3) * q.x() + x(4) * q.y());  // M q
  const double F = q.dot(g) - 1.0;
  return F / (2.0 * g.norm());
}

}  // namespace

double Ellipse::residual(const Vec2& p) const {
  Params x;
  x << centre.x(), centre.y(), M(0, 0), M(0, 1), M(1, 1);
  return sampson(x, p);
}

std::optional<Ellipse> ellipse_from_matrix(const Vec2& centre, const Eigen::Matrix2d& M) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(M);
  if (eig.info() != Eigen::Success) return std::nullopt;
  const Eigen::Vector2d lambda = eig.eigenvalues();  // ascending
  if (!(lambda(0) > 0.0)) return std::nullopt;
  Ellipse e;
  e.centre = centre;
  e.M = M;
  e.semi_major_m = 1.0 / std::sqrt(lambda(0));
  e.semi_minor_m = 1.0 / std::sqrt(lambda(1));
  const Eigen::Vector2d v = eig.eigenvectors().col(0);
  double angle = std::atan2(v.y(), v.x());
  if (angle < 0.0) angle += std::numbers::pi;
  if (angle >= std::numbers::pi) angle -= std::numbers::pi;
  e.major_axis_rad = angle;
  return e;
}

std::optional<Ellipse> fit_ellipse(std::span<const Vec2> points, const Circle& start, int iterations) {
  if (points.size() < 5 || !(start.radius_m > 0.0)) return std::nullopt;
  Params x;
  const double m = 1.0 / (start.radius_m * start.radius_m);
  x << start.centre.x(), start.centre.y(), m, 0.0, m;
  const Params h = (Params() << 1e-6, 1e-6, 1e-6 * m, 1e-6 * m, 1e-6 * m).finished();
  for (int it = 0; it < iterations; ++it) {
    Eigen::Matrix<double, 5, 5> JtJ = Eigen::Matrix<double, 5, 5>::Zero();
    Params Jtr = Params::Zero();
    for (const Vec2& p : points) {
      Eigen::Matrix<double, 5, 1> J;
      for (int k = 0; k < 5; ++k) {
        Params xp = x, xm = x;
        xp(k) += h(k);
        xm(k) -= h(k);
        J(k) = (sampson(xp, p) - sampson(xm, p)) / (2.0 * h(k));
      }
      const double r = sampson(x, p);
      JtJ += J * J.transpose();
      Jtr += J * r;
    }
    const Params step = JtJ.ldlt().solve(-Jtr);
    if (!step.allFinite()) return std::nullopt;
    x += step;
    if (std::abs(step(0)) + std::abs(step(1)) < 1e-10 && step.tail<3>().norm() < 1e-10 * m) break;
  }
  Eigen::Matrix2d M;
  M << x(2), x(3), x(3), x(4);
  return ellipse_from_matrix(Vec2(x(0), x(1)), M);
}

}  // namespace tmls::analysis
