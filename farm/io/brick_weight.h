// How much work a brick is: the balancer splits bricks by occupied voxels.
#pragma once

#include <cstdint>

#include "farm/core/vec.h"

namespace farm {

struct BrickWeight {
  Vec3i brick;      // brick coordinate (kBrickSize^3 bricks, relative to the volume origin)
  uint32_t voxels;  // active voxels of the file inside that brick
};

}  // namespace farm
