#pragma once
// The COPC octree's geometry (docs/formats.md#copc): the root cube around the cloud's
// bounds and, at each level d, a grid of kGridCells^3 cells per node (cell side
// spacing / 2^d, spacing = root side / kGridCells). A node keeps at most one point per
// cell of its grid; the points whose cell is taken go down to its children.
//
// A point's place is computed once, as t = (p - cube minimum) / root cell side per
// axis; its cell at level d along an axis is floor(t 2^d) (clamped to the cube, so a
// point on the cube's upper face is in the last cell), its node's index that cell / 128,
// and the child it goes to in the next level bit 6 of the cell index. Scaling by 2^d
// is exact in floating point, so the cells of successive levels nest exactly.
#include <array>
#include <cmath>
#include <cstdint>

#include "tmls/core/rotation.hpp"
#include "tmls/io/copc/copc_records.hpp"

namespace tmls::copc {

inline constexpr int kGridBits = 7;
inline constexpr std::int64_t kGridCells = std::int64_t{1} << kGridBits;  // 128 per side
inline constexpr std::size_t kCellsPerNode = std::size_t{1} << (3 * kGridBits);
inline constexpr double kMinHalfsize = 0.5;   // m: the smallest root cube, 1 m a side
inline constexpr int kMaxLevel = 24;

struct OctreeCube {
  Vec3 center = Vec3::Zero();
  double halfsize = kMinHalfsize;
  // Deepest level: the first whose cells are no larger than `resolution` (the
  // coordinates' scale; finer cells could not tell stored points apart), at most
  // kMaxLevel. A node there keeps all its points.
  int max_level = 0;

  // The cube centred on the box [lo, hi], half its largest side (at least kMinHalfsize).
  static OctreeCube around(const Vec3& lo, const Vec3& hi, double resolution);

  double spacing() const { return 2.0 * halfsize / static_cast<double>(kGridCells); }
  Vec3 minimum() const { return center - Vec3::Constant(halfsize); }
  double side(int level) const { return std::ldexp(2.0 * halfsize, -level); }
  // Lowest corner of a node's cube.
  Vec3 node_minimum(const VoxelKey& key) const {
    return minimum() + side(key.level) * Vec3(key.x, key.y, key.z);
  }
  // t of a point, in root cells from the cube's minimum.
  std::array<double, 3> place(double x, double y, double z) const {
    const Vec3 lo = minimum();
    const double inv = 1.0 / spacing();
    return {(x - lo.x()) * inv, (y - lo.y()) * inv, (z - lo.z()) * inv};
  }
};

// The cell of a point's place `t` at `level`, per axis: in [0, 128 2^level).
inline std::array<std::int64_t, 3> cell_at(const std::array<double, 3>& t, int level) {
  const double scale = std::ldexp(1.0, level);
  const std::int64_t last = (kGridCells << level) - 1;
  std::array<std::int64_t, 3> cell{};
  for (int k = 0; k < 3; ++k) {
    const double c = std::floor(t[k] * scale);
    cell[k] = c <= 0.0 ? 0 : (c >= static_cast<double>(last) ? last : static_cast<std::int64_t>(c));
  }
  return cell;
}

inline VoxelKey node_of(const std::array<std::int64_t, 3>& cell, int level) {
  return {level, static_cast<std::int32_t>(cell[0] >> kGridBits), static_cast<std::int32_t>(cell[1] >> kGridBits),
          static_cast<std::int32_t>(cell[2] >> kGridBits)};
}

// Index of a cell in its node's grid, 0 to kCellsPerNode - 1.
inline std::size_t cell_in_node(const std::array<std::int64_t, 3>& cell) {
  constexpr std::int64_t mask = kGridCells - 1;
  return static_cast<std::size_t>(((cell[2] & mask) << (2 * kGridBits)) | ((cell[1] & mask) << kGridBits) |
                                  (cell[0] & mask));
}

// Which child (0 to 7: x + 2 y + 4 z) of its node a cell lies in.
inline unsigned child_of(const std::array<std::int64_t, 3>& cell) {
  constexpr int bit = kGridBits - 1;
  return static_cast<unsigned>(((cell[0] >> bit) & 1) | (((cell[1] >> bit) & 1) << 1) | (((cell[2] >> bit) & 1) << 2));
}

}  // namespace tmls::copc
