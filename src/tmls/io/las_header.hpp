#pragma once
// The ASPRS LAS public header block and the (extended) variable length record
// headers as types (LAS 1.4 R15 sections 2.4 to 2.6, tables 3, 4, 5 and 24), with
// the byte offsets of every field named. LasReader, LasWriter and the LAZ code build
// on these: parse(), validate() and serialize() are the only places that know the
// layout. Little-endian on disk; fields are copied with memcpy (unaligned).
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tmls/core/rotation.hpp"

namespace tmls {

// Public header block, R15 table 3: byte offsets of the fields.
namespace las_hdr {
constexpr std::size_t kSignature = 0, kFileSourceId = 4, kGlobalEncoding = 6, kProjectGuid = 8,
                      kVersionMajor = 24, kVersionMinor = 25, kSystemId = 26, kSoftware = 58, kDay = 90,
                      kYear = 92, kHeaderSize = 94, kOffsetToPoints = 96, kVlrCount = 100, kFormat = 104,
                      kRecordLength = 105, kLegacyCount = 107, kLegacyByReturn = 111, kScale = 131,
                      kOffset = 155, kMaxX = 179, kMinX = 187, kMaxY = 195, kMinY = 203, kMaxZ = 211,
                      kMinZ = 219, kWaveformStart = 227, kEvlrStart = 235, kEvlrCount = 243, kCount = 247,
                      kByReturn = 255;
constexpr std::size_t kSystemIdLength = 32, kSoftwareLength = 32, kGuidLength = 16;
// Header sizes of LAS 1.0-1.2, 1.3 and 1.4.
constexpr std::size_t kSize12 = 227, kSize13 = 235, kSize14 = 375;
}  // namespace las_hdr

// Global encoding bits (R15 table 4).
constexpr std::uint16_t kLasAdjustedStandardGpsTime = 1u << 0;  // else GPS week time
constexpr std::uint16_t kLasWaveformInternal = 1u << 1;
constexpr std::uint16_t kLasWaveformExternal = 1u << 2;
constexpr std::uint16_t kLasSyntheticReturns = 1u << 3;
constexpr std::uint16_t kLasWkt = 1u << 4;                      // CRS is WKT, not GeoTIFF keys

// Point data format byte: bit 7 (and the older bit 6) mark LASzip-compressed data.
constexpr std::uint8_t kLasCompressedBit = 0x80, kLasOldCompressedBit = 0x40, kLasFormatMask = 0x3F;

// Record length of point data record format 0-10 without extra bytes (R15 tables 7
// to 17); 0 for an unknown format.
std::size_t las_point_format_length(unsigned format);
// Byte offset of the GPS time in a point record of `format` (R15 tables 8 to 17): 20 in
// formats 1 and 3 to 5, 22 in 6 to 10; 0 when the format holds no GPS time (0 and 2).
std::size_t las_gps_time_offset(unsigned format);

// The public header block as read or to be written. Strings without their NUL
// padding; counts as 64-bit numbers whatever the version.
struct LasHeader {
  std::uint16_t file_source_id = 0;
  std::uint16_t global_encoding = 0;
  std::array<std::uint8_t, las_hdr::kGuidLength> project_guid{};
  std::uint8_t version_major = 1;
  std::uint8_t version_minor = 4;
  std::string system_identifier;
  std::string generating_software;
  std::uint16_t creation_day = 0;   // day of year, 1 = 1 January
  std::uint16_t creation_year = 0;
  std::uint16_t header_size = las_hdr::kSize14;
  std::uint32_t offset_to_point_data = las_hdr::kSize14;
  std::uint32_t vlr_count = 0;
  std::uint8_t point_format = 6;    // without the compression bits
  bool compressed = false;          // format byte bit 7 (or bit 6) set: LAZ
  std::uint16_t point_record_length = 30;
  std::uint64_t point_count = 0;
  std::array<std::uint64_t, 15> points_by_return{};
  Vec3 scale = Vec3::Constant(0.0001);
  Vec3 offset = Vec3::Zero();
  Vec3 min = Vec3::Zero();
  Vec3 max = Vec3::Zero();
  std::uint64_t waveform_start = 0;  // LAS 1.3+
  std::uint64_t evlr_start = 0;      // LAS 1.4
  std::uint32_t evlr_count = 0;      // LAS 1.4

  // Smallest header_size of a version: 227 (1.0-1.2), 235 (1.3), 375 (1.4).
  static std::size_t minimum_size(unsigned version_minor);

  // Reads the block at the start of `bytes` (the first up to 375 bytes of a file of
  // `file_size` bytes), LAS 1.0 to 1.4. Throws InputError naming `file` when the
  // signature, the version or the length of `bytes` is wrong; the fields are not
  // checked (validate). LAS 1.4 files with 64-bit counts of 0 and legacy counts set
  // use the legacy ones. LAS 1.0 and 1.1 reserve the global encoding: read as 0
  // (GPS week time).
  static LasHeader parse(std::span<const std::uint8_t> bytes, std::uint64_t file_size, const std::string& file);

  // Checks the fields against each other and the file size: header size for the
  // version, offset to point data within [header size, file size], format 0 to 10
  // (6 to 10 only in LAS 1.4), uncompressed (unless `allow_compressed`), the record
  // length, finite scale and offset. Throws InputError naming `file` and the field.
  void validate(std::uint64_t file_size, const std::string& file, bool allow_compressed = false) const;

  // Where the point records end: the EVLRs' start, the waveform data's start, or
  // the file end, whichever comes first after offset_to_point_data.
  std::uint64_t point_data_end(std::uint64_t file_size) const;

  // The header block, header_size bytes (bytes past the version's fields are zero).
  // Formats 0-5 get the legacy counts as well (when they fit 32 bits); formats 6-10
  // keep them 0, as R15 asks.
  std::vector<std::uint8_t> serialize() const;

  bool adjusted_standard_gps_time() const { return (global_encoding & kLasAdjustedStandardGpsTime) != 0; }
};

// The 54-byte header of a VLR (R15 table 5) and the 60-byte header of an EVLR
// (R15 table 6).
namespace las_vlr {
constexpr std::size_t kReserved = 0, kUserId = 2, kRecordId = 18, kLength = 20, kDescription = 22;
constexpr std::size_t kHeaderSize = 54;
constexpr std::size_t kUserIdLength = 16, kDescriptionLength = 32;
constexpr std::size_t kMaxPayload = 0xFFFF;
}  // namespace las_vlr
namespace las_evlr {
constexpr std::size_t kReserved = 0, kUserId = 2, kRecordId = 18, kLength = 20, kDescription = 28;
constexpr std::size_t kHeaderSize = 60;
}  // namespace las_evlr

// Known records.
constexpr std::uint16_t kLasWktRecordId = 2112;         // LASF_Projection: OGC coordinate system WKT
constexpr std::uint16_t kLasExtraBytesRecordId = 4;     // LASF_Spec
inline constexpr const char* kLasProjectionUserId = "LASF_Projection";
inline constexpr const char* kLasSpecUserId = "LASF_Spec";

// A VLR or EVLR header: which record, how long its payload is.
struct LasRecordHeader {
  std::string user_id;
  std::uint16_t record_id = 0;
  std::uint64_t length = 0;  // payload bytes after the header
  std::string description;
  bool extended = false;     // EVLR (60-byte header, 64-bit length)

  std::size_t header_size() const { return extended ? las_evlr::kHeaderSize : las_vlr::kHeaderSize; }
  bool is(const char* user, std::uint16_t id) const { return user_id == user && record_id == id; }

  // `bytes` holds at least header_size() bytes.
  static LasRecordHeader parse(std::span<const std::uint8_t> bytes, bool extended);
  std::vector<std::uint8_t> serialize() const;
};

// A whole (E)VLR; serialize() appends the header and the payload to `out`. Throws
// std::invalid_argument when a VLR's payload is over 65535 bytes.
struct LasRecord {
  LasRecordHeader header;
  std::vector<std::uint8_t> payload;

  static LasRecord make(const char* user_id, std::uint16_t record_id, const char* description,
                        std::vector<std::uint8_t> payload, bool extended = false);
  void serialize(std::vector<std::uint8_t>& out) const;
};

// One extra-bytes descriptor (R15 table 24, 192 bytes) and where its field lies in a
// point record.
namespace las_extra {
constexpr std::size_t kDataType = 2, kOptions = 3, kName = 4, kNoData = 40, kMin = 64, kMax = 88, kScale = 112,
                      kOffset = 136, kDescription = 160;
constexpr std::size_t kDescriptorSize = 192, kNameLength = 32, kDescriptionLength = 32;
constexpr std::uint8_t kDouble = 10;  // data type
}  // namespace las_extra

struct LasExtraBytesField {
  std::string name;
  std::uint8_t data_type = 0;
  std::uint8_t options = 0;
  std::string description;
  std::size_t size = 0;         // bytes in a record (0: unknown data type)
  std::size_t record_offset = 0;  // from the start of the record

  // The fields of an extra-bytes VLR payload, placed after `base_length` bytes.
  static std::vector<LasExtraBytesField> parse(std::span<const std::uint8_t> payload, std::size_t base_length);
  // One descriptor (no no-data, min, max, scale or offset).
  static std::vector<std::uint8_t> descriptor(const std::string& name, std::uint8_t data_type,
                                              const std::string& description);
};

// Size of one extra-bytes field of a data type (R15 table 24); 0 = unknown.
std::size_t las_extra_bytes_size(unsigned data_type, unsigned options);

}  // namespace tmls
