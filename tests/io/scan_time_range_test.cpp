// LasReader::seek / entries and ScanTimeRange (io/scan_time_range.hpp): a span read
// from LAS and LAZ gives exactly the records a full read has in that span; a scan out
// of time order is seen as such.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <thread>

#include "io_test_util.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/laz/chunk_table.hpp"
#include "tmls/io/scan_time_range.hpp"

namespace tmls {
namespace {

namespace fs = std::filesystem;

// Time rising with runs of equal times (several returns of one pulse), three and a
// bit LAZ chunks of 50000.
std::vector<LasPoint> timed_points(std::size_t n, double t0) {
  std::vector<LasPoint> points(n);
  for (std::size_t i = 0; i < n; ++i) {
    LasPoint& p = points[i];
    p.gps_time = t0 + 1e-4 * static_cast<double>(i / 3);
    p.x = 0.001 * static_cast<double>(i % 977);
    p.y = -0.002 * static_cast<double>(i % 613);
    p.z = 0.003 * static_cast<double>(i % 101);
    p.intensity = static_cast<std::uint16_t>(i % 65521);
    p.scan_angle_deg = static_cast<float>(std::remainder(0.36 * static_cast<double>(i), 360.0));
  }
  return points;
}

fs::path write_scan(const fs::path& path, const std::vector<LasPoint>& points, bool laz) {
  LasWriterOptions o;
  o.offset_given = true;
  o.laz = laz;
  LasWriter writer(path, o);
  writer.write(points);
  writer.close();
  return path;
}

using test::read_all;

void expect_same(const std::vector<LasPoint>& a, const std::vector<LasPoint>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].gps_time, b[i].gps_time) << i;
    ASSERT_EQ(a[i].x, b[i].x) << i;
    ASSERT_EQ(a[i].y, b[i].y) << i;
    ASSERT_EQ(a[i].z, b[i].z) << i;
    ASSERT_EQ(a[i].intensity, b[i].intensity) << i;
    ASSERT_EQ(a[i].scan_angle_deg, b[i].scan_angle_deg) << i;
  }
}

std::vector<LasPoint> in_span(const std::vector<LasPoint>& all, double t0, double t1) {
  std::vector<LasPoint> out;
  std::copy_if(all.begin(), all.end(), std::back_inserter(out),
               [&](const LasPoint& p) { return p.gps_time >= t0 && p.gps_time <= t1; });
  return out;
}

std::vector<LasPoint> read_span(ScanTimeRange& range, double t0, double t1, std::size_t chunk = 4096) {
  std::vector<LasPoint> got;
  EXPECT_TRUE(range.read_span(t0, t1, chunk, [&](std::span<const LasPoint> pts) {
    got.insert(got.end(), pts.begin(), pts.end());
    return true;
  }));
  return got;
}

// The tests' scan: 160,003 points from 100 s written to `file` (LAS, or LAZ), and what
// a full read of it gives.
struct TimedScan {
  std::vector<LasPoint> points;
  fs::path path;
  std::vector<LasPoint> all;
};
TimedScan timed_scan(const fs::path& file, bool laz) {
  TimedScan s;
  s.points = timed_points(160'003, 100.0);
  s.path = write_scan(file, s.points, laz);
  s.all = read_all(s.path);
  return s;
}

class ScanTimeRangeTest : public ::testing::TestWithParam<bool> {};

TEST_P(ScanTimeRangeTest, SeekReadsWhatAFullReadHasFromThere) {
  test::ScratchDir dir;
  const bool laz = GetParam();
  const TimedScan scan = timed_scan(dir / (laz ? "scan.laz" : "scan.las"), laz);
  const auto& points = scan.points;
  const fs::path& path = scan.path;
  const auto& all = scan.all;
  LasReader reader(path);
  EXPECT_EQ(reader.entry_count(), laz ? 4u : points.size());
  const std::uint64_t stride = std::max<std::uint64_t>(1, reader.entry_count() / 1000);
  for (std::uint64_t k = 0; k < reader.entry_count(); k += stride) {
    EXPECT_EQ(reader.entry_gps_time(k), all[reader.entry_point(k)].gps_time) << k;
  }
  EXPECT_EQ(reader.entry_gps_time(reader.entry_count() - 1), all[reader.entry_point(reader.entry_count() - 1)].gps_time);
  // Chunk starts, mid-chunk, the last record, the end; and back again.
  for (std::uint64_t at : {std::uint64_t{0}, std::uint64_t{49'999}, std::uint64_t{50'000}, std::uint64_t{123'457},
                           std::uint64_t{160'002}, std::uint64_t{160'003}, std::uint64_t{17}}) {
    reader.seek(at);
    EXPECT_EQ(reader.points_read(), at);
    std::vector<LasPoint> got, chunk;
    while (got.size() < 60'000 && reader.read(chunk, 9'000) > 0) got.insert(got.end(), chunk.begin(), chunk.end());
    const std::size_t n = std::min<std::size_t>(60'000, all.size() - at);
    got.resize(std::min(got.size(), n));
    expect_same(got, std::vector<LasPoint>(all.begin() + static_cast<std::ptrdiff_t>(at),
                                           all.begin() + static_cast<std::ptrdiff_t>(at + n)));
  }
  // An entry's time read between reads leaves the sequential read where it was.
  reader.seek(1000);
  std::vector<LasPoint> one;
  reader.read(one, 1);
  reader.entry_gps_time(reader.entry_count() - 1);
  reader.read(one, 1);
  EXPECT_EQ(one.front().gps_time, all[1001].gps_time);
  EXPECT_THROW(reader.seek(points.size() + 1), InputError);
}

TEST_P(ScanTimeRangeTest, SpanHoldsExactlyTheRecordsOfAFullReadInIt) {
  test::ScratchDir dir;
  const bool laz = GetParam();
  const TimedScan scan = timed_scan(dir / (laz ? "scan.laz" : "scan.las"), laz);
  const auto& points = scan.points;
  const fs::path& path = scan.path;
  const auto& all = scan.all;
  ScanTimeRange range({path});
  ASSERT_TRUE(range.ordered()) << range.disorder();
  EXPECT_EQ(range.point_count(), points.size());
  const double inf = std::numeric_limits<double>::infinity();
  // Boundaries on a record's time (a run of equal times), between times, across
  // chunks, before the first and after the last record.
  const std::vector<std::pair<double, double>> spans = {
      {all[60'000].gps_time, all[90'001].gps_time}, {101.00005, 102.5}, {-inf, 100.2}, {104.9, inf},
      {99.0, 99.5},                                 {200.0, 300.0},     {-inf, inf},   {all[3].gps_time, all[3].gps_time}};
  for (const auto& [t0, t1] : spans) {
    const std::uint64_t before = range.points_read();
    const auto got = read_span(range, t0, t1);
    expect_same(got, in_span(all, t0, t1));
    // The cost: the span, plus what its LAZ chunk holds before it and a chunk's worth
    // of reading past its end at most.
    EXPECT_LE(range.points_read() - before, got.size() + (laz ? 50'000 : 1) + 4096) << t0;
  }
  EXPECT_TRUE(range.ordered());
}

TEST_P(ScanTimeRangeTest, FilesOneAfterTheOtherReadAsOne) {
  test::ScratchDir dir;
  const bool laz = GetParam();
  const auto a = timed_points(70'000, 100.0), b = timed_points(65'000, 103.0);
  const fs::path pa = write_scan(dir / (laz ? "a.laz" : "a.las"), a, laz);
  const fs::path pb = write_scan(dir / (laz ? "b.laz" : "b.las"), b, laz);
  auto all = read_all(pa);
  const auto second = read_all(pb);
  all.insert(all.end(), second.begin(), second.end());
  ScanTimeRange range({pa, pb});
  ASSERT_TRUE(range.ordered()) << range.disorder();
  for (const auto& [t0, t1] : std::vector<std::pair<double, double>>{{101.5, 104.0}, {103.0, 103.5}, {102.0, 102.9}}) {
    expect_same(read_span(range, t0, t1), in_span(all, t0, t1));
  }
  // Listed the other way round: the second file starts before the first ends.
  ScanTimeRange swapped({pb, pa});
  EXPECT_FALSE(swapped.ordered());
  EXPECT_FALSE(swapped.read_span(101.0, 102.0, 4096, [](std::span<const LasPoint>) { return true; }));
}

TEST_P(ScanTimeRangeTest, DisorderIsSeen) {
  test::ScratchDir dir;
  const bool laz = GetParam();
  // Tile-wise: the second half of the survey's time written first.
  auto points = timed_points(160'000, 100.0);
  std::rotate(points.begin(), points.begin() + 80'000, points.end());
  const fs::path tiled = write_scan(dir / (laz ? "tiled.laz" : "tiled.las"), points, laz);
  EXPECT_FALSE(ScanTimeRange({tiled}).ordered());

  // One stretch out of order inside a file: the samples may step over it, a span read
  // across it may not.
  points = timed_points(160'000, 100.0);
  std::reverse(points.begin() + 100'010, points.begin() + 100'050);
  const fs::path local = write_scan(dir / (laz ? "local.laz" : "local.las"), points, laz);
  ScanTimeRange range({local}, 16);
  const double t = points[100'000].gps_time;
  EXPECT_FALSE(range.read_span(t, t + 0.01, 4096, [](std::span<const LasPoint>) { return true; }));
  EXPECT_FALSE(range.ordered());
  EXPECT_FALSE(range.disorder().empty());
}

// A chunk larger than the pieces the reading hands over (io/scan_time_range.cpp): the
// points read count it whole when the sink ends the span in its first piece, the sink
// is called no more, and a record back in time later in that chunk is still seen, as
// when the chunk was read whole; one in the next chunk is not.
TEST_P(ScanTimeRangeTest, SinkEndingASpanCountsItsChunkWholeAndChecksItToTheEnd) {
  test::ScratchDir dir;
  const bool laz = GetParam();
  constexpr std::size_t kChunk = 100'000;
  for (const std::size_t swapped_at : {std::size_t{90'000}, std::size_t{110'000}}) {
    auto points = timed_points(160'000, 100.0);
    std::swap(points[swapped_at], points[swapped_at + 6]);
    const fs::path path = write_scan(dir / (laz ? "swap.laz" : "swap.las"), points, laz);
    ScanTimeRange range({path}, 2);
    ASSERT_TRUE(range.ordered());
    int calls = 0;
    std::size_t given = 0;
    const bool ok = range.read_span(-std::numeric_limits<double>::infinity(), 1e9, kChunk,
                                    [&](std::span<const LasPoint> pts) {
                                      ++calls;
                                      given += pts.size();
                                      return false;
                                    });
    EXPECT_EQ(calls, 1);
    EXPECT_LT(given, kChunk);
    EXPECT_EQ(range.points_read(), kChunk);
    EXPECT_EQ(ok, swapped_at >= kChunk) << swapped_at;
    EXPECT_EQ(range.ordered(), swapped_at >= kChunk) << swapped_at;
  }
}

// LasReader::read_raw then decode gives what read gives.
TEST_P(ScanTimeRangeTest, RawReadThenDecodeIsARead) {
  test::ScratchDir dir;
  const bool laz = GetParam();
  const fs::path path = write_scan(dir / (laz ? "scan.laz" : "scan.las"), timed_points(70'001, 100.0), laz);
  const auto all = read_all(path);
  LasReader reader(path);
  reader.seek(12'345);
  std::vector<std::uint8_t> bytes;
  std::vector<LasPoint> got, piece;
  while (reader.read_raw(bytes, 20'000) > 0) {
    reader.decode(bytes, piece);
    got.insert(got.end(), piece.begin(), piece.end());
  }
  EXPECT_EQ(reader.points_read(), all.size());
  expect_same(got, std::vector<LasPoint>(all.begin() + 12'345, all.end()));
}

// A LAZ of variable chunks (chunk size 0xFFFFFFFF, the table with point counts) with
// empty chunks at the start, between two chunks and at the end, as a writer that
// closes a chunk on demand may leave them: the same records as the file without them.
void insert_empty_chunks(std::vector<std::uint8_t>& bytes, std::uint64_t points, std::uint32_t chunk_size) {
  const std::size_t data = test::at<std::uint32_t>(bytes, 96);
  const auto table_at = static_cast<std::size_t>(test::at<std::int64_t>(bytes, data));
  auto chunks = laz::parse_chunk_table(std::span(bytes).subspan(table_at), false, 100);
  for (std::size_t k = 0; k < chunks.size(); ++k) chunks[k].point_count = std::min<std::uint64_t>(chunk_size, points - k * chunk_size);
  ASSERT_GE(chunks.size(), 2u);
  chunks.insert(chunks.begin() + 1, laz::ChunkEntry{0, 0});
  chunks.insert(chunks.begin(), laz::ChunkEntry{0, 0});
  chunks.push_back(laz::ChunkEntry{0, 0});
  const auto table = laz::serialize_chunk_table(chunks, true);
  bytes.resize(table_at);
  bytes.insert(bytes.end(), table.begin(), table.end());
  // The LASzip VLR's chunk size: 12 bytes into its payload, after a 54-byte header
  // whose user ID starts at byte 2.
  for (std::size_t k = 375; k + 14 < data; ++k) {
    if (std::memcmp(&bytes[k], "laszip encoded", 14) == 0) {
      const std::uint32_t variable = 0xFFFFFFFFu;
      std::memcpy(&bytes[k - 2 + 54 + 12], &variable, 4);
    }
  }
}

TEST(ScanTimeRangeLaz, EmptyChunksAreNoEntriesAndSpansReadAcrossThem) {
  test::ScratchDir dir;
  const auto points = timed_points(120'001, 100.0);
  const fs::path fixed = write_scan(dir / "fixed.laz", points, true);
  auto bytes = test::read_bytes(fixed);
  insert_empty_chunks(bytes, points.size(), 50'000);
  const fs::path path = dir / "variable.laz";
  test::write_bytes(path, bytes);
  const auto all = read_all(fixed);
  expect_same(read_all(path), all);

  LasReader reader(path);
  ASSERT_EQ(reader.entry_count(), 3u);  // 6 chunks, 3 of them empty
  for (std::uint64_t k = 0; k < 3; ++k) {
    EXPECT_EQ(reader.entry_point(k), 50'000 * k);
    EXPECT_EQ(reader.entry_gps_time(k), all[50'000 * k].gps_time);
  }
  ScanTimeRange range({path}, 16);
  ASSERT_TRUE(range.ordered()) << range.disorder();
  const double inf = std::numeric_limits<double>::infinity();
  for (const auto& [t0, t1] : std::vector<std::pair<double, double>>{
           {all[49'990].gps_time, all[50'010].gps_time}, {-inf, 100.1}, {all[119'000].gps_time, all[119'100].gps_time}}) {
    expect_same(read_span(range, t0, t1), in_span(all, t0, t1));
  }
}

// The narrow read (read_span with a RecordFilter): the same records as the decoded
// read, piece by piece, each decoded by RecordPiece::point as read() decodes it, their
// times, scan angles and bisections on the stored records, the filter's marks rebased to the part of
// the piece in the span; the fields the filter looks at raw are those decoded.
std::vector<LasPoint> narrow_span(ScanTimeRange& range, double t0, double t1, std::vector<std::size_t>* marked,
                                  std::size_t chunk = 4096) {
  std::vector<LasPoint> got;
  const ScanTimeRange::RecordFilter every_seventh = [](std::span<const std::uint8_t> records,
                                                       const ScanTimeRange::RecordFields& f,
                                                       std::vector<std::uint32_t>& marks) {
    for (std::size_t i = 0; i * f.length < records.size(); ++i) {
      if (f.intensity(records.data() + i * f.length) % 7 == 0) marks.push_back(static_cast<std::uint32_t>(i));
    }
  };
  EXPECT_TRUE(range.read_span(t0, t1, chunk, every_seventh, [&](const ScanTimeRange::RecordPiece& piece) {
    EXPECT_GT(piece.size(), 0u);
    for (const std::uint32_t m : piece.marks()) {
      EXPECT_LT(m, piece.size());
      marked->push_back(got.size() + m);
    }
    for (std::size_t i = 0; i < piece.size(); ++i) {
      got.push_back(piece.point(i));
      EXPECT_EQ(piece.time_s(i), got.back().gps_time);
      EXPECT_EQ(piece.angle_deg(i), static_cast<double>(got.back().scan_angle_deg));
    }
    const double mid = piece.time_s(piece.size() / 2);
    EXPECT_EQ(piece.time_s(piece.lower_bound(mid)), mid);
    EXPECT_TRUE(piece.lower_bound(mid) == 0 || piece.time_s(piece.lower_bound(mid) - 1) < mid);
    EXPECT_TRUE(piece.upper_bound(mid) == piece.size() || piece.time_s(piece.upper_bound(mid)) > mid);
    EXPECT_EQ(piece.time_s(piece.upper_bound(mid) - 1), mid);
    return true;
  }));
  return got;
}

TEST_P(ScanTimeRangeTest, NarrowReadHasTheRecordsOfTheDecodedOneAndTheMarksOfTheFilter) {
  test::ScratchDir dir;
  const bool laz = GetParam();
  const TimedScan scan = timed_scan(dir / (laz ? "scan.laz" : "scan.las"), laz);
  const auto& points = scan.points;
  const fs::path& path = scan.path;
  const auto& all = scan.all;
  ScanTimeRange range({path});
  const double inf = std::numeric_limits<double>::infinity();
  for (const auto& [t0, t1] : std::vector<std::pair<double, double>>{
           {all[60'000].gps_time, all[90'001].gps_time}, {101.00005, 102.5}, {-inf, inf}, {200.0, 300.0}}) {
    std::vector<std::size_t> marked;
    const auto got = narrow_span(range, t0, t1, &marked);
    const auto want = in_span(all, t0, t1);
    expect_same(got, want);
    std::vector<std::size_t> sevenths;
    for (std::size_t i = 0; i < want.size(); ++i) {
      if (want[i].intensity % 7 == 0) sevenths.push_back(i);
    }
    EXPECT_EQ(marked, sevenths) << t0;
  }
  EXPECT_TRUE(range.ordered());
  // A record back in time is seen by the narrow read as by the decoded one.
  auto swapped = points;
  std::swap(swapped[100'020], swapped[100'026]);
  const fs::path bad = write_scan(dir / (laz ? "swap.laz" : "swap.las"), swapped, laz);
  ScanTimeRange disordered({bad}, 2);
  ASSERT_TRUE(disordered.ordered());
  EXPECT_FALSE(disordered.read_span(
      -inf, inf, 4096, [](std::span<const std::uint8_t>, const ScanTimeRange::RecordFields&, std::vector<std::uint32_t>&) {},
      [](const ScanTimeRange::RecordPiece&) { return true; }));
  EXPECT_FALSE(disordered.ordered());
}

// LasReader::read_raw_at (LAS): the records read_raw gives from there, on two threads
// at once, the sequential read left where it was; a file cut short after it was opened
// is an InputError naming the first record missing, in a span read too.
TEST(ScanTimeRangeAtPlace, RecordsAtTheirPlaceOnTwoThreads) {
  test::ScratchDir dir;
  const auto points = timed_points(100'000, 100.0);
  const fs::path path = write_scan(dir / "scan.las", points, false);
  LasReader reader(path);
  ASSERT_TRUE(reader.reads_at_place());
  const std::size_t rl = reader.header().point_record_length;
  std::vector<std::uint8_t> want;
  reader.seek(40'000);
  reader.read_raw(want, 30'000);
  reader.seek(10);
  std::vector<std::uint8_t> a(15'000 * rl), b(15'000 * rl);
  std::thread other([&] { reader.read_raw_at(55'000, 15'000, b.data()); });
  reader.read_raw_at(40'000, 15'000, a.data());
  other.join();
  a.insert(a.end(), b.begin(), b.end());
  EXPECT_EQ(a, want);
  std::vector<LasPoint> next;
  reader.read(next, 1);
  EXPECT_EQ(next.front().gps_time, read_all(path)[10].gps_time);
  EXPECT_THROW(reader.read_raw_at(99'999, 2, a.data()), InputError);
  EXPECT_FALSE(LasReader(write_scan(dir / "scan.laz", points, true)).reads_at_place());

  ScanTimeRange range({path});
  ASSERT_TRUE(range.ordered());
  fs::resize_file(path, fs::file_size(path) - 1000 * rl);
  try {
    range.read_span(-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(), 4096,
                    [](std::span<const std::uint8_t>, const ScanTimeRange::RecordFields&, std::vector<std::uint32_t>&) {},
                    [](const ScanTimeRange::RecordPiece&) { return true; });
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("point 99001 of 100000 cannot be read"), std::string::npos) << e.what();
  }
}

// A legacy LAS 1.2 record (R15 tables 8 and 10, formats 1 and 3): the GPS time at byte
// 20, the scan angle a whole-degree int8 at byte 16 (RecordPiece::angle_deg as decoded).
TEST(ScanTimeRangeFields, LegacyFormatsFieldsAreTheDecodedOnes) {
  test::ScratchDir dir;
  for (const int format : {1, 3}) {
    const std::size_t header = 227, rl = format == 1 ? 28 : 34, n = 300;
    std::vector<std::uint8_t> b(header + rl * n, 0);
    std::memcpy(b.data(), "LASF", 4);
    b[24] = 1;
    b[25] = 2;
    auto set16 = [&](std::size_t at, std::uint16_t v) { std::memcpy(b.data() + at, &v, 2); };
    auto set32 = [&](std::size_t at, std::uint32_t v) { std::memcpy(b.data() + at, &v, 4); };
    auto setd = [&](std::size_t at, double v) { std::memcpy(b.data() + at, &v, 8); };
    set16(94, static_cast<std::uint16_t>(header));
    set32(96, static_cast<std::uint32_t>(header));
    b[104] = static_cast<std::uint8_t>(format);
    set16(105, static_cast<std::uint16_t>(rl));
    set32(107, static_cast<std::uint32_t>(n));
    set32(111, static_cast<std::uint32_t>(n));
    for (int k = 0; k < 3; ++k) setd(131 + 8 * static_cast<std::size_t>(k), 0.01);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t r = header + rl * i;
      set32(r, static_cast<std::uint32_t>(i));
      set16(r + 12, static_cast<std::uint16_t>(60'000 + i));
      b[r + 14] = 1 | (1 << 3);
      b[r + 16] = static_cast<std::uint8_t>(static_cast<std::int8_t>(static_cast<int>(i % 181) - 90));
      setd(r + 20, 10.0 + 0.001 * static_cast<double>(i));
    }
    const fs::path path = dir / "legacy.las";
    test::write_bytes(path, b);
    const auto all = read_all(path);
    ScanTimeRange range({path});
    ASSERT_TRUE(range.ordered()) << range.disorder();
    std::size_t seen = 0;
    EXPECT_TRUE(range.read_span(
        10.05, 10.2, 4096,
        [](std::span<const std::uint8_t>, const ScanTimeRange::RecordFields&, std::vector<std::uint32_t>&) {},
        [&](const ScanTimeRange::RecordPiece& piece) {
          const ScanTimeRange::RecordFields f = ScanTimeRange::RecordFields::of(range.reader(0).header());
          EXPECT_FALSE(f.angle_16bit);
          for (std::size_t i = 0; i < piece.size(); ++i, ++seen) {
            const LasPoint& want = all[50 + seen];
            EXPECT_EQ(piece.point(i).x, want.x);
            EXPECT_EQ(piece.time_s(i), want.gps_time);
            EXPECT_EQ(piece.angle_deg(i), static_cast<double>(want.scan_angle_deg));
            const std::uint8_t* r = b.data() + header + rl * (50 + seen);
            EXPECT_EQ(f.intensity(r), want.intensity);
            EXPECT_EQ(static_cast<float>(f.angle_units<false>(r) * f.angle_unit_deg), want.scan_angle_deg);
          }
          return true;
        }));
    EXPECT_EQ(seen, in_span(all, 10.05, 10.2).size());
  }
  // Format 6: the 0.006 degree int16 at byte 18, as the decode scales it.
  const auto points = timed_points(1000, 5.0);
  const fs::path six = write_scan(dir / "six.las", points, false);
  const auto all = read_all(six);
  const auto b = test::read_bytes(six);
  LasReader reader(six);
  const ScanTimeRange::RecordFields f = ScanTimeRange::RecordFields::of(reader.header());
  EXPECT_TRUE(f.angle_16bit);
  for (std::size_t i = 0; i < all.size(); ++i) {
    const std::uint8_t* r = b.data() + reader.header().offset_to_point_data + f.length * i;
    EXPECT_EQ(f.intensity(r), all[i].intensity);
    EXPECT_EQ(static_cast<float>(f.angle_units<true>(r) * f.angle_unit_deg), all[i].scan_angle_deg);
  }
}

INSTANTIATE_TEST_SUITE_P(LasAndLaz, ScanTimeRangeTest, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& p) { return p.param ? "Laz" : "Las"; });

}  // namespace
}  // namespace tmls
