#pragma once
// The time span of each scan file, from a sample of its point records (any order), and the
// checks that need no pass over the points (SPEC 2: a scan needs GPS time;
// docs/formats.md#scan-files): every file has GPS time, no two
// files overlap in time, and each lies mostly inside the trajectory's time span.
#include <cstdint>
#include <filesystem>

#include "tmls/io/survey.hpp"

namespace tmls {

struct ScanTimeSpan {
  std::filesystem::path file;
  double first_s = 0.0;            // scanner time of the first point record
  double last_s = 0.0;             // and of the last
  std::uint64_t points = 0;
  bool adjusted_standard_gps_time = false;  // the header's global encoding bit 0
};

// Throws InputError for a LAS file without GPS time (formats 0 and 2) or whose first
// point is later than its last.
ScanTimeSpan read_scan_time_span(const std::filesystem::path& las_path);

// Throws InputError naming the file and why when scan files overlap in time, or when a
// file's span (scanner time + scanner_time_offset_s) lies mostly (more than half) or
// wholly outside the span covered by both the IMU and the odometer. Points of a file
// partly outside are dropped when the cloud is written (counted as
// "outside_trajectory").
void check_scan_files(const SurveyConfig& config, const SurveyData& data);

}  // namespace tmls
