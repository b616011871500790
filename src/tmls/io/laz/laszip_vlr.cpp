// The LASzip VLR payload (laszip_vlr.hpp): 34 bytes, then 6 bytes per item, little-endian.
#include "tmls/io/laz/laszip_vlr.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "tmls/io/byte_order.hpp"

namespace tmls::laz {
namespace {

constexpr std::size_t kFixedSize = 34;
constexpr std::size_t kItemSize = 6;

using bytes::get;

}  // namespace

LaszipVlr LaszipVlr::for_format(unsigned point_format, std::uint16_t extra_bytes) {
  LaszipVlr v;
  if (point_format == 6) {
    v.items.push_back({ItemType::kPoint14, 30, 3});
    if (extra_bytes > 0) v.items.push_back({ItemType::kByte14, extra_bytes, 3});
    return v;
  }
  if (point_format > 5) {
    throw std::invalid_argument(fmt::format("no LAZ writer for point format {} (0 to 6)", point_format));
  }
  v.compressor = Compressor::kPointWiseChunked;
  v.items.push_back({ItemType::kPoint10, 20, 2});
  if (point_format == 1 || point_format >= 3) v.items.push_back({ItemType::kGpsTime11, 8, 2});
  if (point_format == 2 || point_format == 3 || point_format == 5) v.items.push_back({ItemType::kRgb12, 6, 2});
  if (point_format >= 4) v.items.push_back({ItemType::kWavepacket13, 29, 1});
  if (extra_bytes > 0) v.items.push_back({ItemType::kByte, extra_bytes, 2});
  return v;
}

std::vector<std::uint8_t> LaszipVlr::serialize() const {
  std::vector<std::uint8_t> out;
  out.reserve(kFixedSize + kItemSize * items.size());
  bytes::append(out, static_cast<std::uint16_t>(compressor));
  bytes::append(out, coder);
  bytes::append(out, version_major);
  bytes::append(out, version_minor);
  bytes::append(out, version_revision);
  bytes::append(out, options);
  bytes::append(out, chunk_size);
  bytes::append(out, special_evlr_count);
  bytes::append(out, special_evlr_offset);
  bytes::append(out, static_cast<std::uint16_t>(items.size()));
  for (const LaszipItem& item : items) {
    bytes::append(out, static_cast<std::uint16_t>(item.type));
    bytes::append(out, item.size);
    bytes::append(out, item.version);
  }
  return out;
}

LaszipVlr LaszipVlr::parse(std::span<const std::uint8_t> payload) {
  if (payload.size() < kFixedSize) {
    throw std::invalid_argument(fmt::format("the LASzip VLR has {} bytes, at least {} expected", payload.size(), kFixedSize));
  }
  const std::uint8_t* p = payload.data();
  LaszipVlr v;
  v.compressor = static_cast<Compressor>(get<std::uint16_t>(p + 0));
  v.coder = get<std::uint16_t>(p + 2);
  v.version_major = p[4];
  v.version_minor = p[5];
  v.version_revision = get<std::uint16_t>(p + 6);
  v.options = get<std::uint32_t>(p + 8);
  v.chunk_size = get<std::uint32_t>(p + 12);
  v.special_evlr_count = get<std::int64_t>(p + 16);
  v.special_evlr_offset = get<std::int64_t>(p + 24);
  const std::uint16_t n = get<std::uint16_t>(p + 32);
  if (payload.size() < kFixedSize + kItemSize * n) {
    throw std::invalid_argument(fmt::format("the LASzip VLR lists {} items but has room for {}", n,
                                            (payload.size() - kFixedSize) / kItemSize));
  }
  for (std::uint16_t k = 0; k < n; ++k) {
    const std::uint8_t* e = p + kFixedSize + kItemSize * k;
    v.items.push_back({static_cast<ItemType>(get<std::uint16_t>(e)), get<std::uint16_t>(e + 2), get<std::uint16_t>(e + 4)});
  }
  if (v.coder != 0) throw std::invalid_argument(fmt::format("unknown LASzip coder {}", v.coder));
  if (v.chunk_size == 0) throw std::invalid_argument("LASzip chunk size 0");
  return v;
}

std::size_t LaszipVlr::record_length() const {
  std::size_t n = 0;
  for (const LaszipItem& item : items) n += item.size;
  return n;
}

std::string item_name(ItemType type) {
  switch (type) {
    case ItemType::kByte: return "BYTE";
    case ItemType::kPoint10: return "POINT10";
    case ItemType::kGpsTime11: return "GPSTIME11";
    case ItemType::kRgb12: return "RGB12";
    case ItemType::kWavepacket13: return "WAVEPACKET13";
    case ItemType::kPoint14: return "POINT14";
    case ItemType::kRgb14: return "RGB14";
    case ItemType::kRgbNir14: return "RGBNIR14";
    case ItemType::kWavepacket14: return "WAVEPACKET14";
    case ItemType::kByte14: return "BYTE14";
  }
  return fmt::format("item type {}", static_cast<unsigned>(type));
}

}  // namespace tmls::laz
