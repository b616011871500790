#pragma once
// The LASzip VLR (user ID "laszip encoded", record ID 22204) that tells a reader how
// the point data is compressed (docs/formats.md#laz): the compressor (1 point-wise,
// 2 point-wise chunked, 3 layered chunked), the chunk size (0xFFFFFFFF: variable, the
// chunk table then holds point counts) and the items that make up one point record.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace tmls::laz {

inline constexpr char kLaszipUserId[] = "laszip encoded";
inline constexpr std::uint16_t kLaszipRecordId = 22204;
inline constexpr std::uint32_t kVariableChunkSize = 0xFFFFFFFFu;
inline constexpr std::uint32_t kDefaultChunkSize = 50000;

enum class ItemType : std::uint16_t {
  kByte = 0, kPoint10 = 6, kGpsTime11 = 7, kRgb12 = 8, kWavepacket13 = 9,
  kPoint14 = 10, kRgb14 = 11, kRgbNir14 = 12, kWavepacket14 = 13, kByte14 = 14,
};

enum class Compressor : std::uint16_t { kNone = 0, kPointWise = 1, kPointWiseChunked = 2, kLayeredChunked = 3 };

struct LaszipItem {
  ItemType type;
  std::uint16_t size;
  std::uint16_t version;
};

struct LaszipVlr {
  Compressor compressor = Compressor::kLayeredChunked;
  std::uint16_t coder = 0;  // 0: arithmetic
  std::uint8_t version_major = 3, version_minor = 4;
  std::uint16_t version_revision = 3;
  std::uint32_t options = 0;
  std::uint32_t chunk_size = kDefaultChunkSize;
  std::int64_t special_evlr_count = -1, special_evlr_offset = -1;
  std::vector<LaszipItem> items;

  // What LASzip writes for a point format with `extra_bytes` extra bytes: format 6,
  // the layered chunked compressor with POINT14 v3 and BYTE14 v3; formats 0 to 5, the
  // point-wise chunked one with POINT10 v2, then GPSTIME11 v2 (1, 3, 4, 5), RGB12 v2
  // (2, 3, 5), WAVEPACKET13 v1 (4, 5) and BYTE v2. Throws std::invalid_argument for
  // other formats.
  static LaszipVlr for_format(unsigned point_format, std::uint16_t extra_bytes);
  std::vector<std::uint8_t> serialize() const;
  // Throws std::invalid_argument saying what is wrong with the payload.
  static LaszipVlr parse(std::span<const std::uint8_t> payload);
  // Sum of the item sizes: must equal the point record length.
  std::size_t record_length() const;
  bool variable_chunks() const { return chunk_size == kVariableChunkSize; }
};

std::string item_name(ItemType type);

}  // namespace tmls::laz
