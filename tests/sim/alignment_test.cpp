// Alignment geometry checked analytically.
#include "tmls/sim/alignment.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tmls/core/angles.hpp"
#include "tmls/core/error.hpp"

namespace tmls::sim {
namespace {

using Kind = HorizontalElement::Kind;

AlignmentConfig spiral_arc_spiral(int direction, double radius = 400.0, double spiral = 60.0, double arc = 100.0,
                                  double cant = 0.09) {
  AlignmentConfig c;
  c.start_position_nav = Vec3(0.0, 0.0, 0.0);
  c.start_heading_rad = 0.0;  // north
  c.horizontal = {{Kind::Straight, 50.0},
                  {Kind::Spiral, spiral},
                  {Kind::Arc, arc, radius, direction, cant},
                  {Kind::Spiral, spiral},
                  {Kind::Straight, 50.0}};
  return c;
}

TEST(Alignment, HeadingAlongClothoidIsQuadraticThenLinear) {
  const double R = 400.0, L = 60.0;
  const Alignment a(spiral_arc_spiral(+1, R, L));
  // Spiral from the straight: heading = u^2 / (2 R L) (SPEC 1 heading clockwise: a right curve grows it).
  for (double u : {0.0, 10.0, 30.0, 59.0}) EXPECT_NEAR(a.heading(50.0 + u), u * u / (2.0 * R * L), 1e-12) << u;
  // Arc: linear at 1/R from L/(2R).
  for (double u : {0.0, 40.0, 100.0}) EXPECT_NEAR(a.heading(110.0 + u), L / (2.0 * R) + u / R, 1e-12) << u;
  // Total turn = (L + arc) / R; a curve to the left turns the other way, modulo 2 pi.
  EXPECT_NEAR(a.heading(300.0), (60.0 + 100.0) / R, 1e-12);
  const Alignment left(spiral_arc_spiral(-1, R, L));
  EXPECT_NEAR(left.heading(300.0), kTwoPi - (60.0 + 100.0) / R, 1e-12);
  EXPECT_NEAR(a.at(80.0).curvature, 30.0 / (R * L), 1e-15);
}

TEST(Alignment, ClothoidPositionMatchesFresnelSeries) {
  const double R = 300.0, L = 80.0, A2 = R * L;
  const Alignment a(spiral_arc_spiral(+1, R, L));
  for (double l : {20.0, 50.0, 80.0}) {
    // Clothoid from heading 0 (north) turning right, Fresnel series with x = l^2 / (2 A2):
    // east = l sum (-1)^n x^(2n+1) / ((4n+3)(2n+1)!), north = l sum (-1)^n x^(2n) / ((4n+1)(2n)!).
    const double x = l * l / (2.0 * A2);
    double east = 0.0, north = 0.0, fact = 1.0;  // fact = m!
    for (int m = 0; m < 16; ++m) {
      if (m > 0) fact *= m;
      const double term = std::pow(x, m) / fact * ((m / 2) % 2 == 0 ? 1.0 : -1.0);
      if (m % 2 == 0) north += l * term / (2 * m + 1);
      else east += l * term / (2 * m + 1);
    }
    const Vec3 p = a.position(50.0 + l);
    EXPECT_NEAR(p.x(), east, 1e-9) << l;
    EXPECT_NEAR(p.y(), 50.0 + north, 1e-9) << l;
  }
}

TEST(Alignment, CantSignFollowsSpec1AndRampsAlongSpirals) {
  const double cant = 0.09;
  const Alignment right(spiral_arc_spiral(+1, 400.0, 60.0, 100.0, cant));
  const Alignment left(spiral_arc_spiral(-1, 400.0, 60.0, 100.0, cant));
  // SPEC 1: a curve to the left rolls negative, to the right positive; roll = asin(cant / 1.5 m).
  EXPECT_NEAR(right.at(150.0).roll, std::asin(cant / 1.5), 1e-12);
  EXPECT_NEAR(left.at(150.0).roll, -std::asin(cant / 1.5), 1e-12);
  EXPECT_NEAR(right.at(80.0).cant_m, 0.5 * cant, 1e-12);  // half way along the entry spiral
  EXPECT_NEAR(right.at(240.0).cant_m, 0.5 * cant, 1e-12);  // and along the exit spiral
  EXPECT_DOUBLE_EQ(right.at(20.0).roll, 0.0);
  EXPECT_DOUBLE_EQ(right.at(290.0).roll, 0.0);
  // The left side is up in a right curve: left axis has a positive up component.
  const Mat3 R_nav_body = R_nav_from_attitude(right.at(150.0).attitude());
  EXPECT_GT(left_axis(R_nav_body).z(), 0.0);
}

TEST(Alignment, PositionDerivativeEqualsForwardAxis) {
  AlignmentConfig c = spiral_arc_spiral(-1, 350.0, 50.0, 120.0);
  c.start_heading_rad = deg_to_rad(123.0);
  c.start_grade = 0.02;
  c.vertical = {{80.0, -0.01, 4000.0}, {220.0, 0.01, 3000.0}};
  const Alignment a(c);
  const double h = 1e-3;
  for (double s = 1.0; s < 320.0; s += 7.3) {
    const Vec3 derivative = (a.position(s + h) - a.position(s - h)) / (2.0 * h);
    const Vec3 forward = forward_axis(R_nav_from_attitude(a.at(s).attitude()));
    EXPECT_NEAR((derivative - forward).norm(), 0.0, 1e-8) << "s = " << s;
    EXPECT_NEAR(derivative.norm(), 1.0, 1e-8);  // s is the 3D arc length (SPEC 1 chainage)
  }
}

TEST(Alignment, VerticalCurveGradeIsLinearAndPitchIsItsAtan) {
  AlignmentConfig c = spiral_arc_spiral(+1);
  c.start_grade = 0.01;
  c.vertical = {{150.0, -0.02, 5000.0}};  // curve length 5000 * 0.03 = 150 m, from 75 to 225
  const Alignment a(c);
  EXPECT_NEAR(a.at(50.0).grade, 0.01, 1e-15);
  EXPECT_NEAR(a.at(150.0).grade, -0.005, 1e-12);
  EXPECT_NEAR(a.at(112.5).grade, 0.0025, 1e-12);
  EXPECT_NEAR(a.at(250.0).grade, -0.02, 1e-15);
  EXPECT_NEAR(a.at(150.0).pitch, std::atan(-0.005), 1e-12);
  // Height gained on the constant grade: sin(atan(g)) per metre of 3D length.
  EXPECT_NEAR(a.position(60.0).z() - a.position(10.0).z(), 50.0 * std::sin(std::atan(0.01)), 1e-9);
}

TEST(Alignment, MetroLimitsAreValidated) {
  EXPECT_THROW(Alignment(spiral_arc_spiral(+1, 250.0)), InputError);
  EXPECT_THROW(Alignment(spiral_arc_spiral(+1, 400.0, 60.0, 100.0, 0.15)), InputError);
  AlignmentConfig steep = spiral_arc_spiral(+1);
  steep.vertical = {{100.0, 0.035, 5000.0}};
  EXPECT_THROW(Alignment{steep}, InputError);
  AlignmentConfig sharp = spiral_arc_spiral(+1);
  sharp.vertical = {{100.0, 0.02, 2000.0}};
  EXPECT_THROW(Alignment{sharp}, InputError);
  AlignmentConfig overlap = spiral_arc_spiral(+1);
  overlap.vertical = {{100.0, 0.03, 5000.0}, {120.0, -0.03, 5000.0}};
  EXPECT_THROW(Alignment{overlap}, InputError);
}

}  // namespace
}  // namespace tmls::sim
