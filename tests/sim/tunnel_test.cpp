// Ray casting against the tunnel checked against exact distances.
#include "tmls/sim/tunnel.hpp"

#include <gtest/gtest.h>

#include <random>

#include "sim_test_util.hpp"
#include "tmls/core/angles.hpp"

namespace tmls::sim {
namespace {

using Kind = HorizontalElement::Kind;

AlignmentConfig curved() {
  AlignmentConfig c;
  c.start_heading_rad = deg_to_rad(70.0);
  c.start_grade = 0.03;
  c.horizontal = {{Kind::Straight, 20.0}, {Kind::Spiral, 30.0}, {Kind::Arc, 100.0, 300.0, -1, 0.12}};
  c.vertical = {{60.0, -0.02, 3000.0}};
  return c;
}

TEST(Tunnel, RayHitsLieOnTheWallAtTheRadiusOrOnTheBed) {
  const Alignment alignment(curved());
  TunnelConfig tc;
  tc.ring_length_m = 0.0;
  const Tunnel tunnel(tc, alignment);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int wall = 0, bed = 0;
  for (int i = 0; i < 2000; ++i) {
    const double s = 25.0 + 100.0 * (0.5 + 0.5 * u(rng));
    const AlignmentPoint ap = alignment.at(s);
    const Mat3 R_nav_body = R_nav_from_attitude(ap.attitude());
    const Vec3 origin = ap.position_nav + R_nav_body * Vec3(0.05 * u(rng), 0.3 * u(rng), 0.9 + 0.1 * u(rng));
    // Beams in the body y-z plane, tilted out of it by up to 1 deg (boresight, vibration).
    const double a = kPi * u(rng), tilt = deg_to_rad(1.0) * u(rng);
    const Vec3 dir_body(std::sin(tilt), -std::sin(a) * std::cos(tilt), -std::cos(a) * std::cos(tilt));
    const Vec3 dir = R_nav_body * dir_body;
    const RayHit hit = tunnel.cast(tunnel.frame(s + 0.05), origin, dir, {}, 0.075);
    ASSERT_NE(hit.surface, Surface::None);
    EXPECT_NEAR((hit.point_nav - origin).norm(), hit.range_m, 1e-9);
    const test::AxisDistance d = test::axis_distance(tunnel, alignment, hit.point_nav, s);
    if (hit.surface == Surface::Bed) {
      ++bed;
      EXPECT_NEAR(d.up_m, -(tc.axis_height_m + tc.bed_depth_m), 2e-6) << i;
      EXPECT_LT(d.radial_m, tc.inner_radius_m);
    } else {
      ++wall;
      EXPECT_NEAR(d.radial_m, tc.inner_radius_m, 2e-6) << i;
      EXPECT_GT(d.up_m, -(tc.axis_height_m + tc.bed_depth_m));
    }
  }
  EXPECT_GT(wall, 1000);
  EXPECT_GT(bed, 100);
}

TEST(Tunnel, RingJointsAreDeeperBands) {
  const Alignment alignment(curved());
  TunnelConfig tc;  // rings every 1.5 m
  const Tunnel tunnel(tc, alignment);
  const double s = 30.0;  // a joint (30 / 1.5 = 20 rings)
  const TunnelFrame f = tunnel.frame(s);
  const Vec3 origin = f.axis_nav - 0.75 * f.up;  // in the cross-section plane
  const RayHit joint = tunnel.cast(f, origin, f.left, {}, 0.075);
  EXPECT_EQ(joint.surface, Surface::Joint);
  EXPECT_NEAR(test::axis_distance(tunnel, alignment, joint.point_nav, s).radial_m,
              tc.inner_radius_m + tc.joint_depth_m, 2e-5);
  const TunnelFrame g = tunnel.frame(s + 0.5);
  const RayHit plain = tunnel.cast(g, g.axis_nav - 0.75 * g.up, g.left, {}, 0.075);
  EXPECT_EQ(plain.surface, Surface::Wall);
}

TEST(Tunnel, TargetsSitOnTheWallAtTheirCrossSection) {
  const Alignment alignment(curved());
  const Tunnel tunnel(TunnelConfig{}, alignment);
  for (TargetSide side : {TargetSide::Left, TargetSide::Right}) {
    const WallTarget t = tunnel.place_target({"T", 0.0, side, 2.0, true}, 80.0);
    const test::AxisDistance d = test::axis_distance(tunnel, alignment, t.centre_nav, 80.0);
    EXPECT_NEAR(d.s, 80.0, 1e-9);
    EXPECT_NEAR(d.radial_m, 2.7, 1e-9);
    EXPECT_NEAR(d.up_m, 2.0 - 1.75, 1e-9);
    const TunnelFrame f = tunnel.frame(80.0);
    EXPECT_EQ((t.centre_nav - f.axis_nav).dot(f.left) > 0.0, side == TargetSide::Left);
  }
}

}  // namespace
}  // namespace tmls::sim
