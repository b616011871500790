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
// and every record a span read reads against the one before. Any record back in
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

#include "tmls/io/byte_order.hpp"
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

  // A narrow read: the same records, as stored, with only those a filter marks decoded
  // by the sink. Where a record's fields lie (R15 tables 7 to 17), for a filter that
  // looks at a few of them without decoding the record.
  struct RecordFields {
    std::size_t length = 0;        // bytes a record
    std::size_t time_at = 0;       // GPS time, double
    // The intensity (uint16) lies at byte kIntensityAt in every format; the scan angle
    // at kAngleAtWide in formats 6-10 (int16, 0.006 degree units), at kAngleAtNarrow in
    // 0-5 (int8, whole degrees).
    bool angle_16bit = false;
    double angle_unit_deg = 1.0;
    static RecordFields of(const LasHeader& header);
    // The GPS time of record i of `records`.
    double time_s(const std::uint8_t* records, std::size_t i) const {
      return bytes::get<double>(records + i * length + time_at);
    }
    static constexpr std::size_t kIntensityAt = 12, kAngleAtWide = 18, kAngleAtNarrow = 16;
    static std::uint16_t intensity(const std::uint8_t* r) { return bytes::get<std::uint16_t>(r + kIntensityAt); }
    // The scan angle in angle_unit_deg; Wide: angle_16bit (formats 6-10).
    template <bool Wide>
    static int angle_units(const std::uint8_t* r) {
      if constexpr (Wide) return bytes::get<std::int16_t>(r + kAngleAtWide);
      return static_cast<std::int8_t>(r[kAngleAtNarrow]);
    }
  };
  // Run on each piece of a span as read (`records`: all of the piece, before the span's
  // bounds cut it), on both cores at once, so it must keep no state: appends to `marks`
  // (empty on the call) the indices of the records the sink must see, ascending.
  using RecordFilter = std::function<void(std::span<const std::uint8_t> records, const RecordFields& fields,
                                          std::vector<std::uint32_t>& marks)>;
  // A piece of a span: its records as stored, and the marked ones among them.
  class RecordPiece {
   public:
    RecordPiece(const LasReader& reader, const RecordFields& fields, std::span<const std::uint8_t> bytes,
                std::span<const std::uint32_t> marks)
        : reader_(reader), fields_(fields), bytes_(bytes), marks_(marks) {}
    std::size_t size() const { return bytes_.size() / fields_.length; }
    std::span<const std::uint32_t> marks() const { return marks_; }  // indices into this piece
    // Record i decoded as LasReader::read gives it.
    LasPoint point(std::size_t i) const;
    double time_s(std::size_t i) const { return fields_.time_s(bytes_.data(), i); }
    // Record i's scan angle alone, the same as point(i).scan_angle_deg.
    double angle_deg(std::size_t i) const;
    // Index of the first record with GPS time >= t (the piece is in time order).
    std::size_t lower_bound(double t) const;
    std::size_t upper_bound(double t) const;  // ... > t

   private:
    const LasReader& reader_;
    const RecordFields& fields_;
    std::span<const std::uint8_t> bytes_;
    std::span<const std::uint32_t> marks_;
  };
  using RecordSink = std::function<bool(const RecordPiece&)>;
  // read_span with the pieces given as records: `filter` marks in each, `sink` takes
  // them (the piece's part in the span, its marks rebased to it) and returns false to
  // end the span there, as for read_span.
  bool read_span(double t_begin, double t_end, std::size_t chunk_points, const RecordFilter& filter,
                 const RecordSink& sink);

 private:
  struct Mode;
  bool fail(std::string why);
  // The first entry of file f with GPS time >= t (`after`: > t), or the entry count.
  bool first_entry(std::size_t f, double t, bool after, std::uint64_t* entry);
  bool read_span(double t_begin, double t_end, std::size_t chunk_points, const Mode& mode);

  std::vector<std::unique_ptr<LasReader>> readers_;
  std::vector<double> first_time_s_, last_time_s_;  // per file
  std::uint64_t point_count_ = 0;
  std::uint64_t points_read_ = 0;
  bool ordered_ = true;
  std::string disorder_;
  // A piece of a span on its way: records as stored, then decoded (reused by every span).
  struct Piece {
    std::vector<std::uint8_t> bytes;
    std::span<const std::uint8_t> stored;  // its records, in `bytes`
    std::vector<LasPoint> points;        // read_span with a Sink
    std::vector<std::uint32_t> marks;    // with a RecordFilter
    std::vector<std::uint32_t> rebased;  // the marks in the span, from its first record
    std::exception_ptr error;  // of the read
    std::uint64_t first = 0;   // its first record in the file, and how many
    std::size_t count = 0;
    // The time order and the span's bounds, found on the records as stored: records
    // [begin, end) are in the span, and with past_end record `end` is after it;
    // disorder > 0: record `disorder` is earlier than the one before it (0: none).
    std::size_t begin = 0, end = 0, disorder = 0;
    bool past_end = false;
  };
  std::vector<Piece> pieces_;
};

}  // namespace tmls
