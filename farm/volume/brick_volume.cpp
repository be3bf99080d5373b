#include "farm/volume/brick_volume.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <mutex>

namespace farm {

Bounds3f VolumeInfo::worldBounds() const {
  const Vec3f ext = toFloat(dims) * spacing;
  return {ext * -0.5f, ext * 0.5f};
}

Bounds3f VolumeInfo::sampleRegion(const Bounds3i& bricks) const {
  Bounds3f r;
  for (int a = 0; a < 3; ++a) {
    r.lo[a] = bricks.lo[a] <= 0 ? -0.5f : float(bricks.lo[a] * kBrickSize);
    r.hi[a] = bricks.hi[a] * kBrickSize >= dims[a] ? float(dims[a]) - 0.5f : float(bricks.hi[a] * kBrickSize);
  }
  return r;
}

Normalisation VolumeInfo::normalisation() const {
  double lo = valueMin, hi = valueMax;
  if (!(hi > lo)) {
    // A flat range: its value at 1/2, a differing background at -1/2 or 3/2 (empty).
    const double v = valueMin;
    const double half = background != valueMin ? 0.5 * std::fabs(v - double(background)) : 0.5 * std::max(1.0, std::fabs(v));
    lo = v - half;
    hi = v + half;
  }
  return {float(lo), float(1.0 / (hi - lo))};
}

BrickVolume::BrickVolume(VolumeInfo info, Bounds3i loaded)
    : info_(std::move(info)), loaded_(loaded.intersect(info_.voxelBounds())), grid_(info_.brickGrid()) {
  index_.assign(size_t(grid_.volume()), -1);
  // Room for every brick the region can touch (one more on each - side for the
  // padding): the pool never reallocates, so loading never holds two copies.
  // Only the bricks written are touched, so a sparse volume stays small in RAM.
  if (!loaded_.empty()) {
    const Vec3i lo{std::max(loaded_.lo.x / kBrickSize - 1, 0), std::max(loaded_.lo.y / kBrickSize - 1, 0),
                   std::max(loaded_.lo.z / kBrickSize - 1, 0)};
    const Vec3i hi{(loaded_.hi.x - 1) / kBrickSize + 1, (loaded_.hi.y - 1) / kBrickSize + 1,
                   (loaded_.hi.z - 1) / kBrickSize + 1};
    pool_.reserve(size_t((hi - lo).volume()) * kPaddedVoxels);
  }
}

size_t BrickVolume::memoryBytes() const {
  return index_.size() * sizeof(int32_t) + pool_.size() * sizeof(float) + range_.size() * sizeof(float);
}

float* BrickVolume::writableBrick(Vec3i b) {
  int32_t& id = index_[(size_t(b.z) * grid_.y + b.y) * grid_.x + b.x];
  if (id < 0) {
    id = int32_t(pool_.size() / kPaddedVoxels);
    pool_.resize(pool_.size() + kPaddedVoxels, info_.background);
  }
  return &pool_[size_t(id) * kPaddedVoxels];
}

void BrickVolume::setVoxel(Vec3i p, float v) {
  if (!std::isfinite(v)) {
    ++nonFinite_;
    return;
  }
  if (v == info_.background) return;  // pools start filled with background
  // A voxel is the brick's own (local 0..7) and, where local == 0, the padding
  // (local 8) of the neighbour brick on the - side of that axis.
  const Vec3i b{p.x / kBrickSize, p.y / kBrickSize, p.z / kBrickSize};
  const Vec3i l{p.x % kBrickSize, p.y % kBrickSize, p.z % kBrickSize};
  for (int dz = 0; dz <= (l.z == 0 && b.z > 0 ? 1 : 0); ++dz)
    for (int dy = 0; dy <= (l.y == 0 && b.y > 0 ? 1 : 0); ++dy)
      for (int dx = 0; dx <= (l.x == 0 && b.x > 0 ? 1 : 0); ++dx) {
        float* brick = writableBrick({b.x - dx, b.y - dy, b.z - dz});
        const int lx = l.x + dx * kBrickSize, ly = l.y + dy * kBrickSize, lz = l.z + dz * kBrickSize;
        brick[(lz * kPaddedSize + ly) * kPaddedSize + lx] = v;
      }
}

void BrickVolume::finalize() {
  const size_t n = storedBricks();
  range_.resize(2 * n);
  tbb::parallel_for(size_t(0), n, [&](size_t id) {
    const float* d = &pool_[id * kPaddedVoxels];
    const auto [lo, hi] = std::minmax_element(d, d + kPaddedVoxels);
    range_[2 * id] = *lo;
    range_[2 * id + 1] = *hi;
  });
}

void BrickVolume::dilatedRange(Vec3i b, float& lo, float& hi) const {
  std::call_once(dilatedOnce_, [this] {
    const auto cell = [this](int x, int y, int z) { return (size_t(z) * grid_.y + y) * grid_.x + x; };
    // Each cell's own range, then the 3 x 3 x 3 hull one axis at a time.
    std::vector<float> own(2 * size_t(grid_.volume()));
    for (size_t i = 0; i < index_.size(); ++i) {
      const int32_t id = index_[i];
      own[2 * i] = id < 0 ? info_.background : brickMin(id);
      own[2 * i + 1] = id < 0 ? info_.background : brickMax(id);
    }
    for (int axis = 0; axis < 3; ++axis) {
      std::vector<float> next(own.size());
      tbb::parallel_for(0, grid_.z, [&](int z) {
        for (int y = 0; y < grid_.y; ++y)
          for (int x = 0; x < grid_.x; ++x) {
            const Vec3i c{x, y, z};
            float l = own[2 * cell(x, y, z)], h = own[2 * cell(x, y, z) + 1];
            for (int step : {-1, 1}) {
              Vec3i n = c;
              n[axis] += step;
              if (n[axis] < 0 || n[axis] >= grid_[axis]) continue;
              l = std::min(l, own[2 * cell(n.x, n.y, n.z)]);
              h = std::max(h, own[2 * cell(n.x, n.y, n.z) + 1]);
            }
            next[2 * cell(x, y, z)] = l;
            next[2 * cell(x, y, z) + 1] = h;
          }
      });
      own.swap(next);
    }
    dilated_ = std::move(own);
  });
  const size_t i = (size_t(b.z) * grid_.y + b.y) * grid_.x + b.x;
  lo = dilated_[2 * i];
  hi = dilated_[2 * i + 1];
}

float BrickVolume::voxel(Vec3i p) const {
  if (!info_.voxelBounds().contains(p)) return info_.background;
  const int32_t id = brickId({p.x / kBrickSize, p.y / kBrickSize, p.z / kBrickSize});
  if (id < 0) return info_.background;
  const int lx = p.x % kBrickSize, ly = p.y % kBrickSize, lz = p.z % kBrickSize;
  return brickData(id)[(lz * kPaddedSize + ly) * kPaddedSize + lx];
}

std::vector<Vec3i> BrickVolume::occupiedBricks() const {
  std::vector<Vec3i> out;
  for (int z = 0; z < grid_.z; ++z)
    for (int y = 0; y < grid_.y; ++y)
      for (int x = 0; x < grid_.x; ++x) {
        const int32_t id = brickId({x, y, z});
        if (id >= 0 && (brickMin(id) != info_.background || brickMax(id) != info_.background))
          out.push_back({x, y, z});
      }
  return out;
}

void BrickVolume::fill(const std::function<float(int, int, int)>& value, Bounds3i region) {
  const Bounds3i r = region.intersect(loaded_);
  if (r.empty()) return;
  // A slab of brick rows at a time: evaluated in parallel, then written
  // serially (setVoxel allocates), so the dense copy is one slab, not the region.
  const Vec3i e = r.extent();
  for (int z0 = r.lo.z; z0 < r.hi.z; z0 += kBrickSize) {
    const int z1 = std::min(z0 + kBrickSize, r.hi.z);
    std::vector<float> slab(size_t(e.x) * e.y * (z1 - z0));
    tbb::parallel_for(z0, z1, [&](int z) {
      float* plane = &slab[size_t(z - z0) * e.x * e.y];
      for (int y = r.lo.y; y < r.hi.y; ++y)
        for (int x = r.lo.x; x < r.hi.x; ++x) plane[size_t(y - r.lo.y) * e.x + (x - r.lo.x)] = value(x, y, z);
    });
    size_t i = 0;
    for (int z = z0; z < z1; ++z)
      for (int y = r.lo.y; y < r.hi.y; ++y)
        for (int x = r.lo.x; x < r.hi.x; ++x) setVoxel({x, y, z}, slab[i++]);
  }
}

}  // namespace farm
