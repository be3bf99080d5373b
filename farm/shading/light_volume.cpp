#include "farm/shading/light_volume.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace farm {

int coarseFactorFor(const VolumeInfo& info, float step) {
  constexpr int kMaxCells = 256;
  const int largest = std::max(info.dims.x, std::max(info.dims.y, info.dims.z));
  return std::max({1, int(std::lround(step)), (largest + kMaxCells - 2) / (kMaxCells - 1)});
}

CoarseVolume coarseVolumeOf(const VolumeSource& source, int step, int factor) {
  const VolumeInfo& info = source.info();
  CoarseVolume c;
  c.factor = std::max(1, factor);
  for (int a = 0; a < 3; ++a) c.dims[a] = (info.dims[a] - 1 + c.factor - 1) / c.factor + 1;
  c.values.assign(size_t(c.dims.volume()), info.background);
  const auto fine = [&](int coarse, int axis) { return std::min(coarse * c.factor, info.dims[axis] - 1); };
  // One slab of bricks at a time: never more of the full volume in memory.
  for (int z0 = 0; z0 < info.dims.z; z0 += kBrickSize) {
    const int z1 = std::min(z0 + kBrickSize, info.dims.z);
    std::vector<int> planes;
    for (int k = 0; k < c.dims.z; ++k)
      if (fine(k, 2) >= z0 && fine(k, 2) < z1) planes.push_back(k);
    if (planes.empty()) continue;
    const auto slab = source.load(step, {{0, 0, z0}, {info.dims.x, info.dims.y, z1}});
    for (int k : planes)
      tbb::parallel_for(0, c.dims.y, [&](int j) {
        for (int i = 0; i < c.dims.x; ++i)
          c.values[(size_t(k) * c.dims.y + j) * c.dims.x + i] = slab->voxel({fine(i, 0), fine(j, 1), fine(k, 2)});
      });
  }
  return c;
}

LightVolume::LightVolume(const CoarseVolume& coarse, const VolumeInfo& info, const TransferTable& tf, Vec3f towardsLight)
    : dims_(coarse.dims), factor_(coarse.factor), t_(size_t(coarse.dims.volume()), 1.0f) {
  // The direction towards the light in coarse index units, scaled so that its
  // dominant axis m moves one slice.
  const Vec3f u = towardsLight / info.spacing / float(factor_);
  int m = 0;
  for (int a = 1; a < 3; ++a)
    if (std::fabs(u[a]) > std::fabs(u[m])) m = a;
  if (!(std::fabs(u[m]) > 0)) return;
  const Vec3f v = u / std::fabs(u[m]);
  const int towards = u[m] > 0 ? 1 : -1;
  // World length of one step, in voxels of the smallest spacing (opacity is per voxel).
  const double voxels = double(length(v * float(factor_) * info.spacing)) / double(info.unitLength());
  const Normalisation norm = info.normalisation();
  const int a1 = (m + 1) % 3, a2 = (m + 2) % 3;
  const auto index = [&](Vec3i c) { return (size_t(c.z) * dims_.y + c.y) * dims_.x + c.x; };
  // Bilinear in slice s of a field over the two other axes (clamped; `outside` beyond the grid).
  const auto inSlice = [&](const std::vector<float>& f, int s, float p1, float p2, float outside) {
    if (p1 < 0 || p2 < 0 || p1 > float(dims_[a1] - 1) || p2 > float(dims_[a2] - 1)) return outside;
    const int i1 = std::min(int(p1), std::max(dims_[a1] - 2, 0)), i2 = std::min(int(p2), std::max(dims_[a2] - 2, 0));
    const float f1 = p1 - float(i1), f2 = p2 - float(i2);
    const auto at = [&](int x1, int x2) {
      Vec3i c;
      c[m] = s;
      c[a1] = std::min(x1, dims_[a1] - 1);
      c[a2] = std::min(x2, dims_[a2] - 1);
      return f[index(c)];
    };
    return lerp(lerp(at(i1, i2), at(i1 + 1, i2), f1), lerp(at(i1, i2 + 1), at(i1 + 1, i2 + 1), f1), f2);
  };
  // From the slice nearest the light (transmittance 1 beyond it) away from it.
  const int first = towards > 0 ? dims_[m] - 1 : 0;
  for (int s = first - towards; s >= 0 && s < dims_[m]; s -= towards) {
    const int prev = s + towards;
    tbb::parallel_for(0, dims_[a2], [&](int x2) {
      for (int x1 = 0; x1 < dims_[a1]; ++x1) {
        Vec3i c;
        c[m] = s;
        c[a1] = x1;
        c[a2] = x2;
        const float p1 = float(x1) + v[a1], p2 = float(x2) + v[a2];
        const float here = coarse.values[index(c)];
        const float there = inSlice(coarse.values, prev, p1, p2, here);
        const double a = tf.voxelAlphaAt(norm(0.5f * (here + there)));
        const double segment = a >= 1 ? 0.0 : std::exp(voxels * std::log1p(-a));
        t_[index(c)] = float(double(inSlice(t_, prev, p1, p2, 1.0f)) * segment);
      }
    });
  }
}

}  // namespace farm
