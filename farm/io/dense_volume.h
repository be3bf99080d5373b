// A whole scalar volume in memory, as the importers produce it and writeVdb
// consumes it: float values, x fastest, then y, then z.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include "farm/core/vec.h"

namespace farm {

struct DenseVolume {
  Vec3i dims;
  Vec3f spacing{1, 1, 1};     // world size of one voxel per axis (anisotropic scans keep theirs)
  std::vector<float> values;  // dims.volume() values, x fastest

  size_t index(int x, int y, int z) const { return (size_t(z) * dims.y + y) * dims.x + x; }
  float at(int x, int y, int z) const { return values[index(x, y, z)]; }
};

}  // namespace farm
