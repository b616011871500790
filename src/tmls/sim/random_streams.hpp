#pragma once
// Random streams and the first-order Gauss-Markov process of the simulator. Every
// file's noise comes from its own stream (splitmix64 of the seed, the stream and an
// index), so files are reproducible and do not depend on the order they are written in.
#include <cmath>
#include <cstdint>
#include <random>

namespace tmls::sim {

// Distinct random streams of one seed. New streams go at the end: the values of the
// others do not change.
enum class Stream : unsigned {
  Imu = 1,
  Odometer,
  Inclinometer,
  Reference,
  TotalStation,
  Picks,
  Scan,
  ImuWander,      // INS attitude wander
  OdometerScale,  // odometer scale wander
  Crab,           // crab wander of the trolley body
};
std::uint64_t stream_seed(std::uint64_t seed, Stream stream, std::uint64_t index = 0);

// First-order Gauss-Markov process x_k+1 = phi x_k + sigma sqrt(1 - phi^2) w_k with
// phi = exp(-step / correlation), stationary: x_0 ~ N(0, sigma).
class GaussMarkov {
 public:
  GaussMarkov(double sigma, double correlation, std::mt19937_64& rng) : sigma_(sigma), rng_(rng) {
    value_ = sigma_ * n_(rng_);
    correlation_ = correlation;
  }
  // Advances by `step` (same unit as the correlation) and returns the new value.
  double next(double step) {
    const double phi = correlation_ > 0.0 ? std::exp(-step / correlation_) : 0.0;
    value_ = phi * value_ + sigma_ * std::sqrt(std::max(0.0, 1.0 - phi * phi)) * n_(rng_);
    return value_;
  }
  double value() const { return value_; }

 private:
  double sigma_ = 0.0, correlation_ = 1.0;
  std::mt19937_64& rng_;
  std::normal_distribution<double> n_{0.0, 1.0};
  double value_ = 0.0;
};

}  // namespace tmls::sim
