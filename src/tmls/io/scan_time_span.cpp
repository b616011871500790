#include "tmls/io/scan_time_span.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

#include "tmls/core/error.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/scan_time_base.hpp"

namespace tmls {
namespace {

double read_gps_time(std::FILE* fp, const std::string& file, std::uint64_t offset) {
  double t = 0.0;
  if (std::fseek(fp, static_cast<long>(offset), SEEK_SET) != 0 || std::fread(&t, sizeof t, 1, fp) != 1) {
    throw InputError(file, 0, "", fmt::format("cannot read a point's GPS time at byte {}: {}", offset,
                                              errno ? std::strerror(errno) : "file too short"));
  }
  return t;  // little-endian on every platform TMLS builds for
}

}  // namespace

ScanTimeSpan read_scan_time_span(const std::filesystem::path& las_path) {
  const std::string file = las_path.string();
  LasReader reader(las_path);  // validates the header against the file size
  const LasHeaderInfo header = reader.header();
  const std::size_t gps = las_gps_time_offset(header.point_format);
  if (gps == 0) {
    throw InputError(file, 0, "",
                     fmt::format("point data record format {} holds no GPS time; a scan needs the time of each "
                                 "point (formats 1 and 3 to 10)",
                                 header.point_format));
  }
  ScanTimeSpan span;
  span.file = las_path;
  span.points = header.point_count;
  if (span.points == 0) return span;
  if (header.compressed) {
    // LAZ records cannot be read in place: decode them (one extra pass).
    std::vector<LasPoint> points;
    span.first_s = std::numeric_limits<double>::infinity();
    span.last_s = -span.first_s;
    while (reader.read(points) > 0) {
      for (const LasPoint& p : points) {
        span.first_s = std::min(span.first_s, p.gps_time);
        span.last_s = std::max(span.last_s, p.gps_time);
      }
    }
  } else {
    std::FILE* fp = std::fopen(file.c_str(), "rb");
    if (!fp) throw InputError(file, 0, "", fmt::format("cannot open: {}", std::strerror(errno)));
    try {
      // Points may come in any order (docs/formats.md#scan-files): the earliest and
      // latest of the first, the last and 63 records evenly spread between them.
      const std::uint64_t first = header.offset_to_point_data;
      constexpr std::uint64_t kSamples = 64;
      span.first_s = std::numeric_limits<double>::infinity();
      span.last_s = -span.first_s;
      for (std::uint64_t k = 0; k <= kSamples; ++k) {
        const std::uint64_t index = (span.points - 1) * k / kSamples;
        const double t = read_gps_time(fp, file, first + index * header.point_record_length + gps);
        if (!std::isfinite(t)) {
          span.first_s = span.last_s = t;
          break;
        }
        span.first_s = std::min(span.first_s, t);
        span.last_s = std::max(span.last_s, t);
      }
    } catch (...) {
      std::fclose(fp);
      throw;
    }
    std::fclose(fp);
  }
  if (!std::isfinite(span.first_s) || !std::isfinite(span.last_s)) {
    throw InputError(file, 0, "", "a point's GPS time is not a finite number");
  }
  span.adjusted_standard_gps_time = header.adjusted_standard_gps_time();
  return span;
}

void check_scan_files(const SurveyConfig& config, const SurveyData& data) {
  if (config.files.scan.empty()) return;
  std::vector<ScanTimeSpan> spans;
  for (const auto& path : config.files.scan) spans.push_back(read_scan_time_span(path));

  std::vector<const ScanTimeSpan*> by_time;
  for (const auto& s : spans) {
    if (s.points > 0) by_time.push_back(&s);
  }
  std::sort(by_time.begin(), by_time.end(), [](auto* a, auto* b) { return a->first_s < b->first_s; });
  for (std::size_t k = 1; k < by_time.size(); ++k) {
    const ScanTimeSpan& a = *by_time[k - 1];
    const ScanTimeSpan& b = *by_time[k];
    if (b.first_s <= a.last_s) {
      throw InputError(b.file.string(), 0, "",
                       fmt::format("its times [{:.3f}, {:.3f}] s overlap those of {} [{:.3f}, {:.3f}] s; points "
                                   "of one moment would be placed twice (the same scan under two names?)",
                                   b.first_s, b.last_s, a.file.string(), a.first_s, a.last_s));
    }
  }

  if (data.imu.time_s.empty() || data.odometer.time_s.empty()) return;
  const double begin = std::max(data.imu.time_s.front(), data.odometer.time_s.front());
  const double end = std::min(data.imu.time_s.back(), data.odometer.time_s.back());
  const double offset = config.calibration.scanner_time_offset_s;
  for (const ScanTimeSpan* s : by_time) {
    const double first = s->first_s + offset;
    const double last = s->last_s + offset;
    const double inside = std::max(0.0, std::min(last, end) - std::max(first, begin));
    const double length = last - first;
    const bool mostly_outside = length > 0.0 ? inside < 0.5 * length : (first < begin || first > end);
    if (mostly_outside) {
      throw InputError(s->file.string(), 0, "",
                       fmt::format("its points span [{:.3f}, {:.3f}] s of survey time (scanner time + "
                                   "scanner_time_offset_s {} s), {:.0f} % of it outside the trajectory's "
                                   "[{:.3f}, {:.3f}] s (IMU and odometer); {}",
                                   first, last, offset, length > 0.0 ? 100.0 * (1.0 - inside / length) : 100.0,
                                   begin, end,
                                   scan_time_mismatch_cause(s->first_s, s->last_s, begin, end, offset,
                                                            s->adjusted_standard_gps_time)));
    }
  }
}

}  // namespace tmls
