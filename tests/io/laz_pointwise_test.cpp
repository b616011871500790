// LAZ of point formats 0 to 5, LASzip's point-wise compressor (docs/formats.md#laz):
// chunks round trip record for record, LAZ files decode to exactly the records of the
// LAS of the same points (point-wise chunked and plain point-wise), files written by
// LAStools decode to the records of their LAS originals, and damage gives InputError
// naming the file and the chunk. With TMLS_LAZ_EXPORT_DIR set, the Export case leaves
// LAS/LAZ pairs of formats 1 and 3 for the independent decoder
// (tests/cli/io_lazperf_readback.sh, the npm package laz-perf).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "io_test_util.hpp"
#include "tmls/core/error.hpp"
#include "tmls/io/atomic_file.hpp"
#include "tmls/io/las.hpp"
#include "tmls/io/las_header.hpp"
#include "tmls/io/laz/laszip_vlr.hpp"
#include "tmls/io/laz/laz_point_reader.hpp"
#include "tmls/io/laz/laz_point_writer.hpp"
#include "tmls/io/laz/pointwise_chunk.hpp"

namespace tmls {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using test::at;
using test::read_all;
using test::read_bytes;
using test::write_bytes;

const fs::path kLazPerfData = fs::path(TMLS_TEST_DATA_DIR) / "laz-perf";

template <typename T>
void put(std::uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof v);
}

std::size_t record_length(unsigned format, std::size_t extra) { return las_point_format_length(format) + extra; }

// Records of point format 0-5 (R15 tables 7 to 12) with `extra` extra bytes: a scanner
// turning in a tunnel, with every field changing now and then: returns of several
// pulses, classification, scan direction and edge bits, user data, point source, the
// GPS time repeated, interleaved with a second flight line 2e8 s away (a time
// sequence switch) and jumping; colours partly grey; wave packets mostly one after the
// other, now and then repeated, moved or far away. `awkward` adds records whose
// bytes are all random (returns 0-7, any coordinate jump, NaN times).
std::vector<std::uint8_t> legacy_records(unsigned format, std::size_t extra, std::size_t n, bool awkward,
                                         unsigned seed = 7) {
  const std::size_t rl = record_length(format, extra);
  const bool has_time = format == 1 || format >= 3;
  const bool has_rgb = format == 2 || format == 3 || format == 5;
  const std::size_t rgb_at = format == 2 ? 20 : 28;
  const bool has_wave = format >= 4;
  const std::size_t wave_at = format == 4 ? 28 : 34;
  std::uint64_t wave_offset = 1u << 20;
  std::uint32_t packet_size = 240;
  std::mt19937 rng(seed);
  std::vector<std::uint8_t> out(n * rl);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint8_t* r = &out[i * rl];
    const double a = 2 * M_PI * static_cast<double>(i % 1000) / 1000.0;
    put<std::int32_t>(r + 0, static_cast<std::int32_t>(27000 * std::cos(a)) + static_cast<std::int32_t>(i / 1000) * 50);
    put<std::int32_t>(r + 4, 2000000 + static_cast<std::int32_t>(i / 1000) * 3 + static_cast<std::int32_t>(rng() % 3));
    put<std::int32_t>(r + 8, static_cast<std::int32_t>(27000 * std::sin(a)) + static_cast<std::int32_t>(rng() % 5));
    put<std::uint16_t>(r + 12, static_cast<std::uint16_t>(1500 + 400 * std::sin(3 * a) + rng() % 9));
    unsigned returns = 1, number = 1;
    if (i % 3 == 0) {
      returns = 1 + i % 5;
      number = 1 + (i / 3) % returns;
    }
    const unsigned direction = (i / 500) % 2, edge = i % 1000 == 999 ? 1 : 0;
    r[14] = static_cast<std::uint8_t>(number | (returns << 3) | (direction << 6) | (edge << 7));
    r[15] = static_cast<std::uint8_t>(i % 7 == 0 ? i % 23 : 2);
    r[16] = static_cast<std::uint8_t>(static_cast<std::int8_t>(static_cast<int>(i % 1000) * 180 / 1000 - 90));
    r[17] = static_cast<std::uint8_t>(i % 11 == 0 ? i % 251 : 0);
    put<std::uint16_t>(r + 18, static_cast<std::uint16_t>(i / 20000 + (i % 13 == 0 ? 7 : 0)));
    if (has_time) {
      double t = 3.5e5 + 1e-5 * static_cast<double>(i);
      if (i % 5 == 1) t = 3.5e5 + 1e-5 * static_cast<double>(i - 1);
      if ((i / 3000) % 4 == 1 && i % 2 == 1) t += 2e8;
      if (i % 1009 == 17) t = 1e9 + static_cast<double>(i);
      put<double>(r + 20, t);
    }
    if (has_rgb) {
      const auto red = static_cast<std::uint16_t>(256 * (i % 200) + i % 7);
      const bool grey = (i / 100) % 3 == 0;
      put<std::uint16_t>(r + rgb_at, red);
      put<std::uint16_t>(r + rgb_at + 2, grey ? red : static_cast<std::uint16_t>(red + 300 * (i % 3)));
      put<std::uint16_t>(r + rgb_at + 4, grey ? red : static_cast<std::uint16_t>(red ^ 0x0F0F));
    }
    if (has_wave) {
      r[wave_at] = static_cast<std::uint8_t>(i % 50 == 0 ? 2 : 1);  // descriptor index
      if (i % 7 == 3) {
        // the same packet (a second return read from it)
      } else if (i % 101 == 50) {
        wave_offset += 1000 + i % 17;  // a gap
      } else if (i % 3001 == 1000) {
        wave_offset += std::uint64_t{1} << 36;  // beyond a 32-bit step
      } else {
        wave_offset += packet_size;
      }
      if (i % 211 == 0) packet_size = 240 + static_cast<std::uint32_t>(i % 5) * 16;
      put<std::uint64_t>(r + wave_at + 1, wave_offset);
      put<std::uint32_t>(r + wave_at + 9, packet_size);
      put<float>(r + wave_at + 13, 1000.0f + static_cast<float>(i % 37));  // return point, ps
      put<float>(r + wave_at + 17, static_cast<float>(1e-6 * std::cos(a)));  // X(t), Y(t), Z(t)
      put<float>(r + wave_at + 21, static_cast<float>(-1e-6 * std::sin(a)));
      put<float>(r + wave_at + 25, 3e-7f);
    }
    for (std::size_t k = 0; k < extra; ++k) r[rl - extra + k] = static_cast<std::uint8_t>(k % 2 == 0 ? i / (k + 1) : 42);
    if (awkward && i % 97 == 5) {
      for (std::size_t k = 0; k < rl; ++k) r[k] = static_cast<std::uint8_t>(rng());
    }
    if (awkward && has_time && i % 401 == 9) put<double>(r + 20, std::numeric_limits<double>::quiet_NaN());
  }
  return out;
}

std::vector<std::uint8_t> encode_chunk(const laz::LaszipVlr& vlr, const std::vector<std::uint8_t>& records,
                                       std::size_t n) {
  laz::PointWiseChunkEncoder enc(vlr);
  for (std::size_t i = 0; i < n; ++i) enc.add(&records[i * vlr.record_length()]);
  std::vector<std::uint8_t> chunk;
  enc.finish(chunk);
  return chunk;
}

std::vector<std::uint8_t> decode_chunk(const laz::LaszipVlr& vlr, const std::vector<std::uint8_t>& chunk,
                                       std::size_t n) {
  laz::PointWiseChunkDecoder dec(vlr);
  dec.start(chunk, n);
  std::vector<std::uint8_t> out(n * vlr.record_length());
  for (std::size_t i = 0; i < n; ++i) dec.next(&out[i * vlr.record_length()]);
  dec.check_end();
  return out;
}

TEST(LazPointWiseChunk, EveryFormatRoundTripsRecordForRecord) {
  for (unsigned format : {0u, 1u, 2u, 3u, 4u, 5u}) {
    for (std::size_t extra : {0u, 5u}) {
      for (const bool awkward : {false, true}) {
        SCOPED_TRACE(testing::Message() << "format " << format << ", " << extra << " extra bytes"
                                        << (awkward ? ", awkward" : ""));
        const laz::LaszipVlr vlr = laz::LaszipVlr::for_format(format, static_cast<std::uint16_t>(extra));
        const std::size_t rl = record_length(format, extra), n = 20000;
        ASSERT_EQ(vlr.record_length(), rl);
        const auto records = legacy_records(format, extra, n, awkward);
        const auto chunk = encode_chunk(vlr, records, n);
        const auto back = decode_chunk(vlr, chunk, n);
        for (std::size_t i = 0; i < n; ++i) {
          ASSERT_EQ(std::memcmp(&back[i * rl], &records[i * rl], rl), 0) << "record " << i;
        }
        if (!awkward) {
          EXPECT_LT(chunk.size(), records.size() / 3) << "a regular scan compresses";
        }
      }
    }
  }
}

TEST(LazPointWiseChunk, SingleAndTwoPointChunksRoundTrip) {
  const laz::LaszipVlr vlr = laz::LaszipVlr::for_format(3, 2);
  const std::size_t rl = vlr.record_length();
  const auto records = legacy_records(3, 2, 2, true);
  for (std::size_t n : {1u, 2u}) {
    const auto chunk = encode_chunk(vlr, records, n);
    EXPECT_EQ(decode_chunk(vlr, chunk, n), std::vector<std::uint8_t>(records.begin(), records.begin() + static_cast<long>(n * rl)));
  }
}

TEST(LazPointWiseChunk, DamageIsReportedNotReadPast) {
  const laz::LaszipVlr vlr = laz::LaszipVlr::for_format(1, 0);
  const std::size_t n = 5000, rl = vlr.record_length();
  const auto chunk = encode_chunk(vlr, legacy_records(1, 0, n, false), n);
  laz::PointWiseChunkDecoder dec(vlr);
  EXPECT_THROW(dec.start(std::span(chunk).first(rl - 1), n), std::invalid_argument);
  // Cut to half: decoding runs past the end, which check_end reports.
  const std::vector<std::uint8_t> half(chunk.begin(), chunk.begin() + static_cast<long>(chunk.size() / 2));
  dec.start(half, n);
  std::vector<std::uint8_t> out(rl);
  for (std::size_t i = 0; i < n; ++i) dec.next(out.data());
  EXPECT_THROW(dec.check_end(), std::invalid_argument);
  // Bytes to spare: an intact stream is used up exactly, so these are damage too.
  std::vector<std::uint8_t> longer = chunk;
  longer.insert(longer.end(), {0, 0, 0});
  dec.start(longer, n);
  for (std::size_t i = 0; i < n; ++i) dec.next(out.data());
  EXPECT_THROW(dec.check_end(), std::invalid_argument);
  dec.start(chunk, n);
  for (std::size_t i = 0; i < n; ++i) dec.next(out.data());
  EXPECT_NO_THROW(dec.check_end());
}

// LASzip 1.x's items: every format, each item of version 1 (and mixed with version 2,
// which the chunk allows item by item).
TEST(LazPointWiseChunk, Version1ItemsRoundTripRecordForRecord) {
  for (unsigned format : {0u, 1u, 2u, 3u, 5u}) {
    for (const bool all : {true, false}) {
      SCOPED_TRACE(testing::Message() << "format " << format << (all ? ", all version 1" : ", POINT10 v1 only"));
      const std::size_t extra = format == 3 ? 4 : 0;
      laz::LaszipVlr vlr = laz::LaszipVlr::for_format(format, static_cast<std::uint16_t>(extra));
      for (auto& item : vlr.items) {
        if (item.type != laz::ItemType::kWavepacket13 && (all || item.type == laz::ItemType::kPoint10)) item.version = 1;
      }
      const std::size_t rl = vlr.record_length(), n = 12000;
      const auto records = legacy_records(format, extra, n, !all);
      const auto chunk = encode_chunk(vlr, records, n);
      const auto back = decode_chunk(vlr, chunk, n);
      for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(std::memcmp(&back[i * rl], &records[i * rl], rl), 0) << "record " << i;
      if (all) {
        EXPECT_LT(chunk.size(), records.size() / 2) << "a regular scan compresses";
      }
    }
  }
}

TEST(LazPointWiseChunk, ItemsOfOtherVersionsOrOutOfOrderAreRefused) {
  laz::LaszipVlr v3 = laz::LaszipVlr::for_format(1, 0);
  v3.items[0].version = 3;
  EXPECT_THROW(laz::PointWiseChunkDecoder{v3}, std::invalid_argument);
  laz::LaszipVlr swapped = laz::LaszipVlr::for_format(1, 0);
  std::swap(swapped.items[0], swapped.items[1]);
  EXPECT_THROW(laz::PointWiseChunkDecoder{swapped}, std::invalid_argument);
  // WAVEPACKET13 exists in version 1 only, and follows GPSTIME11 or RGB12.
  laz::LaszipVlr wave = laz::LaszipVlr::for_format(4, 0);
  EXPECT_NO_THROW(laz::PointWiseChunkDecoder{wave});
  wave.items[2].version = 2;
  EXPECT_THROW(laz::PointWiseChunkDecoder{wave}, std::invalid_argument);
  laz::LaszipVlr wave_first = laz::LaszipVlr::for_format(0, 0);
  wave_first.items.push_back({laz::ItemType::kWavepacket13, 29, 1});
  EXPECT_THROW(laz::PointWiseChunkDecoder{wave_first}, std::invalid_argument);
}

// --- files ----------------------------------------------------------------------

// A LAS 1.2 file of point format 0-3 holding `records`, and its LAZ: the same header
// but for the format byte's bit 7 and the offset to point data, one more VLR (the
// LASzip VLR, point-wise chunked), the point data compressed by LazPointWriter.
void write_legacy_pair(const fs::path& las, const fs::path& laz, unsigned format, std::size_t extra,
                       const std::vector<std::uint8_t>& records, std::uint32_t chunk_size = laz::kDefaultChunkSize) {
  const std::size_t rl = record_length(format, extra);
  LasHeader h;
  h.version_minor = 2;
  h.header_size = h.offset_to_point_data = las_hdr::kSize12;
  h.system_identifier = "TMLS test";
  h.generating_software = "laz_pointwise_test";
  h.point_format = static_cast<std::uint8_t>(format);
  h.point_record_length = static_cast<std::uint16_t>(rl);
  h.point_count = records.size() / rl;
  h.points_by_return[0] = h.point_count;
  h.scale = Vec3::Constant(0.001);
  h.offset = Vec3(500000, 4400000, 0);
  {
    AtomicFile out(las);
    const auto head = h.serialize();
    out.write(head.data(), head.size());
    out.write(records.data(), records.size());
    out.commit();
  }
  laz::LaszipVlr vlr = laz::LaszipVlr::for_format(format, static_cast<std::uint16_t>(extra));
  vlr.chunk_size = chunk_size;
  std::vector<std::uint8_t> vlr_bytes;
  LasRecord::make(laz::kLaszipUserId, laz::kLaszipRecordId, "LASzip point-wise chunks", vlr.serialize())
      .serialize(vlr_bytes);
  h.compressed = true;
  h.vlr_count = 1;
  h.offset_to_point_data = static_cast<std::uint32_t>(las_hdr::kSize12 + vlr_bytes.size());
  AtomicFile out(laz);
  const auto head = h.serialize();
  out.write(head.data(), head.size());
  out.write(vlr_bytes.data(), vlr_bytes.size());
  laz::LazPointWriter points(out, vlr);
  // Uneven batches: the chunks must not depend on them.
  for (std::size_t at = 0, batch = 1; at < h.point_count; at += batch, batch = batch * 7 % 9973 + 1) {
    points.write(&records[at * rl], std::min<std::size_t>(batch, h.point_count - at));
  }
  points.finish();
  out.commit();
}

// Every raw record of a LAZ file, through the LAS reader's header and LazPointReader.
std::vector<std::uint8_t> laz_records(const fs::path& path) {
  const auto bytes = read_bytes(path);
  const LasReader reader(path);  // validates the header and the VLRs
  const LasHeaderInfo& h = reader.header();
  // The LASzip VLR: the first VLR of that user and record ID.
  std::size_t pos = h.header_size;
  for (std::uint32_t k = 0; k < h.vlr_count; ++k) {
    const auto rec = LasRecordHeader::parse(std::span(bytes).subspan(pos, las_vlr::kHeaderSize), false);
    if (rec.is(laz::kLaszipUserId, laz::kLaszipRecordId)) break;
    pos += las_vlr::kHeaderSize + rec.length;
  }
  const auto rec = LasRecordHeader::parse(std::span(bytes).subspan(pos, las_vlr::kHeaderSize), false);
  const laz::LaszipVlr vlr = laz::LaszipVlr::parse(std::span(bytes).subspan(pos + las_vlr::kHeaderSize, rec.length));
  laz::LazPointReader points(path, vlr,
                             {h.point_count, h.point_record_length, h.offset_to_point_data,
                              h.point_data_end(bytes.size()), h.point_format});
  std::vector<std::uint8_t> out(h.point_count * h.point_record_length);
  // Uneven reads across the chunk boundaries.
  for (std::size_t at = 0, n = 3; at < h.point_count; at += n, n = n * 5 % 7919 + 1) {
    n = std::min<std::size_t>(n, h.point_count - at);
    points.read(&out[at * h.point_record_length], n);
  }
  return out;
}

// The records of an uncompressed LAS file.
std::vector<std::uint8_t> las_records(const fs::path& path) {
  const auto bytes = read_bytes(path);
  const auto offset = at<std::uint32_t>(bytes, las_hdr::kOffsetToPoints);
  const auto rl = at<std::uint16_t>(bytes, las_hdr::kRecordLength);
  const auto n = at<std::uint32_t>(bytes, las_hdr::kLegacyCount);
  return std::vector<std::uint8_t>(bytes.begin() + offset, bytes.begin() + offset + static_cast<long>(n) * rl);
}


void expect_same_records(const std::vector<std::uint8_t>& got, const std::vector<std::uint8_t>& want, std::size_t rl) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size() / rl; ++i) {
    ASSERT_EQ(std::memcmp(&got[i * rl], &want[i * rl], rl), 0) << "record " << i;
  }
}

TEST(LazPointWiseFile, DecodesToTheRecordsOfTheLas) {
  test::ScratchDir dir;
  for (unsigned format : {0u, 1u, 2u, 3u, 4u, 5u}) {
    SCOPED_TRACE(testing::Message() << "format " << format);
    const std::size_t extra = format == 3 || format == 5 ? 3 : 0;
    // Two chunks of 50000 and a part; the wave packet formats in chunks of 10000.
    const bool wave = format >= 4;
    const auto records = legacy_records(format, extra, wave ? 30001 : 120001, true);
    write_legacy_pair(dir / "a.las", dir / "a.laz", format, extra, records, wave ? 10000 : laz::kDefaultChunkSize);
    expect_same_records(laz_records(dir / "a.laz"), records, record_length(format, extra));
    EXPECT_EQ(las_records(dir / "a.las"), records);

    // Through LasReader, as every scan reader takes it.
    const auto las = read_all(dir / "a.las"), laz = read_all(dir / "a.laz");
    ASSERT_EQ(laz.size(), las.size());
    for (std::size_t i = 0; i < las.size(); ++i) {
      ASSERT_EQ(std::memcmp(&las[i], &laz[i], offsetof(LasPoint, chainage_m)), 0) << "point " << i;
    }
    const auto bytes = read_bytes(dir / "a.laz");
    EXPECT_EQ(bytes[las_hdr::kFormat], format | 0x80);
    if (format == 1) {
      EXPECT_LT(bytes.size(), read_bytes(dir / "a.las").size() / 3);
    }
  }
}

TEST(LazPointWiseFile, SameInputGivesTheSameBytes) {
  test::ScratchDir dir;
  const auto records = legacy_records(3, 0, 60000, false);
  write_legacy_pair(dir / "a.las", dir / "a.laz", 3, 0, records);
  write_legacy_pair(dir / "b.las", dir / "b.laz", 3, 0, records);
  EXPECT_EQ(read_bytes(dir / "a.laz"), read_bytes(dir / "b.laz"));
}

TEST(LazPointWiseFile, PlainPointWiseCompressorIsOneChunkWithoutTable) {
  // A one-chunk point-wise chunked file made into compressor 1: the chunk table offset
  // and the table dropped, the chunk left as the whole point data.
  test::ScratchDir dir;
  const auto records = legacy_records(1, 2, 3000, true);
  write_legacy_pair(dir / "a.las", dir / "a.laz", 1, 2, records);
  auto bytes = read_bytes(dir / "a.laz");
  const std::size_t data = at<std::uint32_t>(bytes, las_hdr::kOffsetToPoints);
  const auto table = static_cast<std::size_t>(at<std::int64_t>(bytes, data));
  const std::size_t vlr_payload = las_hdr::kSize12 + las_vlr::kHeaderSize;
  ASSERT_EQ(at<std::uint16_t>(bytes, vlr_payload), 2);  // compressor: point-wise chunked
  bytes[vlr_payload] = 1;
  std::vector<std::uint8_t> plain(bytes.begin(), bytes.begin() + static_cast<long>(data));
  plain.insert(plain.end(), bytes.begin() + static_cast<long>(data + 8), bytes.begin() + static_cast<long>(table));
  write_bytes(dir / "plain.laz", plain);
  expect_same_records(laz_records(dir / "plain.laz"), records, record_length(1, 2));
}

// Files that LAStools wrote and laz-perf keeps in its tests (tests/data/README.md):
// format 1 with interleaved time sequences, format 3 with 27 extra bytes. Our reader
// decodes them to the records of their LAS originals; tests/cli/io_lazperf_readback.sh
// checks that laz-perf does too.
TEST(LazPointWiseFile, FilesFromLastoolsDecodeToTheirLasOriginals) {
  for (const char* name : {"1815", "extrabytes"}) {
    SCOPED_TRACE(name);
    const fs::path laz = kLazPerfData / (std::string(name) + ".laz"), las = kLazPerfData / (std::string(name) + ".las");
    const LasReader reader(laz);
    EXPECT_EQ(reader.header().point_format, std::string(name) == "1815" ? 1 : 3);
    const auto want = las_records(las);
    ASSERT_FALSE(want.empty());
    expect_same_records(laz_records(laz), want, reader.header().point_record_length);
    const auto a = read_all(las), b = read_all(laz);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(std::memcmp(&a[i], &b[i], offsetof(LasPoint, chainage_m)), 0) << "point " << i;
    }
  }
}

class LazPointWiseDamage : public ::testing::Test {
 protected:
  void SetUp() override {
    write_legacy_pair(dir_ / "good.las", dir_ / "good.laz", 3, 0, legacy_records(3, 0, 120000, false));
    good_ = read_bytes(dir_ / "good.laz");
    data_ = at<std::uint32_t>(good_, las_hdr::kOffsetToPoints);
  }
  void expect_error(const std::vector<std::uint8_t>& bytes, const std::string& what) {
    write_bytes(dir_ / "bad.laz", bytes);
    try {
      read_all(dir_ / "bad.laz");
      FAIL() << "no error for " << what;
    } catch (const InputError& e) {
      EXPECT_THAT(std::string(e.what()), AllOf(HasSubstr("bad.laz"), HasSubstr(what)));
    }
  }
  test::ScratchDir dir_;
  std::vector<std::uint8_t> good_;
  std::size_t data_ = 0;
};

TEST_F(LazPointWiseDamage, TruncatedFileBreaksTheChunkTable) {
  expect_error(std::vector<std::uint8_t>(good_.begin(), good_.begin() + static_cast<long>(good_.size() / 2)),
               "chunk table");
}

TEST_F(LazPointWiseDamage, GarbledStreamNamesTheChunk) {
  // 300 bytes flipped inside the first chunk's stream: it still decodes, to other
  // points, but no longer ends where the chunk does.
  auto bytes = good_;
  for (std::size_t k = 0; k < 300; ++k) bytes[data_ + 8 + 34 + 1000 + k] ^= 0x5A;
  expect_error(bytes, "LAZ chunk 1 of 3 (points 1 to 50000) is damaged");
}

TEST_F(LazPointWiseDamage, OverwrittenChunkNamesTheChunk) {
  // Two thirds of the first chunk overwritten with 0xFF: the range decoder then
  // needs more bytes than the chunk holds.
  auto bytes = good_;
  const std::size_t table = static_cast<std::size_t>(at<std::int64_t>(bytes, data_));
  const std::size_t chunk_bytes = (table - data_ - 8) / 3;
  for (std::size_t k = chunk_bytes / 3; k < chunk_bytes; ++k) bytes[data_ + 8 + k] = 0xFF;
  expect_error(bytes, "LAZ chunk 1 of 3 (points 1 to 50000) is damaged");
}

TEST_F(LazPointWiseDamage, ItemsOfAnotherCompressorAreRefused) {
  // The VLR's first item POINT10 (type 6) made POINT14 (10).
  auto bytes = good_;
  const std::size_t items = las_hdr::kSize12 + las_vlr::kHeaderSize + 34;
  ASSERT_EQ(at<std::uint16_t>(bytes, items), 6);
  bytes[items] = 10;
  expect_error(bytes, "POINT14 in a point-wise chunk is not supported");
}

TEST(LazPointWiseFile, ItemsThatDoNotFitThePointFormatAreRefused) {
  // A format 6 LAZ (POINT14, layered) whose header says format 1: the 38-byte records
  // would be format 1 with 10 extra bytes, but the items are those of format 6.
  test::ScratchDir dir;
  LasWriterOptions options;
  options.laz = true;
  options.chainage_extra_bytes = true;
  {
    LasWriter writer(dir / "six.laz", options);
    writer.write(LasPoint{});
    writer.close();
  }
  auto bytes = read_bytes(dir / "six.laz");
  bytes[las_hdr::kFormat] = 0x80 | 1;
  write_bytes(dir / "bad.laz", bytes);
  EXPECT_INPUT_ERROR(LasReader(dir / "bad.laz"), "bad.laz", "first item POINT14 does not fit point format 1");
}

TEST(LazIndependentReader, ExportPointWise) {
  test::ScratchDir scratch;
  const char* env = std::getenv("TMLS_LAZ_EXPORT_DIR");
  const fs::path dir = env && *env ? fs::path(env) : scratch.path();
  fs::create_directories(dir);
  write_legacy_pair(dir / "format1.las", dir / "format1.laz", 1, 0, legacy_records(1, 0, 123457, true));
  write_legacy_pair(dir / "format3.las", dir / "format3.laz", 3, 4, legacy_records(3, 4, 70001, true, 11));
  // Small chunks: many chunks and a one-point last chunk.
  write_legacy_pair(dir / "format3-small-chunks.las", dir / "format3-small-chunks.laz", 3, 0,
                    legacy_records(3, 0, 10001, false, 13), 1000);
  EXPECT_EQ(LasReader(dir / "format3.laz").header().point_count, 70001u);
}

}  // namespace
}  // namespace tmls
