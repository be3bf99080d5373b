// The gradient channel of a brick volume (docs/rendering.md, "Gradients"):
// per brick, the central-difference gradient at each of its padded voxels,
//   g_a(i) = (v(min(i + 1, n - 1)) - v(max(i - 1, 0))) / spacing_a,
// stored like the values (9^3 per brick, three planes), so that shading
// interpolates it in the sample's own cell with the sample's own weights.
//
// Why this equals central differences of the reconstruction: a shift by one
// voxel along an axis keeps a point's fractions in its cell, and trilinear
// (or nearest) interpolation is linear in the voxel values, so
// f(p + e_a) - f(p - e_a) is the interpolation of the voxels' differences
// v(i + 1) - v(i - 1). At the volume's faces the samples clamp to the voxel
// centres, and the clamped differences above give the same (for p in the
// last cell, f(p + e_a) = v(n - 1) and (1 - t) g(n - 2) + t g(n - 1) =
// v(n - 1) - f(p - e_a)). So the image is the central-difference image within
// float rounding, at one trilinear fetch of three planes in the sample's brick
// instead of six fetches in bricks found per lane.
//
// Bricks whose padded gradient is zero everywhere (background all around)
// are not stored. Built once per loaded step, on the first shaded frame
// (BrickVolume::gradients()), in parallel over the bricks.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "farm/core/vec.h"
#include "farm/volume/brick_volume.h"

namespace farm {

class GradientBricks {
 public:
  static constexpr int kPlanes = 3;                            // x, y, z
  static constexpr int kBrickFloats = kPlanes * kPaddedVoxels;  // per brick: plane a at a * kPaddedVoxels

  explicit GradientBricks(const BrickVolume& volume);

  // -1 when the brick's gradient is zero everywhere.
  int32_t brickId(Vec3i b) const { return ids_[(size_t(b.z) * grid_.y + b.y) * grid_.x + b.x]; }
  const float* brickData(int32_t id) const { return pool_.data() + size_t(id) * kBrickFloats; }
  // For vector code: the pool (brick id i at i * kBrickFloats) and the ids of the grid, x fastest.
  const float* pool() const { return pool_.data(); }
  const int32_t* brickIds() const { return ids_.data(); }
  size_t storedBricks() const { return pool_.size() / kBrickFloats; }
  size_t memoryBytes() const { return pool_.size() * sizeof(float) + ids_.size() * sizeof(int32_t); }

 private:
  Vec3i grid_;
  std::vector<int32_t> ids_;
  std::vector<float> pool_;
};

}  // namespace farm
