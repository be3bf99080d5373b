// Volumetric shadows from one directional light: a light-attenuation volume,
// the transmittance from every point of the volume towards the light, on a
// coarse grid of the whole volume (docs/effects.md, "Shadows").
//
// Why a volume and not a shadow ray per sample (measured in
// bench/bench_scene_effects): a shadow ray costs a march towards the light
// for every shaded sample, and in distributed rendering it leaves the rank's
// box, whose data the rank does not hold. The light volume is built once per
// frame's transfer function and time step by a sweep (O(cells)), and every
// rank builds the same one from the same coarse copy of the whole step, so
// P-rank images still equal the 1-rank image.
//
// The coarse copy takes every f-th voxel (f = the job's shadow step, at least
// the factor that keeps 256 cells per axis); it is read slab by slab, so a
// rank never holds more of the full volume than one slab of bricks.
//
// The sweep runs slice by slice along the light direction's dominant axis of
// the coarse grid, from the side the light comes from: a cell's transmittance
// is its neighbour's towards the light (bilinear in the previous slice, 1
// outside the volume) times the transmittance of the segment between them
// (the transfer function's per-voxel opacity at the segment's mean value,
// corrected for its length). Shadows are cast by the volume on the volume and
// on surfaces; surfaces cast none.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "farm/core/vec.h"
#include "farm/transfer/transfer_table.h"
#include "farm/volume/brick_volume.h"
#include "farm/volume/volume_source.h"

namespace farm {

// Every `factor`-th voxel of one whole time step (index i of the coarse grid
// is voxel min(i * factor, dims - 1)).
struct CoarseVolume {
  Vec3i dims;
  int factor = 1;
  std::vector<float> values;  // raw values, x fastest
  float at(int x, int y, int z) const { return values[(size_t(z) * dims.y + y) * dims.x + x]; }
};

// The factor for a shadow step of `step` voxels: at least the step, and enough for 256 cells per axis.
int coarseFactorFor(const VolumeInfo& info, float step);

// Reads the coarse copy of `step` from the source, one slab of bricks at a time.
CoarseVolume coarseVolumeOf(const VolumeSource& source, int step, int factor);

class LightVolume {
 public:
  // `towardsLight` (world space, unit): the direction from the scene to the light.
  LightVolume(const CoarseVolume& coarse, const VolumeInfo& info, const TransferTable& tf, Vec3f towardsLight);

  // Transmittance towards the light at index-space point p (trilinear in the
  // coarse grid; 1 outside the volume).
  float visibility(Vec3f pIndex) const {
    const float inv = 1.0f / float(factor_);
    const Vec3f q{pIndex.x * inv, pIndex.y * inv, pIndex.z * inv};
    const Vec3f hi = toFloat(dims_ - Vec3i{1, 1, 1});
    const Vec3f c{std::min(std::max(q.x, 0.0f), hi.x), std::min(std::max(q.y, 0.0f), hi.y),
                  std::min(std::max(q.z, 0.0f), hi.z)};
    const int x = std::min(int(c.x), std::max(dims_.x - 2, 0)), y = std::min(int(c.y), std::max(dims_.y - 2, 0)),
              z = std::min(int(c.z), std::max(dims_.z - 2, 0));
    const float fx = c.x - float(x), fy = c.y - float(y), fz = c.z - float(z);
    const auto T = [&](int i, int j, int k) {
      return t_[(size_t(std::min(k, dims_.z - 1)) * dims_.y + std::min(j, dims_.y - 1)) * dims_.x + std::min(i, dims_.x - 1)];
    };
    const float c00 = lerp(T(x, y, z), T(x + 1, y, z), fx), c10 = lerp(T(x, y + 1, z), T(x + 1, y + 1, z), fx);
    const float c01 = lerp(T(x, y, z + 1), T(x + 1, y, z + 1), fx), c11 = lerp(T(x, y + 1, z + 1), T(x + 1, y + 1, z + 1), fx);
    return lerp(lerp(c00, c10, fy), lerp(c01, c11, fy), fz);
  }
  // The grid as the inner loop's vector lookup reads it (volume_fetch-inl.h:
  // the same clamps and interpolation as visibility()).
  struct Grid {
    const float* t;  // transmittance, x fastest
    Vec3i dims;
    int factor;
  };
  Grid grid() const { return {t_.data(), dims_, factor_}; }
  uint64_t cells() const { return t_.size(); }
  size_t memoryBytes() const { return t_.size() * sizeof(float); }

 private:
  Vec3i dims_;
  int factor_;
  std::vector<float> t_;
};

}  // namespace farm
