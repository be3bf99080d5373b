// Brick for brick equality of two brick pools: the tests of the fast
// builders (whole VDB leaves, generator rows) against setVoxel, voxel by voxel.
#pragma once

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "farm/volume/brick_volume.h"

namespace farmtest {

// The same bricks stored, each with the same 9^3 padded values (bit for bit)
// and range; the same non-finite count and occupied bricks.
inline void expectSameBricks(const farm::BrickVolume& got, const farm::BrickVolume& want, const std::string& what) {
  using farm::Vec3i;
  SCOPED_TRACE(what);
  ASSERT_EQ(got.storedBricks(), want.storedBricks());
  EXPECT_EQ(got.nonFiniteVoxels(), want.nonFiniteVoxels());
  const Vec3i g = got.brickGrid();
  for (int z = 0; z < g.z; ++z)
    for (int y = 0; y < g.y; ++y)
      for (int x = 0; x < g.x; ++x) {
        const int32_t a = got.brickId(x, y, z), b = want.brickId(x, y, z);
        ASSERT_EQ(a >= 0, b >= 0) << "brick " << Vec3i(x, y, z).toString();
        if (a < 0) continue;
        ASSERT_EQ(got.brickMin(a), want.brickMin(b)) << Vec3i(x, y, z).toString();
        ASSERT_EQ(got.brickMax(a), want.brickMax(b)) << Vec3i(x, y, z).toString();
        const float* da = got.brickData(a);
        const float* db = want.brickData(b);
        for (int i = 0; i < farm::kPaddedVoxels; ++i)
          ASSERT_EQ(std::memcmp(&da[i], &db[i], sizeof(float)), 0)
              << "brick " << Vec3i(x, y, z).toString() << " value " << i << ": " << da[i] << " vs " << db[i];
      }
  const std::vector<Vec3i> oa = got.occupiedBricks(), ob = want.occupiedBricks();
  ASSERT_EQ(oa.size(), ob.size());
  for (size_t i = 0; i < oa.size(); ++i) EXPECT_EQ(oa[i], ob[i]);
}

}  // namespace farmtest
