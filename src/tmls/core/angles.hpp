#pragma once
// Angle units and wrapping. SI (radians) inside, degrees only at the edges (STYLE 2).
#include <cmath>
#include <numbers>

namespace tmls {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

constexpr double deg_to_rad(double deg) { return deg * (kPi / 180.0); }
constexpr double rad_to_deg(double rad) { return rad * (180.0 / kPi); }

// [0, 2 pi): headings (SPEC 1).
inline double wrap_two_pi(double a) {
  if (a >= 0.0 && a < kTwoPi) return a;  // what fmod gives for it (exact), without its cost
  double w = std::fmod(a, kTwoPi);
  if (w < 0.0) w += kTwoPi;
  if (w >= kTwoPi) w -= kTwoPi;  // fmod of -tiny + 2 pi rounds to 2 pi
  return w;
}

// (-pi, pi]: angle differences.
inline double wrap_pi(double a) {
  double w = std::fmod(a + kPi, kTwoPi);
  if (w <= 0.0) w += kTwoPi;
  return w - kPi;
}

}  // namespace tmls
