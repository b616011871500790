#pragma once
// The INS series of a survey (SPEC 2 `imu`), held compactly: at 2000 Hz a 10 km
// survey has 20 M epochs (docs/architecture.md "Memory").
#include <cstddef>
#include <vector>

#include "tmls/core/angles.hpp"
#include "tmls/core/rotation.hpp"
#include "tmls/io/decimal_column.hpp"

namespace tmls {

// INS attitude of the i frame in n (SPEC 2 `imu`), grid heading (grid_convergence
// already subtracted). Times and angles are held as the file gives them, the angles in
// degrees (DecimalColumn: about 10 bytes an epoch instead of 32), and turned into radians
// when read: attitude_nav_imu(j) is the same double the reader computed. Values that are
// no short decimals (radians, computed times) are given back as pushed.
class ImuSeries {
 public:
  DecimalColumn time_s;  // s; about 1 byte an epoch at a fixed rate with jitter, 0 without

  // An epoch in radians, grid heading.
  void push_back(double time, const Attitude& attitude_nav_imu);
  // An epoch as the file gives it: degrees, true heading; grid_convergence_rad is
  // subtracted when read (SPEC 1: grid heading = true heading - convergence). One
  // series holds epochs pushed one way only.
  void push_back_degrees(double time, double heading_deg, double pitch_deg, double roll_deg,
                         double grid_convergence_rad);
  void reserve(std::size_t n);

  std::size_t size() const { return time_s.size(); }
  Attitude attitude_nav_imu(std::size_t j) const {
    return Attitude{heading_rad(j), to_radians(pitch_[j]), to_radians(roll_[j])};
  }
  // Epochs [first, first + count) as time_s[j] and attitude_nav_imu(j) give them, the
  // columns decoded a block at a time (for reading in order).
  void read(std::size_t first, std::size_t count, double* time, Attitude* attitude) const;
  double heading_rad(std::size_t j) const { return grid_heading(heading_[j]); }
  // Bytes the series holds (times and angles, in use).
  std::size_t bytes_used() const;

 private:
  double to_radians(double angle) const { return degrees_ ? deg_to_rad(angle) : angle; }
  // A stored heading as grid heading in radians.
  double grid_heading(double stored) const {
    return degrees_ ? wrap_two_pi(deg_to_rad(stored) - grid_convergence_rad_) : stored;
  }

  DecimalColumn heading_, pitch_, roll_;
  bool degrees_ = false;
  double grid_convergence_rad_ = 0.0;
};

}  // namespace tmls
