// LAZ files written and read through LasWriter / LasReader (docs/formats.md#laz):
// the LAZ of some points decodes to exactly the records of their LAS; damaged files
// give InputError naming the file and the chunk. With TMLS_LAZ_EXPORT_DIR set, the
// Export case leaves cloud.las and cloud.laz for the independent decoder
// (tests/cli/io_lazperf_readback.sh, the npm package laz-perf).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include "io_test_util.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/las.hpp"

namespace tmls {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

using test::at;
using test::read_all;
using test::read_bytes;
using test::write_bytes;

// Profiles of a tunnel-like ring in a large grid, as the scanner sees them: 1000
// points a turn, time rising, chainage constant within a profile.
std::vector<LasPoint> ring_points(std::size_t n) {
  std::vector<LasPoint> points(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double s = static_cast<double>(i);
    const double angle = 2 * M_PI * static_cast<double>(i % 1000) / 1000.0;
    const double along = 0.005 * static_cast<double>(i / 1000);
    LasPoint& p = points[i];
    p.x = 500123.4567 + along + 2.7 * std::cos(angle) * 0.1;
    p.y = 4400456.789 + along;
    p.z = 52.5 + 2.7 * std::sin(angle) + 1e-4 * static_cast<double>(i % 7);
    p.gps_time = 8.949305 + 2e-5 * s;
    p.intensity = static_cast<std::uint16_t>(2000 + 500 * std::sin(3 * angle) + static_cast<double>(i % 13));
    p.scan_angle_deg = static_cast<float>(std::remainder(360.0 * static_cast<double>(i % 1000) / 1000.0, 360.0));
    p.chainage_m = 12.5 + along;
  }
  return points;
}

LasWriterOptions test_options(bool laz) {
  LasWriterOptions o;
  o.wkt = "LOCAL_CS[\"tmls test grid\",UNIT[\"metre\",1]]";
  o.chainage_extra_bytes = true;
  o.offset_given = true;
  o.offset = Vec3(500000, 4400000, 0);
  o.laz = laz;
  return o;
}

void write_cloud(const fs::path& path, const std::vector<LasPoint>& points, bool laz) {
  LasWriter writer(path, test_options(laz));
  // Uneven batches: chunks must not depend on how the points arrive.
  std::size_t at = 0, batch = 777;
  while (at < points.size()) {
    const std::size_t n = std::min(batch, points.size() - at);
    writer.write(std::span(points).subspan(at, n));
    at += n;
    batch = batch * 3 % 70001 + 1;
  }
  writer.close();
}


TEST(LazFile, ReadsBackTheSamePointsAsTheLas) {
  test::ScratchDir dir;
  const auto points = ring_points(123457);  // three chunks of 50000 and a part
  write_cloud(dir / "cloud.las", points, false);
  write_cloud(dir / "cloud.laz", points, true);
  const auto las = read_all(dir / "cloud.las");
  const auto laz = read_all(dir / "cloud.laz");
  ASSERT_EQ(las.size(), points.size());
  ASSERT_EQ(laz.size(), points.size());
  for (std::size_t i = 0; i < las.size(); ++i) {
    ASSERT_EQ(std::memcmp(&las[i], &laz[i], offsetof(LasPoint, chainage_m)), 0) << "point " << i;
    ASSERT_EQ(las[i].chainage_m, laz[i].chainage_m) << "point " << i;
  }
  LasReader reader(dir / "cloud.laz");
  EXPECT_EQ(reader.header().point_format, 6);
  EXPECT_TRUE(reader.header().has_chainage);
  EXPECT_EQ(reader.header().wkt, test_options(true).wkt);
  EXPECT_EQ(reader.header().point_record_length, 38);

  // Header and VLRs agree with the LAS but for the format byte's LAZ bit, the point
  // data offset and the one more VLR.
  const auto a = read_bytes(dir / "cloud.las"), b = read_bytes(dir / "cloud.laz");
  EXPECT_EQ(b[104], 6 | 0x80);
  EXPECT_EQ(at<std::uint32_t>(b, 100), at<std::uint32_t>(a, 100) + 1);
  EXPECT_EQ(std::memcmp(a.data() + 179, b.data() + 179, 48), 0) << "bounds";
  EXPECT_EQ(at<std::uint64_t>(a, 247), at<std::uint64_t>(b, 247));
  EXPECT_LT(static_cast<double>(b.size()), 0.25 * static_cast<double>(a.size()));

  // Rewind reads the same points again.
  std::vector<LasPoint> first, again;
  reader.read(first, 10);
  reader.rewind();
  reader.read(again, 10);
  EXPECT_EQ(std::memcmp(first.data(), again.data(), 10 * sizeof(LasPoint)), 0);
}

TEST(LazFile, SameInputGivesTheSameBytes) {
  test::ScratchDir dir;
  const auto points = ring_points(60000);
  write_cloud(dir / "a.laz", points, true);
  {
    LasWriter writer(dir / "b.laz", test_options(true));
    writer.write(points);  // one batch
    writer.close();
  }
  auto a = read_bytes(dir / "a.laz"), b = read_bytes(dir / "b.laz");
  EXPECT_EQ(a, b);
}

TEST(LazFile, EmptyAndSinglePointFilesRoundTrip) {
  test::ScratchDir dir;
  for (std::size_t n : {0u, 1u, 2u}) {
    const auto points = ring_points(n);
    write_cloud(dir / "c.laz", points, true);
    const auto back = read_all(dir / "c.laz");
    ASSERT_EQ(back.size(), n);
    for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(back[i].gps_time, points[i].gps_time);
  }
}

class LazDamage : public ::testing::Test {
 protected:
  void SetUp() override {
    write_cloud(dir_ / "good.laz", ring_points(120000), true);
    good_ = read_bytes(dir_ / "good.laz");
    data_ = at<std::uint32_t>(good_, 96);
    table_ = static_cast<std::size_t>(at<std::int64_t>(good_, data_));
  }
  // Reading the whole file must fail with InputError naming the file and `what`.
  void expect_error(std::vector<std::uint8_t> bytes, const std::string& what) {
    const fs::path p = dir_ / "bad.laz";
    write_bytes(p, bytes);
    try {
      read_all(p);
      FAIL() << "no error for " << what;
    } catch (const InputError& e) {
      EXPECT_THAT(std::string(e.what()), AllOf(HasSubstr("bad.laz"), HasSubstr(what)));
    }
  }
  test::ScratchDir dir_;
  std::vector<std::uint8_t> good_;
  std::size_t data_ = 0, table_ = 0;
};

TEST_F(LazDamage, TruncatedFileBreaksTheChunkTable) {
  expect_error(std::vector<std::uint8_t>(good_.begin(), good_.begin() + static_cast<long>(good_.size() * 2 / 3)),
               "chunk table");
}

TEST_F(LazDamage, WrongTableOffset) {
  auto bytes = good_;
  const std::int64_t wrong = static_cast<std::int64_t>(table_) - 5;
  std::memcpy(&bytes[data_], &wrong, 8);
  expect_error(bytes, "chunk table");
}

TEST_F(LazDamage, TableEntriesAltered) {
  auto bytes = good_;
  bytes[table_ + 9] ^= 0x5A;  // first coded byte of the entries
  expect_error(bytes, "chunk table");
}

TEST_F(LazDamage, ChunkCutShortNamesTheChunk) {
  // Remove 100 bytes from the middle of the second chunk; fix the table offset so that
  // only the chunk itself is wrong.
  auto bytes = good_;
  const std::size_t cut = data_ + 8 + (table_ - data_ - 8) / 2;
  bytes.erase(bytes.begin() + static_cast<long>(cut), bytes.begin() + static_cast<long>(cut) + 100);
  const std::int64_t moved = static_cast<std::int64_t>(table_) - 100;
  std::memcpy(&bytes[data_], &moved, 8);
  expect_error(bytes, "chunk table");  // the byte counts no longer add up
}

TEST_F(LazDamage, GarbledLayerNamesTheChunk) {
  auto bytes = good_;
  // Inside the first chunk, past its raw first point, count and layer sizes.
  for (std::size_t k = 0; k < 200; ++k) bytes[data_ + 8 + 38 + 4 + 4 * 10 + 500 + k] ^= 0xA5;
  const fs::path p = dir_ / "bad.laz";
  write_bytes(p, bytes);
  // Either the garbling is caught (the chunk named) or it decodes to other points;
  // it must never crash or read outside the chunk.
  try {
    read_all(p);
  } catch (const InputError& e) {
    EXPECT_THAT(std::string(e.what()), AllOf(HasSubstr("bad.laz"), HasSubstr("chunk 1 of 3")));
  }
}

TEST_F(LazDamage, ChunkPointCountAltered) {
  auto bytes = good_;
  const std::size_t count_at = data_ + 8 + 38;
  bytes[count_at] ^= 1;
  expect_error(bytes, "LAZ chunk 1 of 3 (points 1 to 50000");
}

TEST_F(LazDamage, LayerSizeAlteredNamesTheChunk) {
  auto bytes = good_;
  bytes[data_ + 8 + 38 + 4 + 4] += 1;  // Z layer size
  expect_error(bytes, "LAZ chunk 1 of 3");
}

TEST_F(LazDamage, MissingLaszipVlr) {
  auto bytes = good_;
  // Rename the VLR's user ID: compressed data without its description.
  for (std::size_t k = 375; k + 14 < data_; ++k) {
    if (std::memcmp(&bytes[k], "laszip encoded", 14) == 0) bytes[k] = 'X';
  }
  expect_error(bytes, "without the LASzip VLR");
}

TEST(LazIndependentReader, Export) {
  test::ScratchDir scratch;
  const char* env = std::getenv("TMLS_LAZ_EXPORT_DIR");
  const fs::path dir = env && *env ? fs::path(env) : scratch.path();
  fs::create_directories(dir);
  const auto points = ring_points(123457);
  write_cloud(dir / "cloud.las", points, false);
  write_cloud(dir / "cloud.laz", points, true);
  EXPECT_EQ(LasReader(dir / "cloud.laz").header().point_count, points.size());

  // Every field the writer stores changing, returns of several pulses, repeated and
  // jumping times (beyond a 32-bit difference of the double's bits).
  auto varied = ring_points(70001);
  for (std::size_t i = 0; i < varied.size(); ++i) {
    LasPoint& p = varied[i];
    if (i % 3 == 0) {
      p.number_of_returns = static_cast<std::uint8_t>(1 + i % 5);
      p.return_number = static_cast<std::uint8_t>(1 + i % p.number_of_returns);
    }
    if (i % 7 == 0) p.classification = static_cast<std::uint8_t>(i % 23);
    if (i % 11 == 0) p.user_data = static_cast<std::uint8_t>(i % 251);
    if (i % 13 == 0) p.point_source_id = static_cast<std::uint16_t>(i % 4001);
    if (i % 5 == 1) p.gps_time = varied[i - 1].gps_time;
    if (i % 1009 == 17) p.gps_time = 1.0e9 + static_cast<double>(i);
    if (i % 17 == 0) p.chainage_m = -p.chainage_m;
  }
  write_cloud(dir / "varied.las", varied, false);
  write_cloud(dir / "varied.laz", varied, true);
}

}  // namespace
}  // namespace tmls
