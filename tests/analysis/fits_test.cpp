// Circle, ellipse and lining fits on synthetic sections with exact truth.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "tmls/analysis/circle_fit.hpp"
#include "tmls/analysis/ellipse_fit.hpp"
#include "tmls/analysis/lining_fit.hpp"

namespace tmls::analysis {
namespace {

constexpr double kPi = std::numbers::pi;

// Points on the ellipse (a along `angle`, b across it) round `centre`, from angle
// `from` to `to` (polar angle round the centre), with radial noise.
std::vector<Vec2> ellipse_points(Vec2 centre, double a, double b, double angle, double from, double to, int n, double noise,
                                 std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, noise);
  std::vector<Vec2> out;
  const Vec2 u(std::cos(angle), std::sin(angle)), v(-u.y(), u.x());
  for (int i = 0; i < n; ++i) {
    const double t = from + (to - from) * i / (n - 1);
    const Vec2 dir(std::cos(t), std::sin(t));
    const double du = dir.dot(u), dv = dir.dot(v);
    const double r = 1.0 / std::sqrt(du * du / (a * a) + dv * dv / (b * b));
    out.push_back(centre + (r + g(rng)) * dir);
  }
  return out;
}

TEST(CircleFit, JacobianMatchesNumericalDerivative) {
  const Circle c{Vec2(0.3, 1.7), 2.7};
  const Vec2 p(2.1, 3.3);
  const Eigen::RowVector3d J = circle_residual_jacobian(c, p);
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    Circle cp = c, cm = c;
    if (k < 2) {
      cp.centre(k) += h;
      cm.centre(k) -= h;
    } else {
      cp.radius_m += h;
      cm.radius_m -= h;
    }
    EXPECT_NEAR(J(k), (cp.residual(p) - cm.residual(p)) / (2 * h), 1e-8) << k;
  }
}

TEST(CircleFit, GeometricFitRecoversTruthOnAPartialArc) {
  std::mt19937 rng(3);
  const auto pts = ellipse_points(Vec2(0.01, 1.75), 2.7, 2.7, 0.0, -0.35, kPi + 0.35, 4000, 0.0005, rng);
  const auto start = fit_circle_algebraic(pts);
  ASSERT_TRUE(start);
  const Circle c = fit_circle_geometric(pts, *start);
  EXPECT_NEAR(c.radius_m, 2.7, 1e-4);
  EXPECT_NEAR(c.centre.x(), 0.01, 1e-4);
  EXPECT_NEAR(c.centre.y(), 1.75, 1e-4);
  EXPECT_FALSE(fit_circle_algebraic(std::vector<Vec2>{{0, 0}, {1, 1}, {2, 2}}));
  EXPECT_FALSE(circle_through(Vec2(0, 0), Vec2(1, 1), Vec2(2, 2)));
}

TEST(EllipseFit, SampsonJacobianMatchesNumericalDerivative) {
  Ellipse e;
  e.centre = Vec2(0.02, 1.74);
  e.M << 1.0 / (2.71 * 2.71), 0.0004, 0.0004, 1.0 / (2.69 * 2.69);
  for (const Vec2& p : {Vec2(2.5, 2.9), Vec2(-1.0, 4.3), Vec2(0.3, -0.5)}) {
    const Eigen::Matrix<double, 1, 5> J = sampson_jacobian(e, p);
    for (int k = 0; k < 5; ++k) {
      Ellipse a = e, b = e;
      const double h = k < 2 ? 1e-6 : 1e-8;
      auto bump = [&](Ellipse& x, double d) {
        if (k == 0) x.centre.x() += d;
        if (k == 1) x.centre.y() += d;
        if (k == 2) x.M(0, 0) += d;
        if (k == 3) { x.M(0, 1) += d; x.M(1, 0) += d; }
        if (k == 4) x.M(1, 1) += d;
      };
      bump(a, h);
      bump(b, -h);
      const double numeric = (a.residual(p) - b.residual(p)) / (2 * h);
      EXPECT_NEAR(J(k), numeric, 1e-6 * std::max(1.0, std::abs(numeric))) << k;
    }
  }
}

TEST(EllipseFit, RecoversSemiAxesAndAngle) {
  std::mt19937 rng(5);
  for (double angle_deg : {0.0, 30.0, 90.0, 150.0}) {
    const double angle = angle_deg * kPi / 180.0;
    const auto pts = ellipse_points(Vec2(-0.02, 1.76), 2.705, 2.695, angle, -0.4, kPi + 0.4, 5000, 0.0005, rng);
    const Circle c = fit_circle_geometric(pts, *fit_circle_algebraic(pts));
    const auto e = fit_ellipse(pts, c);
    ASSERT_TRUE(e);
    EXPECT_NEAR(e->semi_major_m, 2.705, 2e-4) << angle_deg;
    EXPECT_NEAR(e->semi_minor_m, 2.695, 2e-4) << angle_deg;
    double d = std::abs(e->major_axis_rad - angle);
    d = std::min(d, kPi - d);
    EXPECT_LT(d * 180.0 / kPi, 2.0) << angle_deg;
    // The Sampson distance of a point 3 mm outside is 3 mm.
    const Vec2 u(std::cos(angle), std::sin(angle));
    EXPECT_NEAR(e->residual(e->centre + (e->semi_major_m + 0.003) * u), 0.003, 1e-5);
  }
}

// A section as the scanner sees it: lining with a 6 mm ring joint, the track bed, two
// rails, a cable tray 8 cm inside the wall, some flying points.
std::vector<Vec2> tunnel_section(std::mt19937& rng, double squat = 0.0) {
  std::vector<Vec2> pts = ellipse_points(Vec2(0.0, 1.75), 2.7 + squat, 2.7 - squat, 0.0, -0.3, kPi + 0.3, 3000, 0.0005, rng);
  const auto joint = ellipse_points(Vec2(0.0, 1.75), 2.706 + squat, 2.706 - squat, 0.0, 0.2, 2.9, 300, 0.0005, rng);
  pts.insert(pts.end(), joint.begin(), joint.end());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 800; ++i) pts.emplace_back(2.0 * u(rng), -0.25);                 // bed
  for (int i = 0; i < 100; ++i) pts.emplace_back(0.75 + 0.03 * u(rng), 0.0);           // rails
  for (int i = 0; i < 100; ++i) pts.emplace_back(-0.75 + 0.03 * u(rng), 0.0);
  for (int i = 0; i < 150; ++i) {
    const double t = 2.4 + 0.1 * u(rng);  // cable tray on the right wall, upper
    pts.push_back(Vec2(0.0, 1.75) + 2.62 * Vec2(std::cos(t), std::sin(t)));
  }
  for (int i = 0; i < 30; ++i) pts.emplace_back(2.0 * u(rng), 1.75 + 2.0 * u(rng));   // flying points
  return pts;
}

TEST(LiningFit, RejectsBedRailsCablesJointsAndKeepsTheLining) {
  std::mt19937 rng(11);
  const auto pts = tunnel_section(rng);
  const LiningFit f = fit_lining(pts);
  ASSERT_EQ(f.status, SectionStatus::Ok) << f.reason;
  EXPECT_NEAR(f.circle.radius_m, 2.7, 2e-4);
  EXPECT_NEAR(f.circle.centre.y(), 1.75, 2e-4);
  EXPECT_NEAR(f.horizontal_diameter_m, 5.4, 5e-4);
  EXPECT_NEAR(f.vertical_diameter_m, 5.4, 5e-4);
  EXPECT_FALSE(f.invert_from_points);  // the bed hides the invert
  EXPECT_LT(f.rms_m, 0.001);
  // Every bed, rail and cable point is out; the lining (first 3000) nearly all in.
  std::size_t lining_in = 0;
  for (std::size_t i = 0; i < 3000; ++i) lining_in += f.lining[i];
  EXPECT_GT(lining_in, 2950u);
  for (std::size_t i = 3300; i < 3300 + 1000 + 150; ++i) EXPECT_FALSE(f.lining[i]) << i;
  // Joint points (6 mm out) are outliers at 0.5 mm noise.
  std::size_t joint_in = 0;
  for (std::size_t i = 3000; i < 3300; ++i) joint_in += f.lining[i];
  EXPECT_LT(joint_in, 5u);
}

TEST(LiningFit, SquattedSection) {
  std::mt19937 rng(12);
  const LiningFit f = fit_lining(tunnel_section(rng, 0.004));
  ASSERT_EQ(f.status, SectionStatus::Ok) << f.reason;
  EXPECT_NEAR(f.horizontal_diameter_m, 5.408, 5e-4);
  EXPECT_NEAR(f.vertical_diameter_m, 5.392, 5e-4);
  EXPECT_NEAR(f.ellipse.semi_major_m - f.ellipse.semi_minor_m, 0.008, 3e-4);
}

TEST(LiningFit, RefusesTooFewPointsAndWhatIsNotALining) {
  std::mt19937 rng(13);
  // Too few.
  auto few = ellipse_points(Vec2(0.0, 1.75), 2.7, 2.7, 0.0, 0.0, kPi, 30, 0.0005, rng);
  EXPECT_EQ(fit_lining(few).status, SectionStatus::TooFewPoints);
  // A flat wall (an open cut): no circle of a plausible radius carries the points.
  std::vector<Vec2> wall;
  for (int i = 0; i < 2000; ++i) wall.emplace_back(2.5, 0.3 + 4.0 * i / 2000.0);
  const LiningFit w = fit_lining(wall);
  EXPECT_EQ(w.status, SectionStatus::NoLining) << w.reason;
  // A quarter of a lining: a circle fits, but it covers 90 deg round its centre.
  const auto quarter = ellipse_points(Vec2(0.0, 1.75), 2.7, 2.7, 0.0, 0.2, 0.2 + kPi / 2, 2000, 0.0005, rng);
  const LiningFit q = fit_lining(quarter);
  EXPECT_EQ(q.status, SectionStatus::NoLining) << q.reason;
  EXPECT_NE(q.reason.find("cover"), std::string::npos) << q.reason;
  // Scatter: no lining.
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::vector<Vec2> cloud;
  for (int i = 0; i < 3000; ++i) cloud.emplace_back(u(rng), 2.0 + u(rng));
  EXPECT_EQ(fit_lining(cloud).status, SectionStatus::NoLining);
  // A refused section carries no numbers.
  EXPECT_EQ(q.inliers, 0u);
}

}  // namespace
}  // namespace tmls::analysis
