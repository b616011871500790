#pragma once
// ASPRS LAS 1.4 (R15) I/O, streaming (docs/formats.md). The writer makes point data
// record format 6, as LAS or LAZ; the reader takes LAS 1.0-1.4, point formats 0-10
// (the header block itself: las_header.hpp), and LAZ (src/tmls/io/laz). Neither ever
// holds a whole file in memory.
#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "tmls/core/rotation.hpp"
#include "tmls/io/las_header.hpp"

namespace tmls {

// One point, coordinates already scaled (metres). Fields a format lacks read as 0.
struct LasPoint {
  double x = 0.0, y = 0.0, z = 0.0;
  double gps_time = 0.0;           // seconds
  std::uint16_t intensity = 0;
  float scan_angle_deg = 0.0f;     // formats 6-10: 0.006 deg units; 0-5: whole degrees
  std::uint8_t return_number = 1;
  std::uint8_t number_of_returns = 1;
  std::uint8_t classification = 0;
  std::uint8_t user_data = 0;
  std::uint16_t point_source_id = 0;
  double chainage_m = std::numeric_limits<double>::quiet_NaN();  // extra-bytes field "chainage"
};

// The header block plus what the reader found in the records.
struct LasHeaderInfo : LasHeader {
  std::string wkt;                 // OGC WKT from the LASF_Projection 2112 (E)VLR, "" if none
  bool has_chainage = false;       // an extra-bytes double named "chainage"
};

// The least and greatest GPS time of a run of points, a NaN time passed over: +inf and
// -inf when there are none, or every time is NaN; 0 and 0 for the point formats
// without GPS time (0 and 2), whose points read a time of 0.
struct LasTimeBounds {
  double min_s = std::numeric_limits<double>::infinity();
  double max_s = -std::numeric_limits<double>::infinity();
};

struct LasWriterOptions {
  Vec3 scale = Vec3::Constant(0.0001);   // 0.1 mm
  // Offsets; when not set, taken from the first point written, rounded to whole
  // kilometres, which keeps 0.1 mm within +-214 km of it.
  bool offset_given = false;
  Vec3 offset = Vec3::Zero();
  std::uint16_t file_source_id = 0;
  std::string system_identifier = "TMLS";
  std::string generating_software = "TMLS";
  std::string wkt;                 // written as a LASF_Projection 2112 VLR when not empty
  bool adjusted_standard_gps_time = false;  // global encoding bit 0
  bool chainage_extra_bytes = false;        // add the "chainage" double (extra-bytes VLR)
  // LASzip-compressed point data (LAZ, docs/formats.md#laz): the same records, coded
  // with the layered chunked compressor, and the "laszip encoded" VLR.
  bool laz = false;

  // Scale positive and finite, offset finite, WKT under 65535 bytes (one VLR).
  // The WKT text is written as given (docs/formats.md): "EPSG:NNNN" is not turned
  // into WKT here. The LasWriter constructor throws std::invalid_argument when false.
  bool is_valid(std::string* error = nullptr) const;
};

class LasWriter {
 public:
  // Writes to a temporary name beside `path`; close() renames it into place.
  LasWriter(const std::filesystem::path& path, LasWriterOptions options = {});
  ~LasWriter();  // without close(): the temporary file is removed
  LasWriter(const LasWriter&) = delete;
  LasWriter& operator=(const LasWriter&) = delete;

  void write(std::span<const LasPoint> points);
  void write(const LasPoint& point) { write(std::span<const LasPoint>(&point, 1)); }
  std::uint64_t count() const;
  // Completes the header (counts, bounds) and renames into place.
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class LasReader {
 public:
  // Reads and checks the header (signature, version, format, sizes against the file
  // size); throws InputError naming the file and what is wrong.
  explicit LasReader(const std::filesystem::path& path);
  ~LasReader();
  LasReader(const LasReader&) = delete;
  LasReader& operator=(const LasReader&) = delete;

  const LasHeaderInfo& header() const;
  const std::filesystem::path& path() const;
  // Replaces `out` with up to `max_points` next points; returns how many (0 at the end).
  std::size_t read(std::vector<LasPoint>& out, std::size_t max_points = 1 << 20);
  // The same, with the least and greatest GPS time of the points read, found as their
  // times are decoded (no second pass over them).
  std::size_t read(std::vector<LasPoint>& out, std::size_t max_points, LasTimeBounds& times);
  // read() in two steps, so that the decode can run elsewhere (on other threads):
  // read_raw replaces `bytes` with up to `max_points` next records as stored (LAZ
  // decompressed), returns how many; decode turns such records into points, the
  // same as read() gives, and touches nothing of the read.
  std::size_t read_raw(std::vector<std::uint8_t>& bytes, std::size_t max_points);
  void decode(std::span<const std::uint8_t> bytes, std::vector<LasPoint>& out) const;
  // One record as stored (record length bytes) to its point, as decode gives it.
  LasPoint decode_record(const std::uint8_t* record) const;
  // LAS (not LAZ): records [first, first + count) as stored, to `to` (count x record
  // length bytes), read at their place without moving the sequential read; safe on
  // several threads at once. InputError as read().
  bool reads_at_place() const;
  void read_raw_at(std::uint64_t first, std::size_t count, std::uint8_t* to) const;
  // Index of the next record read() returns (the count read since the last rewind or
  // seek, from where that put it).
  std::uint64_t points_read() const;
  void rewind();

  // Random access, for reading a time span of a time-ordered scan
  // (io/scan_time_range.hpp). An entry is a record a read can start at without
  // decoding what lies before it: every record of LAS, the first record of each LAZ
  // chunk that holds points (a file of variable chunks may hold empty ones).
  std::uint64_t entry_count() const;
  std::uint64_t entry_point(std::uint64_t entry) const;  // record index of the entry
  // GPS time of the entry's record, read on its own: the read position is kept. NaN
  // for a point format without GPS time (0 and 2).
  double entry_gps_time(std::uint64_t entry);
  // The next read() starts at record `point_index` (<= point_count); InputError beyond.
  void seek(std::uint64_t point_index);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tmls
