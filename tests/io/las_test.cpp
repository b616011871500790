#include "tmls/io/las.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>

#include "io_test_util.hpp"
#include "tmls/core/error.hpp"

namespace tmls {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;
using ::testing::HasSubstr;

const fs::path kSampleScan = fs::path(TMLS_TEST_DATA_DIR) / "samples/sample40/survey/scan.las";

using test::at;
using test::read_bytes;
using test::write_bytes;
template <typename T>
void set(std::vector<std::uint8_t>& b, std::size_t offset, T v) {
  std::memcpy(b.data() + offset, &v, sizeof(T));
}

std::vector<LasPoint> make_points(std::size_t n, Vec3 origin) {
  std::vector<LasPoint> points(n);
  for (std::size_t i = 0; i < n; ++i) {
    LasPoint& p = points[i];
    const double a = 0.01 * static_cast<double>(i);
    p.x = origin.x() + 3.0 * std::cos(a) + 1e-5 * static_cast<double>(i % 7);
    p.y = origin.y() + 2.5 * std::sin(a) - 0.25 * a;
    p.z = origin.z() + 1.5 + 0.001 * static_cast<double>(i);
    p.gps_time = 1000.0 + 1e-5 * static_cast<double>(i);
    p.intensity = static_cast<std::uint16_t>((i * 977) % 65536);
    p.scan_angle_deg = static_cast<float>(-179.994 + 0.006 * static_cast<double>(i % 60000));
    p.return_number = static_cast<std::uint8_t>(1 + i % 3);
    p.number_of_returns = 3;
    p.classification = static_cast<std::uint8_t>(i % 200);
    p.user_data = static_cast<std::uint8_t>(i % 256);
    p.point_source_id = static_cast<std::uint16_t>(i % 1000);
    p.chainage_m = 50.0 + 0.0125 * static_cast<double>(i);
  }
  return points;
}

std::vector<LasPoint> read_all(LasReader& reader, std::size_t chunk) {
  std::vector<LasPoint> all, part;
  while (reader.read(part, chunk) > 0) all.insert(all.end(), part.begin(), part.end());
  return all;
}

double quantize(double v, double offset) { return std::nearbyint((v - offset) / 1e-4) * 1e-4 + offset; }

TEST(LasWriter, RoundTripFormat6WithWktAndChainage) {
  ScratchDir dir;
  const auto path = dir / "cloud.las";
  const Vec3 origin(500000.0, 4400000.0, 50.0);
  const auto points = make_points(100003, origin);
  LasWriterOptions options;
  options.wkt = "PROJCS[\"CGCS2000 / 3-degree Gauss-Kruger CM 117E\",AUTHORITY[\"EPSG\",\"4548\"]]";
  options.chainage_extra_bytes = true;
  options.adjusted_standard_gps_time = true;
  options.file_source_id = 7;
  {
    LasWriter writer(path, options);
    writer.write(std::span(points).first(10));
    writer.write(std::span(points).subspan(10));
    EXPECT_EQ(writer.count(), points.size());
    EXPECT_FALSE(fs::exists(path)) << "written under a temporary name until close()";
    writer.close();
  }
  ASSERT_TRUE(fs::exists(path));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1) << "no temporary left";

  LasReader reader(path);
  const LasHeaderInfo& h = reader.header();
  EXPECT_EQ(h.version_major, 1);
  EXPECT_EQ(h.version_minor, 4);
  EXPECT_EQ(h.point_format, 6);
  EXPECT_EQ(h.point_record_length, 38);  // 30 + chainage double
  EXPECT_EQ(h.header_size, 375);
  EXPECT_EQ(h.point_count, points.size());
  EXPECT_EQ(h.global_encoding, (1 << 4) | 1);
  EXPECT_EQ(h.file_source_id, 7);
  EXPECT_EQ(h.wkt, options.wkt);
  EXPECT_TRUE(h.has_chainage);
  EXPECT_EQ(h.offset, Vec3(500000.0, 4400000.0, 0.0));
  EXPECT_EQ(h.scale, Vec3::Constant(0.0001));
  EXPECT_EQ(h.points_by_return[0], 33335u);
  EXPECT_EQ(h.points_by_return[1], 33334u);
  EXPECT_EQ(h.points_by_return[2], 33334u);
  EXPECT_EQ(h.points_by_return[3], 0u);
  EXPECT_EQ(h.system_identifier, "TMLS");

  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (const auto& p : points) {
    const Vec3 q(quantize(p.x, h.offset.x()), quantize(p.y, h.offset.y()), quantize(p.z, h.offset.z()));
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  EXPECT_TRUE((h.min - lo).isZero(1e-9)) << h.min.transpose() << " vs " << lo.transpose();
  EXPECT_TRUE((h.max - hi).isZero(1e-9)) << h.max.transpose() << " vs " << hi.transpose();

  const auto back = read_all(reader, 4099);
  ASSERT_EQ(back.size(), points.size());
  EXPECT_EQ(reader.points_read(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const LasPoint& a = points[i];
    const LasPoint& b = back[i];
    // 0.1 mm grid at E 500000 / N 4400000: within half a unit.
    ASSERT_NEAR(b.x, a.x, 0.5e-4 + 1e-9) << i;
    ASSERT_NEAR(b.y, a.y, 0.5e-4 + 1e-9) << i;
    ASSERT_NEAR(b.z, a.z, 0.5e-4 + 1e-9) << i;
    ASSERT_EQ(b.gps_time, a.gps_time) << i;
    ASSERT_EQ(b.intensity, a.intensity) << i;
    ASSERT_NEAR(b.scan_angle_deg, a.scan_angle_deg, 0.003 + 1e-4) << i;
    ASSERT_EQ(b.return_number, a.return_number) << i;
    ASSERT_EQ(b.number_of_returns, a.number_of_returns) << i;
    ASSERT_EQ(b.classification, a.classification) << i;
    ASSERT_EQ(b.user_data, a.user_data) << i;
    ASSERT_EQ(b.point_source_id, a.point_source_id) << i;
    ASSERT_EQ(b.chainage_m, a.chainage_m) << i;
  }
  reader.rewind();
  std::vector<LasPoint> first;
  ASSERT_EQ(reader.read(first, 3), 3u);
  EXPECT_EQ(first[2].gps_time, points[2].gps_time);
}

TEST(LasWriter, HeaderBytesPerR15) {
  ScratchDir dir;
  const auto path = dir / "h.las";
  LasWriterOptions options;
  options.wkt = "LOCAL_CS[\"tunnel grid\"]";
  options.chainage_extra_bytes = true;
  LasWriter writer(path, options);
  writer.write(make_points(10, Vec3(1000, 2000, 50)));
  writer.close();
  const auto b = read_bytes(path);
  ASSERT_GE(b.size(), 375u);
  EXPECT_EQ(std::memcmp(b.data(), "LASF", 4), 0);
  EXPECT_EQ(at<std::uint16_t>(b, 6), 1 << 4);  // WKT bit, standard GPS time not set
  EXPECT_EQ(b[24], 1);
  EXPECT_EQ(b[25], 4);
  EXPECT_EQ(at<std::uint16_t>(b, 94), 375);
  const std::uint32_t wkt_vlr = 54 + static_cast<std::uint32_t>(options.wkt.size()) + 1;
  const std::uint32_t eb_vlr = 54 + 192;
  EXPECT_EQ(at<std::uint32_t>(b, 96), 375 + wkt_vlr + eb_vlr);  // offset to point data past the VLRs
  EXPECT_EQ(at<std::uint32_t>(b, 100), 2u);
  EXPECT_EQ(b[104], 6);
  EXPECT_EQ(at<std::uint16_t>(b, 105), 38);
  EXPECT_EQ(at<std::uint32_t>(b, 107), 0u);  // legacy count
  for (int k = 0; k < 5; ++k) EXPECT_EQ(at<std::uint32_t>(b, 111 + 4 * k), 0u);
  EXPECT_EQ(at<double>(b, 131), 0.0001);
  EXPECT_EQ(at<double>(b, 155), 1000.0);
  EXPECT_EQ(at<double>(b, 163), 2000.0);
  EXPECT_EQ(at<std::uint64_t>(b, 247), 10u);  // 64-bit count
  EXPECT_EQ(at<std::uint64_t>(b, 255), 4u);   // returns 1, 4, 7, 10 are first returns
  // The WKT VLR: LASF_Projection / 2112, null-terminated.
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(b.data() + 375 + 2)), "LASF_Projection");
  EXPECT_EQ(at<std::uint16_t>(b, 375 + 18), 2112);
  EXPECT_EQ(at<std::uint16_t>(b, 375 + 20), options.wkt.size() + 1);
  EXPECT_EQ(b[375 + 54 + options.wkt.size()], 0);
  // The extra-bytes VLR: LASF_Spec / 4, one 192-byte descriptor, double "chainage".
  const std::size_t eb = 375 + wkt_vlr;
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(b.data() + eb + 2)), "LASF_Spec");
  EXPECT_EQ(at<std::uint16_t>(b, eb + 18), 4);
  EXPECT_EQ(at<std::uint16_t>(b, eb + 20), 192);
  EXPECT_EQ(b[eb + 54 + 2], 10);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(b.data() + eb + 54 + 4)), "chainage");
  EXPECT_EQ(b.size(), 375 + wkt_vlr + eb_vlr + 10 * 38);
}

// The same points give the same bytes on any day: no creation date unless
// SOURCE_DATE_EPOCH gives one (header bytes 90-93: day of year, year).
TEST(LasWriter, CreationDateOnlyFromSourceDateEpoch) {
  ScratchDir dir;
  auto write = [&](const char* name) {
    LasWriter writer(dir / name);
    writer.write(make_points(100, Vec3(10, 20, 30)));
    writer.close();
    return read_bytes(dir / name);
  };
  ::unsetenv("SOURCE_DATE_EPOCH");
  const auto a = write("a.las");
  EXPECT_EQ(at<std::uint16_t>(a, 90), 0);
  EXPECT_EQ(at<std::uint16_t>(a, 92), 0);
  EXPECT_EQ(a, write("b.las"));
  ::setenv("SOURCE_DATE_EPOCH", "1797379200", 1);  // 2026-12-16 00:00:00 UTC: day 350
  const auto c = write("c.las");
  ::unsetenv("SOURCE_DATE_EPOCH");
  EXPECT_EQ(at<std::uint16_t>(c, 90), 350);
  EXPECT_EQ(at<std::uint16_t>(c, 92), 2026);
}

TEST(LasWriter, NoPointsNoOptions) {
  ScratchDir dir;
  const auto path = dir / "empty.las";
  LasWriter writer(path);
  writer.close();
  LasReader reader(path);
  EXPECT_EQ(reader.header().point_count, 0u);
  EXPECT_EQ(reader.header().point_record_length, 30);
  EXPECT_EQ(reader.header().offset_to_point_data, 375u);
  EXPECT_TRUE(reader.header().wkt.empty());
  EXPECT_FALSE(reader.header().has_chainage);
  std::vector<LasPoint> out;
  EXPECT_EQ(reader.read(out), 0u);
  EXPECT_EQ(fs::file_size(path), 375u);
}

TEST(LasWriter, WithoutCloseLeavesNothing) {
  ScratchDir dir;
  {
    LasWriter writer(dir / "x.las");
    writer.write(make_points(1000, Vec3::Zero()));
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(LasWriter, GivenOffsetAndFarPointIsAnError) {
  ScratchDir dir;
  LasWriterOptions options;
  options.offset_given = true;
  options.offset = Vec3(500000, 4400000, 0);
  LasWriter writer(dir / "far.las", options);
  LasPoint p;
  p.x = 500000.0 + 250000.0;  // beyond +-214 km at 0.1 mm
  p.y = 4400000.0;
  EXPECT_INPUT_ERROR(writer.write(p), "far.las", "cannot be stored");
  p.x = std::numeric_limits<double>::quiet_NaN();
  EXPECT_INPUT_ERROR(writer.write(p), "not finite");
}

TEST(LasWriter, PointThatCannotBeStoredIsNamedInAnyChunk) {
  // The writer packs 16 K records at a time and checks each chunk's bounds: the
  // error still names the first point that cannot be stored, wherever it lies.
  ScratchDir dir;
  LasWriterOptions options;
  options.offset_given = true;
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity(), -250000.0, 1e300}) {
    LasWriter writer(dir / "bad.las", options);
    auto points = make_points(40000, Vec3::Zero());
    points[20001].z = bad;
    points[30000].y = bad;
    EXPECT_INPUT_ERROR(writer.write(points), "bad.las", "point 20001 at", "cannot be stored");
  }
}

TEST(LasWriter, CoordinatesAtTheInt32EndsAreStored) {
  // k = round_even((x - offset) / scale) from -2^31 to 2^31 - 1 is stored, with the
  // header's bounds; one step of 0.1 mm beyond either end is an error.
  ScratchDir dir;
  LasWriterOptions options;
  options.offset_given = true;
  options.scale = Vec3::Constant(0.25);  // exact in binary: k * scale is exact
  std::vector<LasPoint> points(3);
  points[0].x = -2147483648.0 * 0.25;
  points[0].y = 2147483647.0 * 0.25;
  points[0].z = -0.125;                 // k = -0.5 rounds to even: 0
  points[1].x = 2147483647.0 * 0.25;
  points[1].y = -2147483648.0 * 0.25;
  points[1].z = 0.375;                  // k = 1.5: 2
  points[2].z = -0.375;                 // k = -1.5: -2
  {
    LasWriter writer(dir / "ends.las", options);
    writer.write(points);
    writer.close();
  }
  LasReader reader(dir / "ends.las");
  EXPECT_EQ(reader.header().min.x(), -2147483648.0 * 0.25);
  EXPECT_EQ(reader.header().max.x(), 2147483647.0 * 0.25);
  EXPECT_EQ(reader.header().min.y(), -2147483648.0 * 0.25);
  EXPECT_EQ(reader.header().max.y(), 2147483647.0 * 0.25);
  EXPECT_EQ(reader.header().min.z(), -0.5);
  EXPECT_EQ(reader.header().max.z(), 0.5);
  std::vector<LasPoint> back;
  ASSERT_EQ(reader.read(back), 3u);
  EXPECT_EQ(back[0].x, points[0].x);
  EXPECT_EQ(back[0].y, points[0].y);
  EXPECT_EQ(back[0].z, 0.0);
  EXPECT_EQ(back[1].x, points[1].x);
  EXPECT_EQ(back[1].y, points[1].y);
  EXPECT_EQ(back[1].z, 0.5);
  EXPECT_EQ(back[2].z, -0.5);
  for (const double beyond : {2147483647.5 * 0.25 + 0.0625, -2147483648.5 * 0.25 - 0.0625}) {
    LasWriter writer(dir / "beyond.las", options);
    LasPoint p;
    p.y = beyond;
    EXPECT_INPUT_ERROR(writer.write(p), "beyond.las", "point 0 at", "cannot be stored");
  }
}

TEST(LasWriter, OptionsValidate) {
  LasWriterOptions options;
  EXPECT_TRUE(options.is_valid());
  options.scale.x() = 0.0;
  std::string why;
  EXPECT_FALSE(options.is_valid(&why));
  EXPECT_THAT(why, HasSubstr("scale"));
  ScratchDir dir;
  EXPECT_THROW(LasWriter(dir / "x.las", options), std::invalid_argument);
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(LasWriter, OffsetsKeepTenthOfMillimetreInLargeGrid) {
  ScratchDir dir;
  const auto path = dir / "grid.las";
  std::vector<LasPoint> points(2);
  points[0].x = 500000.1234;
  points[0].y = 4400000.5678;
  points[0].z = 1234.5679;
  points[1].x = 499999.9999;
  points[1].y = 4399999.0001;
  points[1].z = -12.3456;
  LasWriter writer(path);
  writer.write(points);
  writer.close();
  LasReader reader(path);
  std::vector<LasPoint> back;
  ASSERT_EQ(reader.read(back), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(back[i].x, points[i].x, 1e-6);
    EXPECT_NEAR(back[i].y, points[i].y, 1e-6);
    EXPECT_NEAR(back[i].z, points[i].z, 1e-6);
  }
}

// --- reading other versions and formats -------------------------------------------

// A minimal LAS 1.0-1.3 file of format 0-5, built byte by byte (independent of the
// writer): R15 tables 7 to 12.
std::vector<std::uint8_t> legacy_las(int minor, int format, int n) {
  const std::size_t header = minor <= 2 ? 227 : 235;
  static constexpr std::size_t kLengths[] = {20, 28, 26, 34, 57, 63};
  const std::size_t rl = kLengths[format];
  std::vector<std::uint8_t> b(header + rl * static_cast<std::size_t>(n), 0);
  std::memcpy(b.data(), "LASF", 4);
  b[24] = 1;
  b[25] = static_cast<std::uint8_t>(minor);
  set<std::uint16_t>(b, 94, static_cast<std::uint16_t>(header));
  set<std::uint32_t>(b, 96, static_cast<std::uint32_t>(header));
  b[104] = static_cast<std::uint8_t>(format);
  set<std::uint16_t>(b, 105, static_cast<std::uint16_t>(rl));
  set<std::uint32_t>(b, 107, static_cast<std::uint32_t>(n));
  set<std::uint32_t>(b, 111, static_cast<std::uint32_t>(n));
  for (int k = 0; k < 3; ++k) set<double>(b, 131 + 8 * k, 0.01);
  set<double>(b, 155, 100.0);
  for (int i = 0; i < n; ++i) {
    const std::size_t r = header + rl * static_cast<std::size_t>(i);
    set<std::int32_t>(b, r + 0, 100 * i);
    set<std::int32_t>(b, r + 4, -i);
    set<std::int32_t>(b, r + 8, 7);
    set<std::uint16_t>(b, r + 12, static_cast<std::uint16_t>(1000 + i));
    b[r + 14] = static_cast<std::uint8_t>(1 | (2 << 3));
    b[r + 15] = static_cast<std::uint8_t>(5 | 0x80);  // class 5, withheld flag
    b[r + 16] = static_cast<std::uint8_t>(static_cast<std::int8_t>(-i));
    b[r + 17] = 9;
    set<std::uint16_t>(b, r + 18, 42);
    if (format == 1 || format >= 3) set<double>(b, r + 20, 0.5 * i);
    if (format >= 2) b[r + rl - 1] = 0xEE;  // colour / wave packet bytes, not read
  }
  return b;
}

TEST(LasReader, ReadsLas10To13Formats0To5) {
  ScratchDir dir;
  for (int minor : {0, 1, 2, 3}) {
    for (int format : {0, 1, 2, 3, 4, 5}) {
      SCOPED_TRACE(testing::Message() << "1." << minor << " format " << format);
      const auto path = dir / "legacy.las";
      write_bytes(path, legacy_las(minor, format, 5));
      LasReader reader(path);
      EXPECT_EQ(reader.header().point_count, 5u);
      EXPECT_EQ(reader.header().points_by_return[0], 5u);
      const auto pts = read_all(reader, 2);
      ASSERT_EQ(pts.size(), 5u);
      EXPECT_DOUBLE_EQ(pts[3].x, 103.0);
      EXPECT_DOUBLE_EQ(pts[3].y, -0.03);
      EXPECT_DOUBLE_EQ(pts[3].z, 0.07);
      EXPECT_EQ(pts[3].intensity, 1003);
      EXPECT_EQ(pts[3].return_number, 1);
      EXPECT_EQ(pts[3].number_of_returns, 2);
      EXPECT_EQ(pts[3].classification, 5);
      EXPECT_EQ(pts[3].scan_angle_deg, -3.0f);
      EXPECT_EQ(pts[3].user_data, 9);
      EXPECT_EQ(pts[3].point_source_id, 42);
      EXPECT_EQ(pts[3].gps_time, (format == 1 || format >= 3) ? 1.5 : 0.0);
      EXPECT_TRUE(std::isnan(pts[3].chainage_m));
    }
  }
}

// read() with LasTimeBounds: the least and greatest time of each read's points, as
// std::min / std::max over them (a NaN passed over), LAS and LAZ alike; +inf / -inf
// for a read of nothing or of NaN times only; 0 / 0 for formats without GPS time.
TEST(LasReader, ReadGivesTheTimeBoundsOfItsPoints) {
  ScratchDir dir;
  auto points = make_points(5000, Vec3(1000.0, 2000.0, 10.0));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (i % 7 == 3) points[i].gps_time = 2000.0 - 0.5 * static_cast<double>(i % 11);  // out of order
    if (i % 13 == 5) points[i].gps_time = nan;
  }
  for (std::size_t i = 1000; i < 1300; ++i) points[i].gps_time = nan;  // a read of NaN times only
  points[4998].gps_time = -5.0;  // the least time of the last read
  for (const bool laz : {false, true}) {
    SCOPED_TRACE(laz ? "LAZ" : "LAS");
    const auto path = dir / (laz ? "times.laz" : "times.las");
    LasWriterOptions options;
    options.laz = laz;
    LasWriter writer(path, options);
    writer.write(points);
    writer.close();
    LasReader reader(path);
    std::vector<LasPoint> got;
    std::size_t from = 0;
    for (const std::size_t chunk : {1000u, 300u, 1u, 2000u, 1699u}) {
      LasTimeBounds times;
      ASSERT_EQ(reader.read(got, chunk, times), chunk);
      double lo = inf, hi = -inf;
      for (const LasPoint& p : got) {
        lo = std::min(lo, p.gps_time);
        hi = std::max(hi, p.gps_time);
      }
      EXPECT_EQ(times.min_s, lo) << "from " << from;
      EXPECT_EQ(times.max_s, hi) << "from " << from;
      if (from == 1000) EXPECT_EQ(times.min_s, inf);
      if (from == 1300) EXPECT_EQ(times.min_s, got[0].gps_time);
      if (from == 3301) EXPECT_EQ(times.min_s, -5.0);
      from += chunk;
    }
    LasTimeBounds none{0.0, 0.0};
    EXPECT_EQ(reader.read(got, 10, none), 0u);
    EXPECT_EQ(none.min_s, inf);
    EXPECT_EQ(none.max_s, -inf);
  }
  for (const int format : {0, 1}) {
    const auto path = dir / "legacy.las";
    write_bytes(path, legacy_las(2, format, 5));
    LasReader reader(path);
    std::vector<LasPoint> got;
    LasTimeBounds times;
    ASSERT_EQ(reader.read(got, 10, times), 5u);
    EXPECT_EQ(times.min_s, 0.0) << format;
    EXPECT_EQ(times.max_s, format == 1 ? 2.0 : 0.0) << format;
  }
}

TEST(LasReader, ReadsFormat7AndUndescribedExtraBytes) {
  ScratchDir dir;
  // Patch a format 6 file into format 7 layout (36 bytes) plus 2 undocumented bytes.
  const auto src = dir / "six.las";
  LasWriter writer(src);
  const auto points = make_points(4, Vec3(0, 0, 0));
  writer.write(points);
  writer.close();
  auto b = read_bytes(src);
  const std::size_t n = 4, rl6 = 30, rl7 = 38;
  std::vector<std::uint8_t> out(b.begin(), b.begin() + 375);
  out[104] = 7;
  set<std::uint16_t>(out, 105, static_cast<std::uint16_t>(rl7));
  for (std::size_t i = 0; i < n; ++i) {
    out.insert(out.end(), b.begin() + 375 + static_cast<std::ptrdiff_t>(i * rl6),
               b.begin() + 375 + static_cast<std::ptrdiff_t>((i + 1) * rl6));
    out.insert(out.end(), rl7 - rl6, 0xAB);  // RGB + 2 extra bytes
  }
  write_bytes(dir / "seven.las", out);
  LasReader reader(dir / "seven.las");
  EXPECT_EQ(reader.header().point_format, 7);
  const auto back = read_all(reader, 100);
  ASSERT_EQ(back.size(), n);
  EXPECT_EQ(back[3].gps_time, points[3].gps_time);
  EXPECT_EQ(back[3].intensity, points[3].intensity);
  EXPECT_NEAR(back[3].x, points[3].x, 0.5e-4 + 1e-12);
}

TEST(LasReader, ReadsFormats8To10WithChainageAfterTheirFields) {
  ScratchDir dir;
  // A format 6 file with the chainage extra bytes, re-laid as format 8 (RGB + NIR,
  // 38 bytes), 9 (wave packet, 59) and 10 (RGB + NIR + wave packet, 67): the base
  // fields first, the chainage double after the format's own bytes.
  const auto src = dir / "six.las";
  LasWriterOptions options;
  options.chainage_extra_bytes = true;
  LasWriter writer(src, options);
  const auto points = make_points(5, Vec3(0, 0, 0));
  writer.write(points);
  writer.close();
  const auto b = read_bytes(src);
  const std::uint32_t offset = at<std::uint32_t>(b, 96);
  for (const auto& [format, length] : {std::pair{8, 38}, {9, 59}, {10, 67}}) {
    SCOPED_TRACE(format);
    std::vector<std::uint8_t> out(b.begin(), b.begin() + offset);
    out[104] = static_cast<std::uint8_t>(format);
    set<std::uint16_t>(out, 105, static_cast<std::uint16_t>(length + 8));
    for (std::size_t i = 0; i < points.size(); ++i) {
      const auto rec = b.begin() + offset + static_cast<std::ptrdiff_t>(i * 38);
      out.insert(out.end(), rec, rec + 30);
      out.insert(out.end(), static_cast<std::size_t>(length - 30), 0xCD);
      out.insert(out.end(), rec + 30, rec + 38);  // the chainage
    }
    write_bytes(dir / "other.las", out);
    LasReader reader(dir / "other.las");
    EXPECT_TRUE(reader.header().has_chainage);
    const auto back = read_all(reader, 2);
    ASSERT_EQ(back.size(), points.size());
    EXPECT_EQ(back[4].gps_time, points[4].gps_time);
    EXPECT_EQ(back[4].chainage_m, points[4].chainage_m);
    EXPECT_NEAR(back[4].scan_angle_deg, points[4].scan_angle_deg, 0.003);
  }
}

TEST(LasReader, GpsTimeBaseFromTheGlobalEncoding) {
  ScratchDir dir;
  auto b = legacy_las(2, 1, 3);
  set<std::uint16_t>(b, 6, 1);  // adjusted standard GPS time
  write_bytes(dir / "std.las", b);
  EXPECT_TRUE(LasReader(dir / "std.las").header().adjusted_standard_gps_time());
  b[25] = 1;  // LAS 1.1 reserves the field: GPS week time whatever it holds
  write_bytes(dir / "week.las", b);
  EXPECT_FALSE(LasReader(dir / "week.las").header().adjusted_standard_gps_time());
  set<std::uint16_t>(b, 6, 0);
  b[25] = 2;
  write_bytes(dir / "week12.las", b);
  EXPECT_FALSE(LasReader(dir / "week12.las").header().adjusted_standard_gps_time());
}

// --- bad input ---------------------------------------------------------------------

class LasBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    LasWriter writer(good_);
    writer.write(make_points(1000, Vec3(1000, 2000, 0)));
    writer.close();
    bytes_ = read_bytes(good_);
  }
  fs::path patched(const std::vector<std::uint8_t>& b) {
    const auto p = dir_ / "bad.las";
    write_bytes(p, b);
    return p;
  }
  ScratchDir dir_;
  fs::path good_ = dir_ / "good.las";
  std::vector<std::uint8_t> bytes_;
};

TEST_F(LasBadInput, MissingFile) { EXPECT_INPUT_ERROR(LasReader(dir_ / "none.las"), "none.las", "not found"); }

TEST_F(LasBadInput, WrongSignature) {
  auto b = bytes_;
  std::memcpy(b.data(), "LASX", 4);
  EXPECT_INPUT_ERROR(LasReader(patched(b)), "bad.las", "signature is 'LASX', expected 'LASF'");
  EXPECT_INPUT_ERROR(LasReader(patched({})), "bad.las", "signature");
}

TEST_F(LasBadInput, UnsupportedVersion) {
  auto b = bytes_;
  b[25] = 5;
  EXPECT_INPUT_ERROR(LasReader(patched(b)), "unsupported LAS version 1.5");
  b[24] = 2;
  b[25] = 0;
  EXPECT_INPUT_ERROR(LasReader(patched(b)), "unsupported LAS version 2.0");
}

TEST_F(LasBadInput, UnsupportedFormat) {
  auto b = bytes_;
  b[104] = 11;
  EXPECT_INPUT_ERROR(LasReader(patched(b)), "bad.las", "unsupported point data record format 11");
  b[104] = 6 | 0x80;
  EXPECT_INPUT_ERROR(LasReader(patched(b)), "compressed point data", "without the LASzip VLR");
  b = bytes_;
  b[25] = 3;  // format 6 in a 1.3 file
  EXPECT_INPUT_ERROR(LasReader(patched(b)), "format 6 needs LAS 1.4");
}

TEST_F(LasBadInput, HeaderDisagreesWithFileSize) {
  auto b = bytes_;
  b.insert(b.end(), 30, 0);  // one record more than the header says
  EXPECT_INPUT_ERROR(LasReader(patched(b)), "bad.las", "disagrees with the file size");
  b = bytes_;
  set<std::uint32_t>(b, 96, static_cast<std::uint32_t>(b.size() + 10));  // offset past the end
  EXPECT_INPUT_ERROR(LasReader(patched(b)), "offset to point data");
  b = bytes_;
  set<std::uint16_t>(b, 94, 300);  // header smaller than 1.4 needs
  EXPECT_INPUT_ERROR(LasReader(patched(b)), "header size 300");
  b = bytes_;
  set<std::uint16_t>(b, 105, 20);  // record too short for format 6
  EXPECT_INPUT_ERROR(LasReader(patched(b)), "record length 20");
  b.resize(200);
  EXPECT_INPUT_ERROR(LasReader(patched(b)), "shorter than a LAS 1.4 header");
}

TEST_F(LasBadInput, TruncatedPointData) {
  auto b = bytes_;
  b.resize(b.size() - 30 * 100 - 7);  // 100 whole records and part of one more gone
  EXPECT_INPUT_ERROR(LasReader(patched(b)), "bad.las", "truncated point data", "header says 1000 points",
                     "holds 899 complete (101 missing)");
}

// --- an outside file ---------------------------------------------------------------

TEST(LasReader, Sample40ScanCountAndBounds) {
  ASSERT_TRUE(fs::exists(kSampleScan)) << kSampleScan;
  LasReader reader(kSampleScan);
  const LasHeaderInfo& h = reader.header();
  EXPECT_EQ(h.point_format, 6);
  EXPECT_EQ(h.version_minor, 4);
  // Count by the file size, independent of the header count.
  const std::uint64_t by_size = (fs::file_size(kSampleScan) - h.offset_to_point_data) / h.point_record_length;
  EXPECT_EQ(h.point_count, by_size);
  EXPECT_GT(h.point_count, 100000u);
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  double t_prev = -1e300;
  bool time_ordered = true;
  std::uint64_t n = 0;
  std::vector<LasPoint> chunk;
  while (reader.read(chunk, 65536) > 0) {
    for (const auto& p : chunk) {
      lo = lo.cwiseMin(Vec3(p.x, p.y, p.z));
      hi = hi.cwiseMax(Vec3(p.x, p.y, p.z));
      time_ordered = time_ordered && p.gps_time >= t_prev;
      t_prev = p.gps_time;
    }
    n += chunk.size();
  }
  EXPECT_EQ(n, h.point_count);
  EXPECT_TRUE(time_ordered);
  const double half_unit = 0.5 * h.scale.maxCoeff() + 1e-9;
  EXPECT_TRUE((h.min - lo).cwiseAbs().maxCoeff() <= half_unit) << h.min.transpose() << " vs " << lo.transpose();
  EXPECT_TRUE((h.max - hi).cwiseAbs().maxCoeff() <= half_unit) << h.max.transpose() << " vs " << hi.transpose();
}

}  // namespace
}  // namespace tmls
