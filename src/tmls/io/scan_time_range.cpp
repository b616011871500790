// Time spans of a time-ordered scan (scan_time_range.hpp).
#include "tmls/io/scan_time_range.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace tmls {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

ScanTimeRange::ScanTimeRange(const std::vector<std::filesystem::path>& files, std::size_t order_samples) {
  for (const auto& path : files) {
    readers_.push_back(std::make_unique<LasReader>(path));
    LasReader& r = *readers_.back();
    const std::uint64_t n = r.header().point_count;
    point_count_ += n;
    first_time_s_.push_back(kInf);
    last_time_s_.push_back(-kInf);
    if (!ordered_ || n == 0) continue;
    const std::uint64_t entries = r.entry_count();
    const double first = r.entry_gps_time(0);
    if (std::isnan(first)) {
      fail(fmt::format("{}: point format {} has no GPS time", path.string(), r.header().point_format));
      continue;
    }
    double last = r.entry_gps_time(entries - 1);
    if (r.entry_point(entries - 1) != n - 1 && files.size() > 1) {
      // LAZ: the file's last record closes its span against the next file's first.
      r.seek(n - 1);
      std::vector<LasPoint> one;
      r.read(one, 1);
      points_read_ += n - r.entry_point(entries - 1);
      last = std::max(last, one.front().gps_time);
      if (!(one.front().gps_time >= r.entry_gps_time(entries - 1))) {
        fail(fmt::format("{}: its last record goes back in time", path.string()));
        continue;
      }
    }
    // Entries spread evenly over the file, first and last included.
    const std::uint64_t samples = std::clamp<std::uint64_t>(order_samples, 2, entries);
    double previous = -kInf;
    for (std::uint64_t i = 0; i < samples && ordered_; ++i) {
      const std::uint64_t k = samples == 1 ? 0 : i * (entries - 1) / (samples - 1);
      const double t = r.entry_gps_time(k);
      if (!(t >= previous)) fail(fmt::format("{}: record {} goes back in time", path.string(), r.entry_point(k) + 1));
      previous = t;
    }
    first_time_s_.back() = first;
    last_time_s_.back() = last;
  }
  // The files one after the other (empty files aside).
  double previous_last = -kInf;
  for (std::size_t f = 0; f < readers_.size() && ordered_; ++f) {
    if (readers_[f]->header().point_count == 0) continue;
    if (!(first_time_s_[f] >= previous_last)) {
      fail(fmt::format("{} starts before the file listed before it ends", files[f].string()));
    }
    previous_last = last_time_s_[f];
  }
}

ScanTimeRange::~ScanTimeRange() = default;

bool ScanTimeRange::fail(std::string why) {
  if (ordered_) disorder_ = std::move(why);
  ordered_ = false;
  return false;
}

bool ScanTimeRange::first_entry(std::size_t f, double t, bool after, std::uint64_t* entry) {
  // Binary search for the first entry at (or after) t; each probe must lie within the
  // times of the bracket it narrows, as it does in a file in time order.
  LasReader& r = *readers_[f];
  std::uint64_t lo = 0, hi = r.entry_count();
  double t_lo = first_time_s_[f], t_hi = last_time_s_[f];
  while (lo < hi) {
    const std::uint64_t mid = lo + (hi - lo) / 2;
    const double tm = r.entry_gps_time(mid);
    if (!(tm >= t_lo && tm <= t_hi)) {
      return fail(fmt::format("{}: record {} at {:.6f} s lies outside [{:.6f}, {:.6f}] s of the records around it",
                              r.path().string(), r.entry_point(mid) + 1, tm, t_lo, t_hi));
    }
    if (after ? tm > t : tm >= t) {
      hi = mid;
      t_hi = tm;
    } else {
      lo = mid + 1;
      t_lo = tm;
    }
  }
  *entry = lo;
  return true;
}

bool ScanTimeRange::read_span(double t_begin, double t_end, std::size_t chunk_points, const Sink& sink) {
  if (!ordered_) return false;
  // The last non-empty file that starts before t_begin: the files before it end by its
  // start, so they hold nothing of the span.
  std::size_t file = 0;
  for (std::size_t k = 0; k < readers_.size(); ++k) {
    if (readers_[k]->header().point_count > 0 && first_time_s_[k] < t_begin) file = k;
  }
  std::uint64_t point = 0;
  if (readers_[file]->header().point_count > 0 && first_time_s_[file] < t_begin) {
    // The entry before the first at t_begin: its LAZ chunk may hold the span's start.
    std::uint64_t k = 0;
    if (!first_entry(file, t_begin, false, &k)) return false;
    point = readers_[file]->entry_point(k > 0 ? k - 1 : 0);
  }
  double previous = -kInf;
  for (; file < readers_.size(); ++file, point = 0) {
    LasReader& r = *readers_[file];
    const std::uint64_t n = r.header().point_count;
    if (n == 0) continue;
    if (first_time_s_[file] > t_end) return true;
    // Reading stops at the first entry after t_end (nothing from there on is in the span).
    std::uint64_t stop = n;
    if (last_time_s_[file] > t_end) {
      std::uint64_t k = 0;
      if (!first_entry(file, t_end, true, &k)) return false;
      stop = k < r.entry_count() ? r.entry_point(k) : n;
    }
    r.seek(point);
    while (point < stop && r.read(chunk_, std::min<std::uint64_t>(chunk_points, stop - point)) > 0) {
      point += chunk_.size();
      points_read_ += chunk_.size();
      std::size_t begin = 0, end = chunk_.size();
      bool past_end = false;
      for (std::size_t i = 0; i < chunk_.size(); ++i) {
        const double t = chunk_[i].gps_time;
        if (!(t >= previous)) {
          return fail(fmt::format("{}: record {} goes back in time ({:.6f} s after {:.6f} s)", r.path().string(),
                                  point - chunk_.size() + i + 1, t, previous));
        }
        previous = t;
        if (t < t_begin) {
          begin = i + 1;
        } else if (t > t_end) {
          end = i;
          past_end = true;
          break;
        }
      }
      if (end > begin && !sink(std::span<const LasPoint>(chunk_.data() + begin, end - begin))) return true;
      if (past_end) return true;
    }
    if (stop < n) return true;
  }
  return true;
}

}  // namespace tmls
