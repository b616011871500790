// COPC 1.0 info VLR and hierarchy page (copc_records.hpp).
#include "tmls/io/copc/copc_records.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "tmls/io/byte_order.hpp"

namespace tmls::copc {

using bytes::get;
using bytes::put;

std::vector<std::uint8_t> CopcInfo::serialize() const {
  std::vector<std::uint8_t> out(kInfoSize, 0);
  std::uint8_t* p = out.data();
  put<double>(p + info_field::kCenterX, center_x);
  put<double>(p + info_field::kCenterY, center_y);
  put<double>(p + info_field::kCenterZ, center_z);
  put<double>(p + info_field::kHalfsize, halfsize);
  put<double>(p + info_field::kSpacing, spacing);
  put<std::uint64_t>(p + info_field::kRootHierarchyOffset, root_hierarchy_offset);
  put<std::uint64_t>(p + info_field::kRootHierarchySize, root_hierarchy_size);
  put<double>(p + info_field::kGpsTimeMin, gps_time_min);
  put<double>(p + info_field::kGpsTimeMax, gps_time_max);
  return out;
}

CopcInfo CopcInfo::parse(std::span<const std::uint8_t> payload) {
  if (payload.size() != kInfoSize) {
    throw std::invalid_argument(fmt::format("COPC info VLR of {} bytes (COPC 1.0: {})", payload.size(), kInfoSize));
  }
  const std::uint8_t* p = payload.data();
  for (std::size_t i = info_field::kReserved; i < kInfoSize; ++i) {
    if (p[i] != 0) throw std::invalid_argument(fmt::format("COPC info VLR: reserved byte {} is not 0", i));
  }
  CopcInfo info;
  info.center_x = get<double>(p + info_field::kCenterX);
  info.center_y = get<double>(p + info_field::kCenterY);
  info.center_z = get<double>(p + info_field::kCenterZ);
  info.halfsize = get<double>(p + info_field::kHalfsize);
  info.spacing = get<double>(p + info_field::kSpacing);
  info.root_hierarchy_offset = get<std::uint64_t>(p + info_field::kRootHierarchyOffset);
  info.root_hierarchy_size = get<std::uint64_t>(p + info_field::kRootHierarchySize);
  info.gps_time_min = get<double>(p + info_field::kGpsTimeMin);
  info.gps_time_max = get<double>(p + info_field::kGpsTimeMax);
  return info;
}

std::vector<std::uint8_t> serialize_hierarchy_page(std::span<const HierarchyEntry> entries) {
  std::vector<std::uint8_t> out(entries.size() * kEntrySize);
  std::uint8_t* p = out.data();
  for (const HierarchyEntry& e : entries) {
    put<std::int32_t>(p + 0, e.key.level);
    put<std::int32_t>(p + 4, e.key.x);
    put<std::int32_t>(p + 8, e.key.y);
    put<std::int32_t>(p + 12, e.key.z);
    put<std::uint64_t>(p + 16, e.offset);
    put<std::int32_t>(p + 24, e.byte_size);
    put<std::int32_t>(p + 28, e.point_count);
    p += kEntrySize;
  }
  return out;
}

std::vector<HierarchyEntry> parse_hierarchy_page(std::span<const std::uint8_t> page) {
  if (page.size() % kEntrySize != 0) {
    throw std::invalid_argument(fmt::format("COPC hierarchy page of {} bytes is not a whole number of {}-byte entries",
                                            page.size(), kEntrySize));
  }
  std::vector<HierarchyEntry> entries(page.size() / kEntrySize);
  const std::uint8_t* p = page.data();
  for (HierarchyEntry& e : entries) {
    e.key = {get<std::int32_t>(p + 0), get<std::int32_t>(p + 4), get<std::int32_t>(p + 8), get<std::int32_t>(p + 12)};
    e.offset = get<std::uint64_t>(p + 16);
    e.byte_size = get<std::int32_t>(p + 24);
    e.point_count = get<std::int32_t>(p + 28);
    if (e.point_count < -1) {
      throw std::invalid_argument(fmt::format("COPC hierarchy entry {}-{}-{}-{}: point count {}", e.key.level, e.key.x,
                                              e.key.y, e.key.z, e.point_count));
    }
    p += kEntrySize;
  }
  return entries;
}

}  // namespace tmls::copc
