#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tmls/core/angles.hpp"
#include "tmls/scan/targets.hpp"

namespace tmls::scan {
namespace {

struct DiscSample {
  std::vector<Vec3> points;
  std::vector<std::uint32_t> profile;
};

// Bright returns of a flat disc (centre c, normal n towards the origin) seen by
// profile planes x = const every `spacing_m` (random phase), beam steps of `step_rad`
// (random phase) from the origin, range noise `noise_m`.
DiscSample sample_disc(const Vec3& c, const Vec3& n, double diameter, double spacing_m, double step_rad,
                       double noise_m, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> phase(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, noise_m);
  DiscSample s;
  const double R = 0.5 * diameter;
  const double x0 = c.x() - R - spacing_m * phase(rng);
  const double a0 = phase(rng) * step_rad;
  for (std::uint32_t k = 0; x0 + k * spacing_m <= c.x() + R + spacing_m; ++k) {
    const double x = x0 + k * spacing_m;
    // Only the beams near the disc (the rest of the turn sees no disc).
    const double a_centre = std::atan2(-c.y(), -c.z());
    const double half_window = 1.5 * R / std::hypot(c.y(), c.z()) + 0.05;
    const double first = a_centre - half_window;
    for (double a = a0 + step_rad * std::ceil((first - a0) / step_rad); a < a_centre + half_window; a += step_rad) {
      // Ray from the origin in the plane x = const... the scanner origin moves with
      // the profile: origin (x, 0, 0), direction (0, -sin a, -cos a).
      const Vec3 o(x, 0.0, 0.0), d(0.0, -std::sin(a), -std::cos(a));
      const double den = n.dot(d);
      if (std::fabs(den) < 1e-9) continue;
      const double r = n.dot(c - o) / den;
      if (r <= 0.0) continue;
      if ((o + r * d - c).norm() > R) continue;
      s.points.push_back(o + (r + noise(rng)) * d);
      s.profile.push_back(k);
    }
  }
  return s;
}

TEST(DiscFit, CentreWithinAMillimetreOnTypicalSampling) {
  // 55 profiles/s at 1 m/s (18 mm), 20000 beams per turn (0.31 mrad, ~0.9 mm at 2.7 m),
  // 1 mm range noise; discs on the left wall, tilted, at random.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double ss[3] = {0, 0, 0};
  const int trials = 200;
  for (int k = 0; k < trials; ++k) {
    const double wall_angle = deg_to_rad(-70.0 + 25.0 * u(rng));  // around the axis, left side
    const Vec3 c(0.3 * u(rng), -2.7 * std::sin(wall_angle), 0.9 - 2.7 * std::cos(wall_angle));
    const Vec3 n = -Vec3(0.0, c.y(), c.z() - 0.9).normalized();
    const DiscSample s = sample_disc(c, n, 0.15, 0.018, kTwoPi / 20000, 0.001, rng);
    const DiscFit fit = fit_disc(s.points, s.profile, 0.15);
    ASSERT_TRUE(fit.ok) << fit.problem;
    for (int a = 0; a < 3; ++a) ss[a] += std::pow(fit.centre[a] - c[a], 2);
    EXPECT_GT(fit.normal.dot(n), 0.999);
    EXPECT_LT(fit.residual_m, 0.003);
  }
  for (int a = 0; a < 3; ++a) {
    EXPECT_LT(std::sqrt(ss[a] / trials), 0.001) << "axis " << a;  // the required accuracy: 2 mm (1 sigma)
  }
}

TEST(DiscFit, CoarseBeamSpacingStillWithinTwoMillimetres) {
  std::mt19937_64 rng(5);
  double ss = 0.0;
  const int trials = 100;
  for (int k = 0; k < trials; ++k) {
    const Vec3 c(0.0, 2.6, 0.4);
    const Vec3 n = -Vec3(0.0, c.y(), c.z() - 0.9).normalized();
    const DiscSample s = sample_disc(c, n, 0.15, 0.025, kTwoPi / 5000, 0.002, rng);
    const DiscFit fit = fit_disc(s.points, s.profile, 0.15);
    ASSERT_TRUE(fit.ok) << fit.problem;
    ss += (fit.centre - c).squaredNorm();
  }
  EXPECT_LT(std::sqrt(ss / trials), 0.002);
}

TEST(DiscFit, WrongDiameterOrTooFewProfilesIsRefused) {
  std::mt19937_64 rng(2);
  const Vec3 c(0.0, 2.6, 0.4);
  const Vec3 n = -Vec3(0.0, c.y(), c.z() - 0.9).normalized();
  // A reflective sign 0.6 m across is not a 0.15 m target.
  const DiscSample big = sample_disc(c, n, 0.6, 0.018, kTwoPi / 20000, 0.001, rng);
  EXPECT_FALSE(fit_disc(big.points, big.profile, 0.15).ok);
  // One profile only.
  DiscSample one = sample_disc(c, n, 0.15, 0.5, kTwoPi / 20000, 0.001, rng);
  const DiscFit f = fit_disc(one.points, one.profile, 0.15);
  EXPECT_FALSE(f.ok);
  EXPECT_FALSE(f.problem.empty());
}

}  // namespace
}  // namespace tmls::scan
