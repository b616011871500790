#pragma once
// The two records that make a LAZ 1.4 file a COPC file (Cloud Optimized Point Cloud
// 1.0, docs/formats.md#copc): the "copc" info VLR (record 1, 160 bytes, the first VLR
// of the file) and the "copc" hierarchy EVLR (record 1000), a page of 32-byte entries,
// one per octree node. Little-endian, packed.
#include <cstdint>
#include <span>
#include <vector>

namespace tmls::copc {

inline constexpr char kCopcUserId[] = "copc";
inline constexpr std::uint16_t kInfoRecordId = 1;
inline constexpr std::uint16_t kHierarchyRecordId = 1000;
inline constexpr std::size_t kInfoSize = 160;
inline constexpr std::size_t kEntrySize = 32;

// Byte offsets in the info VLR payload.
namespace info_field {
constexpr std::size_t kCenterX = 0, kCenterY = 8, kCenterZ = 16, kHalfsize = 24, kSpacing = 32,
                      kRootHierarchyOffset = 40, kRootHierarchySize = 48, kGpsTimeMin = 56, kGpsTimeMax = 64,
                      kReserved = 72;  // 11 uint64, zero
}  // namespace info_field

struct CopcInfo {
  double center_x = 0.0, center_y = 0.0, center_z = 0.0;  // metres, unscaled
  double halfsize = 0.0;   // centre to a face of the root cube, m
  double spacing = 0.0;    // between points kept at the root, m; halved at each level
  std::uint64_t root_hierarchy_offset = 0;  // file offset of the first hierarchy page
  std::uint64_t root_hierarchy_size = 0;    // its bytes
  double gps_time_min = 0.0, gps_time_max = 0.0;

  std::vector<std::uint8_t> serialize() const;  // kInfoSize bytes
  // Throws std::invalid_argument when `payload` is not kInfoSize bytes or its
  // reserved bytes are not zero.
  static CopcInfo parse(std::span<const std::uint8_t> payload);
};

// An octree node: level 0 is the root cube; node (d, x, y, z) is the cube of side
// 2 halfsize / 2^d whose lowest corner is the root's lowest corner + side * (x, y, z).
// Its children are (d + 1, 2x + i, 2y + j, 2z + k), i, j, k in {0, 1}.
struct VoxelKey {
  std::int32_t level = 0, x = 0, y = 0, z = 0;

  VoxelKey child(unsigned i, unsigned j, unsigned k) const {
    return {level + 1, 2 * x + static_cast<std::int32_t>(i), 2 * y + static_cast<std::int32_t>(j),
            2 * z + static_cast<std::int32_t>(k)};
  }
  auto operator<=>(const VoxelKey&) const = default;
};

// One hierarchy entry: point_count > 0, the node's LAZ chunk (file offset, bytes);
// -1, a child hierarchy page (offset, bytes); 0, a node without points (0, 0).
struct HierarchyEntry {
  VoxelKey key;
  std::uint64_t offset = 0;
  std::int32_t byte_size = 0;
  std::int32_t point_count = 0;
};

std::vector<std::uint8_t> serialize_hierarchy_page(std::span<const HierarchyEntry> entries);
// Throws std::invalid_argument when the page is not a whole number of entries or an
// entry's point count is below -1.
std::vector<HierarchyEntry> parse_hierarchy_page(std::span<const std::uint8_t> page);

}  // namespace tmls::copc
