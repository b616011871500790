#pragma once
// trajectory.sbet: the trajectory as an Applanix SBET (smoothed best estimate of
// trajectory) file, the layout that PDAL's readers.sbet and mapping software read
// (docs/formats.md#trajectory-sbet). Little-endian, no header, one 136-byte record
// of 17 doubles per trajectory epoch:
//
//   0 time        survey time, s (the INS's time base, as trajectory.csv)
//   1 latitude    rad, on the CRS's geodetic datum
//   2 longitude   rad
//   3 altitude    m: the survey's height_m unchanged (the control points' height system)
//   4-6 velocity  x East, y North, z Up (true, local level; wander angle 0), m/s
//   7 roll        rad, right side down positive (SPEC 1)
//   8 pitch       rad, nose up positive
//   9 heading     rad, true heading = grid heading + convergence, clockwise from North
//  10 wander      rad, 0
//  11-13 body acceleration  x forward, y right, z down, m/s^2, gravity excluded
//  14-16 body angular rate  x forward, y right, z down, rad/s
//
// Velocities, accelerations and rates are central differences of the trajectory.
#include <filesystem>

#include "tmls/core/trajectory.hpp"
#include "tmls/core/trajectory_stream.hpp"
#include "tmls/io/crs.hpp"

namespace tmls {

constexpr std::size_t kSbetFields = 17;
constexpr std::size_t kSbetRecordBytes = kSbetFields * sizeof(double);

// Field indices of an SBET record.
namespace sbet {
constexpr std::size_t kTime = 0, kLatitude = 1, kLongitude = 2, kAltitude = 3, kVelocityX = 4, kVelocityY = 5,
                      kVelocityZ = 6, kRoll = 7, kPitch = 8, kHeading = 9, kWander = 10, kAccelX = 11,
                      kAccelY = 12, kAccelZ = 13, kRateX = 14, kRateY = 15, kRateZ = 16;
}  // namespace sbet

// Written atomically. The convergence and scale are PROJ's, recomputed every 10 m.
void write_trajectory_sbet(const std::filesystem::path& path, const Trajectory& trajectory, const Crs& crs);
// The same from a stream, read once (three epochs held for the differences).
void write_trajectory_sbet(const std::filesystem::path& path, TrajectorySource& trajectory, const Crs& crs);

}  // namespace tmls
