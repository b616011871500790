// COPC octree geometry (copc_octree.hpp).
#include "tmls/io/copc/copc_octree.hpp"

#include <algorithm>
#include <cmath>

namespace tmls::copc {

OctreeCube OctreeCube::around(const Vec3& lo, const Vec3& hi, double resolution) {
  OctreeCube cube;
  cube.center = 0.5 * (lo + hi);
  cube.halfsize = std::max(0.5 * (hi - lo).maxCoeff(), kMinHalfsize);
  cube.max_level = 0;
  while (cube.max_level < kMaxLevel && cube.spacing() / std::ldexp(1.0, cube.max_level) > resolution) {
    ++cube.max_level;
  }
  return cube;
}

}  // namespace tmls::copc
