// Time spans of a time-ordered scan (scan_time_range.hpp).
#include "tmls/io/scan_time_range.hpp"

#include <fmt/format.h>
#include <tbb/parallel_pipeline.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>

namespace tmls {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// A span's records go through a pipeline in pieces of at most this many, up to
// kLivePieces of them at once: read (serial), decoded (in parallel), checked and given
// to the sink (serial, in file order). Small enough to stay in the cache from the
// decode to the sink.
constexpr std::size_t kPiecePoints = std::size_t{1} << 14;
constexpr std::size_t kLivePieces = 4;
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
    // Chunks as before (their sizes are what points_read counts), each in pieces that
    // are read, decoded on both cores and checked in turn (kPiecePoints). Once the sink
    // has ended the span, the rest of its chunk is still checked for time order up to
    // t_end, as when the chunk was read and checked whole. A read's exception (a
    // truncated file) is thrown where its piece comes in turn, so a span that ends
    // before it never sees it.
    pieces_.resize(kLivePieces + 1);
    r.seek(point);
    const std::uint64_t from = point;
    std::uint64_t at = point, issued = 0;          // the read's
    std::uint64_t chunk_end = point;               // the check's, with `point`
    bool ended = false, read_failed = false;
    std::atomic<bool> finished = false;  // the span is decided: the rest is not looked at
    bool answer = true;
    auto read = [&](tbb::flow_control& control) -> Piece* {
      if (at >= stop || read_failed || finished.load(std::memory_order_relaxed)) {
        control.stop();
        return nullptr;
      }
      Piece* piece = &pieces_[issued++ % pieces_.size()];
      piece->error = nullptr;
      const std::uint64_t piece_chunk_end = std::min(stop, from + ((at - from) / chunk_points + 1) * chunk_points);
      try {
        if (r.read_raw(piece->bytes, static_cast<std::size_t>(std::min<std::uint64_t>(kPiecePoints,
                                                                                      piece_chunk_end - at))) == 0) {
          control.stop();
          return nullptr;
        }
        at += piece->bytes.size() / r.header().point_record_length;
      } catch (...) {
        piece->error = std::current_exception();
        read_failed = true;
      }
      return piece;
    };
    auto decode = [&](Piece* piece) {
      if (!piece->error && !finished.load(std::memory_order_relaxed)) r.decode(piece->bytes, piece->points);
      return piece;
    };
    auto check = [&](Piece* p) {
      if (finished.load(std::memory_order_relaxed)) return;
      if (p->error) std::rethrow_exception(p->error);
      const std::span<const LasPoint> piece(p->points);
      auto decided = [&](bool a) {
        answer = a;
        finished.store(true, std::memory_order_relaxed);
      };
      if (point == chunk_end) {
        chunk_end = point + std::min<std::uint64_t>(chunk_points, stop - point);
        points_read_ += chunk_end - point;
      }
      point += piece.size();
      std::size_t begin = 0, end = piece.size();
      bool past_end = false;
      for (std::size_t i = 0; i < piece.size(); ++i) {
        const double t = piece[i].gps_time;
        if (!(t >= previous)) {
          return decided(fail(fmt::format("{}: record {} goes back in time ({:.6f} s after {:.6f} s)",
                                          r.path().string(), point - piece.size() + i + 1, t, previous)));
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
      if (!ended && end > begin && !sink(piece.subspan(begin, end - begin))) ended = true;
      if (past_end || (ended && point == chunk_end)) decided(true);
    };
    tbb::parallel_pipeline(kLivePieces, tbb::make_filter<void, Piece*>(tbb::filter_mode::serial_in_order, read) &
                                            tbb::make_filter<Piece*, Piece*>(tbb::filter_mode::parallel, decode) &
                                            tbb::make_filter<Piece*, void>(tbb::filter_mode::serial_in_order, check));
    if (finished.load()) return answer;
    if (stop < n) return true;
  }
  return true;
}

}  // namespace tmls
