#pragma once
// Reading time spans of a scan without the rest (docs/pointcloud.md "Reading only
// near the targets"). SPEC 2 has the points in time order; then the first record of
// a span is found by binary search on GPS time over the records a read can start at
// (LasReader entries: every record of LAS, the first record of each LAZ chunk), and
// the span is read from there.
//
// Time order is checked, never assumed: at construction the first and last record of
// every file and up to `order_samples` entries spread over it, and the files one
// after the other; every probe of a binary search against the bracket it narrows;
// and every record a span read decodes against the one before. Any record back in
// time makes ordered() false for good, and the caller reads the scan in full instead
// (a tile-wise export is not in time order and is accepted that way).
#include <cstdint>
#include <exception>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "tmls/io/las.hpp"

namespace tmls {

class ScanTimeRange {
 public:
  // Entries sampled per file for the order check at construction: a few kB read.
  static constexpr std::size_t kOrderSamples = 1024;

  // Opens `files` (a scan listed in time order) and checks their order cheaply.
  explicit ScanTimeRange(const std::vector<std::filesystem::path>& files, std::size_t order_samples = kOrderSamples);
  ~ScanTimeRange();
  ScanTimeRange(const ScanTimeRange&) = delete;
  ScanTimeRange& operator=(const ScanTimeRange&) = delete;

  // False once any evidence of disorder was seen (or a file has no GPS time);
  // disorder() says where.
  bool ordered() const { return ordered_; }
  const std::string& disorder() const { return disorder_; }

  std::uint64_t point_count() const { return point_count_; }  // all files
  // Records decoded so far (the reading's true cost): read_span's, including those a
  // LAZ chunk holds before a span's first record and after its last, and, with more
  // than one LAZ file, each file's last chunk decoded for its last time at
  // construction. The single records read by the order checks and binary searches
  // (a few thousand) are not counted.
  std::uint64_t points_read() const { return points_read_; }
  const LasReader& reader(std::size_t k) const { return *readers_[k]; }
  std::size_t file_count() const { return readers_.size(); }

  // A sink takes the records of a span in file order, a piece of a chunk at a time,
  // and returns false to end the span there. It is called for one piece at a time, in
  // order, but not always on the calling thread: the next pieces are read and decoded
  // on both cores meanwhile.
  using Sink = std::function<bool(std::span<const LasPoint>)>;

  // The records with t_begin <= GPS time <= t_end (seconds, the files' own time), in
  // file order, to `sink` in chunks of up to `chunk_points`. Returns false when
  // ordered() is or becomes false (then what the sink got is incomplete).
  bool read_span(double t_begin, double t_end, std::size_t chunk_points, const Sink& sink);

 private:
  bool fail(std::string why);
  // The first entry of file f with GPS time >= t (`after`: > t), or the entry count.
  bool first_entry(std::size_t f, double t, bool after, std::uint64_t* entry);

  std::vector<std::unique_ptr<LasReader>> readers_;
  std::vector<double> first_time_s_, last_time_s_;  // per file
  std::uint64_t point_count_ = 0;
  std::uint64_t points_read_ = 0;
  bool ordered_ = true;
  std::string disorder_;
  // A piece of a span on its way: records as stored, then decoded (reused by every span).
  struct Piece {
    std::vector<std::uint8_t> bytes;
    std::vector<LasPoint> points;
    std::exception_ptr error;  // of the read
  };
  std::vector<Piece> pieces_;
};

}  // namespace tmls
