#include "farm/volume/gradient_bricks.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>

namespace farm {

GradientBricks::GradientBricks(const BrickVolume& v) : grid_(v.brickGrid()) {
  const VolumeInfo& info = v.info();
  const Vec3i n = info.dims;
  const auto gridIndex = [&](Vec3i b) { return (size_t(b.z) * grid_.y + b.y) * grid_.x + b.x; };
  // A brick's gradient can be non-zero only where it or a neighbour is stored.
  std::vector<Vec3i> candidates;
  for (int z = 0; z < grid_.z; ++z)
    for (int y = 0; y < grid_.y; ++y)
      for (int x = 0; x < grid_.x; ++x) {
        bool near = false;
        for (int dz = -1; dz <= 1 && !near; ++dz)
          for (int dy = -1; dy <= 1 && !near; ++dy)
            for (int dx = -1; dx <= 1 && !near; ++dx) {
              const Vec3i q{x + dx, y + dy, z + dz};
              near = q.x >= 0 && q.y >= 0 && q.z >= 0 && q.x < grid_.x && q.y < grid_.y && q.z < grid_.z &&
                     v.brickId(q) >= 0;
            }
        if (near) candidates.push_back({x, y, z});
      }
  ids_.assign(size_t(grid_.volume()), -1);
  std::vector<float> all(candidates.size() * kBrickFloats);
  std::vector<uint8_t> nonZero(candidates.size(), 0);
  tbb::parallel_for(size_t(0), candidates.size(), [&](size_t c) {
    const Vec3i b = candidates[c];
    // The voxels [8b - 1, 8b + 9] of every axis (clamped into the volume): a
    // padded voxel and its two neighbours on each axis.
    constexpr int kBlock = kPaddedSize + 2;
    float block[kBlock][kBlock][kBlock];
    const auto clampTo = [](int i, int hi) { return std::min(std::max(i, 0), hi - 1); };
    for (int k = 0; k < kBlock; ++k)
      for (int j = 0; j < kBlock; ++j)
        for (int i = 0; i < kBlock; ++i)
          block[k][j][i] = v.voxel({clampTo(b.x * kBrickSize - 1 + i, n.x), clampTo(b.y * kBrickSize - 1 + j, n.y),
                                    clampTo(b.z * kBrickSize - 1 + k, n.z)});
    float* out = all.data() + c * kBrickFloats;
    bool any = false;
    for (int lz = 0; lz < kPaddedSize; ++lz)
      for (int ly = 0; ly < kPaddedSize; ++ly)
        for (int lx = 0; lx < kPaddedSize; ++lx) {
          // The voxel and its neighbours, clamped to the volume: at a face the
          // difference is one-sided (v(n - 1) - v(n - 2)), as the clamped samples are.
          const Vec3i q{b.x * kBrickSize + lx, b.y * kBrickSize + ly, b.z * kBrickSize + lz};
          const auto at = [&](Vec3i p) {
            return block[clampTo(p.z, n.z) - (b.z * kBrickSize - 1)][clampTo(p.y, n.y) - (b.y * kBrickSize - 1)]
                        [clampTo(p.x, n.x) - (b.x * kBrickSize - 1)];
          };
          const Vec3i c0{clampTo(q.x, n.x), clampTo(q.y, n.y), clampTo(q.z, n.z)};
          const size_t o = size_t((lz * kPaddedSize + ly) * kPaddedSize + lx);
          for (int a = 0; a < 3; ++a) {
            Vec3i hi = c0, lo = c0;
            hi[a] += 1, lo[a] -= 1;
            const float g = (at(hi) - at(lo)) / info.spacing[a];
            out[size_t(a) * kPaddedVoxels + o] = g;
            any = any || g != 0;
          }
        }
    nonZero[c] = any;
  });
  size_t stored = 0;
  for (size_t c = 0; c < candidates.size(); ++c) stored += nonZero[c];
  pool_.resize(stored * kBrickFloats);
  int32_t next = 0;
  for (size_t c = 0; c < candidates.size(); ++c) {
    if (!nonZero[c]) continue;
    std::copy_n(all.data() + c * kBrickFloats, kBrickFloats, pool_.data() + size_t(next) * kBrickFloats);
    ids_[gridIndex(candidates[c])] = next++;
  }
}

}  // namespace farm
