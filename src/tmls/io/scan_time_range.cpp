// Time spans of a time-ordered scan (scan_time_range.hpp).
#include "tmls/io/scan_time_range.hpp"

#include <fmt/format.h>
#include <tbb/parallel_pipeline.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>

#include "tmls/io/byte_order.hpp"
#include "tmls/io/las_header.hpp"
#include "tmls/io/las_record.hpp"

namespace tmls {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// A span's records go through a pipeline in pieces of at most this many, up to
// kLivePieces of them at once: read (serial), decoded (in parallel), checked and given
// to the sink (serial, in file order). Small enough to stay in the cache from the
// decode to the sink.
constexpr std::size_t kPiecePoints = std::size_t{1} << 14;
constexpr std::size_t kLivePieces = 4;

// The first of records [lo, hi) whose GPS time is not `before` (a predicate true, then
// false over them, as over records in time order).
template <class Before>
std::size_t first_not_before(const ScanTimeRange::RecordFields& fields, const std::uint8_t* records, std::size_t lo,
                             std::size_t hi, Before before) {
  // std::partition_point's bisection over the indices (std::ranges over an iota_view
  // does not compile with clang 14 and libstdc++ 12, the sanitizer build's pair).
  std::size_t count = hi - lo;
  while (count > 0) {
    const std::size_t half = count / 2;
    if (before(fields.time_s(records, lo + half))) {
      lo += half + 1;
      count -= half + 1;
    } else {
      count = half;
    }
  }
  return lo;
}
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

ScanTimeRange::RecordFields ScanTimeRange::RecordFields::of(const LasHeader& header) {
  RecordFields f;
  f.length = header.point_record_length;
  // R15 tables 7 to 17: the first 20 bytes of formats 0-5 and the first 30 of 6-10
  // are the same in each group; the GPS time follows the 20 in formats 1, 3, 4 and 5.
  const bool modern = header.point_format >= 6;
  f.time_at = las_gps_time_offset(header.point_format);
  f.angle_16bit = modern;
  f.angle_unit_deg = modern ? las_record::kScanAngleUnitDeg : 1.0;
  return f;
}

LasPoint ScanTimeRange::RecordPiece::point(std::size_t i) const {
  return reader_.decode_record(bytes_.data() + i * fields_.length);
}

double ScanTimeRange::RecordPiece::angle_deg(std::size_t i) const {
  const std::uint8_t* r = bytes_.data() + i * fields_.length;
  const int units = fields_.angle_16bit ? RecordFields::angle_units<true>(r) : RecordFields::angle_units<false>(r);
  // As LasReader decodes it: a float of units x unit.
  return static_cast<float>(units * fields_.angle_unit_deg);
}

std::size_t ScanTimeRange::RecordPiece::lower_bound(double t) const {
  return first_not_before(fields_, bytes_.data(), 0, size(), [t](double time) { return time < t; });
}

std::size_t ScanTimeRange::RecordPiece::upper_bound(double t) const {
  return first_not_before(fields_, bytes_.data(), 0, size(), [t](double time) { return time <= t; });
}

// What the pieces become on the way: decoded (a Sink) or marked (a RecordFilter), and
// how the part in the span is given.
struct ScanTimeRange::Mode {
  const Sink* sink = nullptr;
  const RecordFilter* filter = nullptr;
  const RecordSink* records = nullptr;
};

bool ScanTimeRange::read_span(double t_begin, double t_end, std::size_t chunk_points, const Sink& sink) {
  Mode mode;
  mode.sink = &sink;
  return read_span(t_begin, t_end, chunk_points, mode);
}

bool ScanTimeRange::read_span(double t_begin, double t_end, std::size_t chunk_points, const RecordFilter& filter,
                              const RecordSink& sink) {
  Mode mode;
  mode.filter = &filter;
  mode.records = &sink;
  return read_span(t_begin, t_end, chunk_points, mode);
}

bool ScanTimeRange::read_span(double t_begin, double t_end, std::size_t chunk_points, const Mode& mode) {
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
    const RecordFields fields = RecordFields::of(r.header());
    // Reading stops at the first entry after t_end (nothing from there on is in the span).
    std::uint64_t stop = n;
    if (last_time_s_[file] > t_end) {
      std::uint64_t k = 0;
      if (!first_entry(file, t_end, true, &k)) return false;
      stop = k < r.entry_count() ? r.entry_point(k) : n;
    }
    // Chunks as before (their sizes are what points_read counts), each in pieces that
    // are read, then on both cores checked for time order against the span's bounds
    // and decoded (or marked), then handed over in turn (kPiecePoints). Once the sink
    // has ended the span, the rest of its chunk is still checked for time order up to
    // t_end, as when the chunk was read and checked whole. A read's exception (a
    // truncated file) is thrown where its piece comes in turn, so a span that ends
    // before it never sees it.
    pieces_.resize(kLivePieces + 1);
    r.seek(point);
    const std::uint64_t from = point;
    std::uint64_t at = point, issued = 0;          // the read's
    std::uint64_t chunk_end = point;               // the check's, with `point`
    bool ended = false;
    std::atomic<bool> read_failed = false;
    std::atomic<bool> finished = false;  // the span is decided: the rest is not looked at
    bool answer = true;
    // LAS: the read only hands out the pieces' places, and each is read where it is
    // prepared, on both cores (LasReader::read_raw_at); LAZ decompresses in turn here.
    const bool at_place = r.reads_at_place();
    auto read = [&](tbb::flow_control& control) -> Piece* {
      if (at >= stop || read_failed.load(std::memory_order_relaxed) || finished.load(std::memory_order_relaxed)) {
        control.stop();
        return nullptr;
      }
      Piece* piece = &pieces_[issued++ % pieces_.size()];
      piece->error = nullptr;
      const std::uint64_t piece_chunk_end = std::min(stop, from + ((at - from) / chunk_points + 1) * chunk_points);
      const auto count = static_cast<std::size_t>(std::min<std::uint64_t>(kPiecePoints, piece_chunk_end - at));
      piece->first = at;
      piece->count = count;
      if (at_place) {
        at += count;
        return piece;
      }
      try {
        if (r.read_raw(piece->bytes, count) == 0) {
          control.stop();
          return nullptr;
        }
        piece->stored = piece->bytes;
        at += piece->stored.size() / fields.length;
      } catch (...) {
        piece->error = std::current_exception();
        read_failed = true;
      }
      return piece;
    };
    auto prepare = [&](Piece* piece) {
      if (piece->error || finished.load(std::memory_order_relaxed)) return piece;
      if (at_place) {
        try {
          // The buffer only grows (a shorter piece at a chunk's end leaves it as it was).
          if (piece->bytes.size() < piece->count * fields.length) piece->bytes.resize(piece->count * fields.length);
          r.read_raw_at(piece->first, piece->count, piece->bytes.data());
          piece->stored = std::span<const std::uint8_t>(piece->bytes.data(), piece->count * fields.length);
        } catch (...) {
          piece->error = std::current_exception();
          read_failed = true;
          return piece;
        }
      }
      // Time order within the piece (its first record against the one before it is
      // checked in turn): the records in order from the first, then the span's bounds
      // among them by bisection. Past a record after t_end nothing is checked, as when
      // the records were checked one by one up to there.
      const std::uint8_t* records = piece->stored.data();
      const std::size_t size = piece->stored.size() / fields.length;
      std::size_t ordered = size;  // records [0, ordered) are in time order
      if (size > 0) {
        // Four at a time; where four are not all in order, one at a time to find the record.
        const std::size_t length = fields.length;
        const std::uint8_t* t_at = records + fields.time_at;
        double before = bytes::get<double>(t_at);
        std::size_t i = 1;
        for (; i + 4 <= size; i += 4) {
          const double t0 = bytes::get<double>(t_at + i * length), t1 = bytes::get<double>(t_at + (i + 1) * length);
          const double t2 = bytes::get<double>(t_at + (i + 2) * length), t3 = bytes::get<double>(t_at + (i + 3) * length);
          if (!((t0 >= before) & (t1 >= t0) & (t2 >= t1) & (t3 >= t2))) break;
          before = t3;
        }
        for (; i < size; ++i) {
          const double t = bytes::get<double>(t_at + i * length);
          if (!(t >= before)) {
            ordered = i;
            break;
          }
          before = t;
        }
      }
      // The span's bounds among the ordered records.
      const std::size_t end =
          first_not_before(fields, records, 0, ordered, [&](double t) { return !(t >= t_begin && t > t_end); });
      const std::size_t begin = first_not_before(fields, records, 0, end, [&](double t) { return !(t >= t_begin); });
      const bool past_end = end < ordered;
      const std::size_t disorder = !past_end && ordered < size ? ordered : 0;
      piece->begin = begin;
      piece->end = std::max(begin, end);
      piece->disorder = disorder;
      piece->past_end = past_end;
      if (disorder > 0) return piece;
      if (mode.sink) {
        r.decode(piece->stored, piece->points);
      } else {
        piece->marks.clear();
        (*mode.filter)(piece->stored, fields, piece->marks);
      }
      return piece;
    };
    auto check = [&](Piece* p) {
      if (finished.load(std::memory_order_relaxed)) return;
      if (p->error) std::rethrow_exception(p->error);
      const std::size_t size = p->stored.size() / fields.length;
      auto time_of = [&](std::size_t i) { return fields.time_s(p->stored.data(), i); };
      auto decided = [&](bool a) {
        answer = a;
        finished.store(true, std::memory_order_relaxed);
      };
      if (point == chunk_end) {
        chunk_end = point + std::min<std::uint64_t>(chunk_points, stop - point);
        points_read_ += chunk_end - point;
      }
      point += size;
      const std::uint64_t first_record = point - size + 1;  // 1-based, for the messages
      if (size > 0 && !(time_of(0) >= previous)) {
        return decided(fail(fmt::format("{}: record {} goes back in time ({:.6f} s after {:.6f} s)",
                                        r.path().string(), first_record, time_of(0), previous)));
      }
      if (p->disorder > 0) {
        return decided(fail(fmt::format("{}: record {} goes back in time ({:.6f} s after {:.6f} s)",
                                        r.path().string(), first_record + p->disorder, time_of(p->disorder),
                                        time_of(p->disorder - 1))));
      }
      if (size > 0) previous = time_of(p->past_end ? p->end : size - 1);
      const std::size_t begin = p->begin, end = p->end;
      if (!ended && end > begin) {
        bool more = true;
        if (mode.sink) {
          more = (*mode.sink)(std::span<const LasPoint>(p->points).subspan(begin, end - begin));
        } else {
          p->rebased.clear();
          for (const std::uint32_t m : p->marks) {
            if (m >= begin && m < end) p->rebased.push_back(static_cast<std::uint32_t>(m - begin));
          }
          const auto stored = std::span<const std::uint8_t>(p->stored).subspan(begin * fields.length,
                                                                             (end - begin) * fields.length);
          more = (*mode.records)(RecordPiece(r, fields, stored, p->rebased));
        }
        if (!more) ended = true;
      }
      if (p->past_end || (ended && point == chunk_end)) decided(true);
    };
    tbb::parallel_pipeline(kLivePieces, tbb::make_filter<void, Piece*>(tbb::filter_mode::serial_in_order, read) &
                                            tbb::make_filter<Piece*, Piece*>(tbb::filter_mode::parallel, prepare) &
                                            tbb::make_filter<Piece*, void>(tbb::filter_mode::serial_in_order, check));
    if (finished.load()) return answer;
    if (stop < n) return true;
  }
  return true;
}

}  // namespace tmls
