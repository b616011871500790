#include "tmls/io/imu_series.hpp"

#include <algorithm>
#include <stdexcept>

namespace tmls {

void ImuSeries::push_back(double time, const Attitude& attitude_nav_imu) {
  if (degrees_) throw std::logic_error("ImuSeries: an epoch in radians after epochs in degrees");
  time_s.push_back(time);
  heading_.push_back(attitude_nav_imu.heading);
  pitch_.push_back(attitude_nav_imu.pitch);
  roll_.push_back(attitude_nav_imu.roll);
}

void ImuSeries::push_back_degrees(double time, double heading_deg, double pitch_deg, double roll_deg,
                                  double grid_convergence_rad) {
  if (!degrees_ && !heading_.empty()) throw std::logic_error("ImuSeries: an epoch in degrees after epochs in radians");
  if (degrees_ && grid_convergence_rad != grid_convergence_rad_)
    throw std::logic_error("ImuSeries: epochs with different grid convergences");
  degrees_ = true;
  grid_convergence_rad_ = grid_convergence_rad;
  time_s.push_back(time);
  heading_.push_back(heading_deg);
  pitch_.push_back(pitch_deg);
  roll_.push_back(roll_deg);
}

void ImuSeries::reserve(std::size_t n) {
  time_s.reserve(n);
  heading_.reserve(n);
  pitch_.reserve(n);
  roll_.reserve(n);
}

void ImuSeries::read(std::size_t first, std::size_t count, double* time, Attitude* attitude) const {
  constexpr std::size_t kPiece = DecimalColumn::kBlock;
  double heading[kPiece], pitch[kPiece], roll[kPiece];
  time_s.decode(first, count, time);
  for (std::size_t k = 0; k < count; k += kPiece) {
    const std::size_t n = std::min(kPiece, count - k);
    heading_.decode(first + k, n, heading);
    pitch_.decode(first + k, n, pitch);
    roll_.decode(first + k, n, roll);
    for (std::size_t i = 0; i < n; ++i) {
      attitude[k + i] = Attitude{grid_heading(heading[i]), to_radians(pitch[i]), to_radians(roll[i])};
    }
  }
}

std::size_t ImuSeries::bytes_used() const {
  return time_s.bytes_used() + heading_.bytes_used() + pitch_.bytes_used() + roll_.bytes_used();
}

}  // namespace tmls
