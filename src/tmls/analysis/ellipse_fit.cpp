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

Eigen::Matrix<double, 1, 5> sampson_jacobian(const Ellipse& e, const Vec2& p) {
  // q = p - c, g = M q, n = |g|, F = q^T g - 1, d = F / (2 n):
  // dF/dc = -2 g, dF/dM11 = q1^2, dF/dM12 = 2 q1 q2, dF/dM22 = q2^2;
  // dg/dc = -M, dg/dM11 = (q1, 0), dg/dM12 = (q2, q1), dg/dM22 = (0, q2); dn = g . dg / n;
  // dd = dF / (2 n) - F dn / (2 n^2).
  const Vec2 q = p - e.centre;
  const Vec2 g = e.M * q;
  const double n = g.norm(), F = q.dot(g) - 1.0;
  Eigen::Matrix<double, 1, 5> J;
  const Vec2 dn_dc = -(e.M * g) / n;  // (-M)^T g / n, M symmetric
  const Vec2 dF_dc = -2.0 * g;
  for (int k = 0; k < 2; ++k) J(k) = dF_dc(k) / (2.0 * n) - F * dn_dc(k) / (2.0 * n * n);
  const double dF[3] = {q.x() * q.x(), 2.0 * q.x() * q.y(), q.y() * q.y()};
  const double dn[3] = {g.x() * q.x() / n, (g.x() * q.y() + g.y() * q.x()) / n, g.y() * q.y() / n};
  for (int k = 0; k < 3; ++k) J(2 + k) = dF[k] / (2.0 * n) - F * dn[k] / (2.0 * n * n);
  return J;
}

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
  const double m = 1.0 / (start.radius_m * start.radius_m);
  Ellipse e;
  e.centre = start.centre;
  e.M = Eigen::Matrix2d::Identity() * m;
  return fit_ellipse(points, e, iterations);
}

std::optional<Ellipse> fit_ellipse(std::span<const Vec2> points, const Ellipse& start, int iterations) {
  if (points.size() < 5 || !(start.M.trace() > 0.0)) return std::nullopt;
  Params x;
  x << start.centre.x(), start.centre.y(), start.M(0, 0), start.M(0, 1), start.M(1, 1);
  const double m = 0.5 * start.M.trace();
  for (int it = 0; it < iterations; ++it) {
    Ellipse e;
    e.centre = Vec2(x(0), x(1));
    e.M << x(2), x(3), x(3), x(4);
    Eigen::Matrix<double, 5, 5> JtJ = Eigen::Matrix<double, 5, 5>::Zero();
    Params Jtr = Params::Zero();
    for (const Vec2& p : points) {
      const Eigen::Matrix<double, 5, 1> J = sampson_jacobian(e, p).transpose();
      const double r = sampson(x, p);
      JtJ.selfadjointView<Eigen::Lower>().rankUpdate(J);
      Jtr += J * r;
    }
    const Params step = JtJ.selfadjointView<Eigen::Lower>().ldlt().solve(-Jtr);
    if (!step.allFinite()) return std::nullopt;
    x += step;
    // 1e-8 m on the centre, 1e-8 relative on M (1e-8 m on a radius of metres).
    if (std::abs(step(0)) + std::abs(step(1)) < 1e-8 && step.tail<3>().norm() < 1e-8 * m) break;
  }
  Eigen::Matrix2d M;
  M << x(2), x(3), x(3), x(4);
  return ellipse_from_matrix(Vec2(x(0), x(1)), M);
}

}  // namespace tmls::analysis
