#pragma once
// trajectory.csv (SPEC 3): time_s, chainage_m, east_m, north_m, height_m, heading_deg,
// pitch_deg, roll_deg, and sigma_east_m, sigma_north_m, sigma_height_m when known.
#include <filesystem>

#include "tmls/core/trajectory.hpp"
#include "tmls/core/trajectory_stream.hpp"

namespace tmls {

// Written atomically; `decimation` >= 1 keeps every k-th epoch (and the last).
void write_trajectory_csv(const std::filesystem::path& path, const Trajectory& trajectory,
                          std::size_t decimation = 1);
// The same from a stream: every epoch it gives, read once.
void write_trajectory_csv(const std::filesystem::path& path, TrajectorySource& trajectory);

// Reads a file written by write_trajectory_csv (sigma columns optional).
Trajectory read_trajectory_csv(const std::filesystem::path& path);

}  // namespace tmls
