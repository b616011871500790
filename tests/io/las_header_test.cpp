#include "tmls/io/las_header.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "io_test_util.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/las.hpp"

namespace tmls {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;

using test::at;

LasHeader full_header() {
  LasHeader h;
  h.file_source_id = 4711;
  h.global_encoding = kLasWkt | kLasAdjustedStandardGpsTime;
  for (std::size_t k = 0; k < h.project_guid.size(); ++k) h.project_guid[k] = static_cast<std::uint8_t>(0xA0 + k);
  h.system_identifier = "profile scanner";
  h.generating_software = "TMLS header test";
  h.creation_day = 350;
  h.creation_year = 2026;
  h.offset_to_point_data = 375 + 54 + 10;
  h.vlr_count = 1;
  h.point_format = 7;
  h.point_record_length = 44;
  h.point_count = 5'000'000'123ull;  // beyond 32 bits
  for (std::size_t k = 0; k < 15; ++k) h.points_by_return[k] = 1000 * (k + 1);
  h.scale = Vec3(0.001, 0.0001, 0.00025);
  h.offset = Vec3(500000.0, 4400000.0, -100.0);
  h.min = Vec3(500001.5, 4400002.5, -3.25);
  h.max = Vec3(500101.5, 4400302.5, 12.75);
  h.waveform_start = 0;
  h.evlr_start = 123456789012ull;
  h.evlr_count = 2;
  return h;
}

void expect_same(const LasHeader& a, const LasHeader& b) {
  EXPECT_EQ(a.file_source_id, b.file_source_id);
  EXPECT_EQ(a.global_encoding, b.global_encoding);
  EXPECT_EQ(a.project_guid, b.project_guid);
  EXPECT_EQ(a.version_major, b.version_major);
  EXPECT_EQ(a.version_minor, b.version_minor);
  EXPECT_EQ(a.system_identifier, b.system_identifier);
  EXPECT_EQ(a.generating_software, b.generating_software);
  EXPECT_EQ(a.creation_day, b.creation_day);
  EXPECT_EQ(a.creation_year, b.creation_year);
  EXPECT_EQ(a.header_size, b.header_size);
  EXPECT_EQ(a.offset_to_point_data, b.offset_to_point_data);
  EXPECT_EQ(a.vlr_count, b.vlr_count);
  EXPECT_EQ(a.point_format, b.point_format);
  EXPECT_EQ(a.compressed, b.compressed);
  EXPECT_EQ(a.point_record_length, b.point_record_length);
  EXPECT_EQ(a.point_count, b.point_count);
  EXPECT_EQ(a.points_by_return, b.points_by_return);
  EXPECT_EQ(a.scale, b.scale);
  EXPECT_EQ(a.offset, b.offset);
  EXPECT_EQ(a.min, b.min);
  EXPECT_EQ(a.max, b.max);
  EXPECT_EQ(a.waveform_start, b.waveform_start);
  EXPECT_EQ(a.evlr_start, b.evlr_start);
  EXPECT_EQ(a.evlr_count, b.evlr_count);
}

TEST(LasHeader, RoundTrip14EveryField) {
  const LasHeader h = full_header();
  const auto bytes = h.serialize();
  ASSERT_EQ(bytes.size(), 375u);
  // A few fields at their R15 table 3 offsets, so that parse and serialize cannot
  // agree on a wrong layout.
  EXPECT_EQ(std::memcmp(bytes.data(), "LASF", 4), 0);
  EXPECT_EQ(at<std::uint16_t>(bytes, 4), 4711);
  EXPECT_EQ(at<std::uint16_t>(bytes, 6), 0x11);
  EXPECT_EQ(bytes[8], 0xA0);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(bytes.data() + 26)), "profile scanner");
  EXPECT_EQ(at<std::uint16_t>(bytes, 90), 350);
  EXPECT_EQ(at<std::uint32_t>(bytes, 96), 375u + 54 + 10);
  EXPECT_EQ(bytes[104], 7);
  EXPECT_EQ(at<std::uint16_t>(bytes, 105), 44);
  EXPECT_EQ(at<std::uint32_t>(bytes, 107), 0u);  // no legacy count for format 7
  EXPECT_EQ(at<double>(bytes, 139), 0.0001);     // y scale
  EXPECT_EQ(at<double>(bytes, 179), 500101.5);   // max x before min x
  EXPECT_EQ(at<double>(bytes, 187), 500001.5);
  EXPECT_EQ(at<std::uint64_t>(bytes, 235), 123456789012ull);
  EXPECT_EQ(at<std::uint32_t>(bytes, 243), 2u);
  EXPECT_EQ(at<std::uint64_t>(bytes, 247), 5'000'000'123ull);
  EXPECT_EQ(at<std::uint64_t>(bytes, 255 + 8 * 14), 15000u);

  const LasHeader back = LasHeader::parse(bytes, 1ull << 40, "h.las");
  expect_same(h, back);
  EXPECT_TRUE(back.adjusted_standard_gps_time());
  EXPECT_EQ(back.serialize(), bytes);
}

TEST(LasHeader, RoundTrip12LegacyCounts) {
  LasHeader h;
  h.version_minor = 2;
  h.header_size = 227;
  h.offset_to_point_data = 227;
  h.point_format = 1;
  h.point_record_length = 28;
  h.point_count = 77;
  h.points_by_return = {70, 7};
  const auto bytes = h.serialize();
  ASSERT_EQ(bytes.size(), 227u);
  EXPECT_EQ(at<std::uint32_t>(bytes, 107), 77u);
  EXPECT_EQ(at<std::uint32_t>(bytes, 111), 70u);
  EXPECT_EQ(at<std::uint32_t>(bytes, 115), 7u);
  const LasHeader back = LasHeader::parse(bytes, 227 + 77 * 28, "h.las");
  expect_same(h, back);
  EXPECT_NO_THROW(back.validate(227 + 77 * 28, "h.las"));
}

TEST(LasHeader, Legacy14CountsUsedWhen64BitCountIsZero) {
  LasHeader h;
  h.point_format = 1;
  h.point_record_length = 28;
  h.point_count = 12;
  auto bytes = h.serialize();
  std::memset(bytes.data() + las_hdr::kCount, 0, 8 * 16);  // an exporter that fills only the legacy fields
  EXPECT_EQ(LasHeader::parse(bytes, 375 + 12 * 28, "h.las").point_count, 12u);
}

TEST(LasHeader, CompressedBitRoundTrips) {
  LasHeader h;
  h.compressed = true;
  const auto bytes = h.serialize();
  EXPECT_EQ(bytes[104], 0x86);
  const LasHeader back = LasHeader::parse(bytes, 375, "z.laz");
  EXPECT_TRUE(back.compressed);
  EXPECT_EQ(back.point_format, 6);
  EXPECT_INPUT_ERROR(back.validate(375, "z.laz"), "z.laz", "compressed (LAZ)");
  EXPECT_NO_THROW(back.validate(375, "z.laz", true));
}

TEST(LasHeader, ValidateNamesTheField) {
  LasHeader h;
  EXPECT_NO_THROW(h.validate(375, "a.las"));
  LasHeader bad = h;
  bad.header_size = 300;
  EXPECT_INPUT_ERROR(bad.validate(1000, "a.las"), "a.las", "header size 300");
  bad = h;
  bad.offset_to_point_data = 2000;
  EXPECT_INPUT_ERROR(bad.validate(1000, "a.las"), "offset to point data 2000");
  bad = h;
  bad.point_record_length = 29;
  EXPECT_INPUT_ERROR(bad.validate(1000, "a.las"), "record length 29");
  bad = h;
  bad.scale.y() = 0.0;
  EXPECT_INPUT_ERROR(bad.validate(1000, "a.las"), "invalid scale 0", "for Y");
}

TEST(LasHeader, ParseRejectsShortOrForeignBytes) {
  const auto bytes = LasHeader().serialize();
  EXPECT_INPUT_ERROR(LasHeader::parse(std::span(bytes).first(300), 300, "s.las"), "s.las",
                     "shorter than a LAS 1.4 header (375 bytes)");
  EXPECT_INPUT_ERROR(LasHeader::parse(std::span(bytes).first(3), 3, "s.las"), "file of 3 bytes is too short to be LAS");
  EXPECT_INPUT_ERROR(LasHeader::parse(std::span(bytes).first(20), 20, "s.las"), "file of 20 bytes is too short to be LAS");
  auto foreign = bytes;
  std::memcpy(foreign.data(), "PK\x03\x04", 4);
  EXPECT_INPUT_ERROR(LasHeader::parse(foreign, 375, "s.las"), "signature is 'PK?" "?'");
}

TEST(LasHeader, WriterHeaderParsesAndReserializesByteForByte) {
  ScratchDir dir;
  const auto path = dir / "w.las";
  LasWriterOptions options;
  options.wkt = "LOCAL_CS[\"grid\"]";
  options.chainage_extra_bytes = true;
  options.adjusted_standard_gps_time = true;
  LasWriter writer(path, options);
  std::vector<LasPoint> points(3);
  for (int i = 0; i < 3; ++i) points[i].x = 10.0 * i, points[i].gps_time = i;
  writer.write(points);
  writer.close();
  std::ifstream in(path, std::ios::binary);
  std::vector<std::uint8_t> bytes(std::istreambuf_iterator<char>(in), {});
  const std::vector<std::uint8_t> head(bytes.begin(), bytes.begin() + 375);
  const LasHeader h = LasHeader::parse(head, bytes.size(), path.string());
  EXPECT_NO_THROW(h.validate(bytes.size(), path.string()));
  EXPECT_EQ(h.serialize(), head);
  EXPECT_EQ(h.point_count, 3u);
  EXPECT_EQ(h.global_encoding, kLasWkt | kLasAdjustedStandardGpsTime);
  EXPECT_EQ(h.point_data_end(bytes.size()), bytes.size());
  // The records after it, by their named offsets.
  const LasRecordHeader wkt = LasRecordHeader::parse(std::span(bytes).subspan(375), false);
  EXPECT_TRUE(wkt.is(kLasProjectionUserId, kLasWktRecordId));
  EXPECT_EQ(wkt.length, options.wkt.size() + 1);
  const LasRecordHeader eb =
      LasRecordHeader::parse(std::span(bytes).subspan(375 + las_vlr::kHeaderSize + wkt.length), false);
  EXPECT_TRUE(eb.is(kLasSpecUserId, kLasExtraBytesRecordId));
  const auto fields = LasExtraBytesField::parse(
      std::span(bytes).subspan(375 + 2 * las_vlr::kHeaderSize + wkt.length, eb.length), 30);
  ASSERT_EQ(fields.size(), 1u);
  EXPECT_EQ(fields[0].name, "chainage");
  EXPECT_EQ(fields[0].size, 8u);
  EXPECT_EQ(fields[0].record_offset, 30u);
}

TEST(LasRecordHeader, VlrAndEvlrRoundTrip) {
  LasRecordHeader v;
  v.user_id = "LASF_Projection";
  v.record_id = 2112;
  v.length = 321;
  v.description = "OGC WKT coordinate system";
  const auto vb = v.serialize();
  ASSERT_EQ(vb.size(), 54u);
  EXPECT_EQ(at<std::uint16_t>(vb, 18), 2112);
  EXPECT_EQ(at<std::uint16_t>(vb, 20), 321);
  const auto vback = LasRecordHeader::parse(vb, false);
  EXPECT_EQ(vback.user_id, v.user_id);
  EXPECT_EQ(vback.length, 321u);
  EXPECT_EQ(vback.description, v.description);

  LasRecordHeader e = v;
  e.extended = true;
  e.length = 1ull << 33;
  const auto eb = e.serialize();
  ASSERT_EQ(eb.size(), 60u);
  EXPECT_EQ(at<std::uint64_t>(eb, 20), 1ull << 33);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(eb.data() + 28)), v.description);
  const auto eback = LasRecordHeader::parse(eb, true);
  EXPECT_EQ(eback.length, 1ull << 33);
  EXPECT_EQ(eback.record_id, 2112);

  LasRecordHeader big = v;
  big.length = 70000;
  EXPECT_THROW(big.serialize(), std::invalid_argument);
}

TEST(LasExtraBytesField, OffsetsFollowTheDescriptors) {
  std::vector<std::uint8_t> payload = LasExtraBytesField::descriptor("a", 3, "uint16");
  auto second = LasExtraBytesField::descriptor("chainage", las_extra::kDouble, "m");
  payload.insert(payload.end(), second.begin(), second.end());
  const auto fields = LasExtraBytesField::parse(payload, 28);
  ASSERT_EQ(fields.size(), 2u);
  EXPECT_EQ(fields[0].size, 2u);
  EXPECT_EQ(fields[0].record_offset, 28u);
  EXPECT_EQ(fields[1].name, "chainage");
  EXPECT_EQ(fields[1].record_offset, 30u);
  EXPECT_EQ(las_point_format_length(10), 67u);
  EXPECT_EQ(las_point_format_length(11), 0u);
}

}  // namespace
}  // namespace tmls
