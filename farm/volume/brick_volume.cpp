#include "farm/volume/brick_volume.h"

#include "farm/volume/gradient_bricks.h"
#include "farm/volume/pool_memory.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>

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

namespace {

int floorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// Replaces non-finite values (and -0 for a 0 background) by the background
// and finds the range, over a brick's padded values; counts the non-finite
// voxels the brick owns (local 0..7), so each voxel is counted once.
struct BrickScan {
  float lo, hi;
  uint64_t nonFinite;
};

// The owned non-finite voxels, counted exactly (only when there are any).
uint64_t ownedNonFinite(const float* d) {
  uint64_t bad = 0;
  for (int z = 0; z < kBrickSize; ++z)
    for (int y = 0; y < kBrickSize; ++y)
      for (int x = 0; x < kBrickSize; ++x) bad += !std::isfinite(d[(z * kPaddedSize + y) * kPaddedSize + x]);
  return bad;
}

#if defined(__SSE2__)
// Finite <=> |v| <= FLT_MAX: false for NaN and +-Inf.
inline __m128 finiteMask(__m128 v) {
  return _mm_cmple_ps(_mm_and_ps(v, _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff))), _mm_set1_ps(FLT_MAX));
}
#endif

bool anyNonFinite(const float* d) {
  int i = 0;
  bool bad = false;
#if defined(__SSE2__)
  __m128 all = _mm_castsi128_ps(_mm_set1_epi32(-1));
  for (; i + 4 <= kPaddedVoxels; i += 4) all = _mm_and_ps(all, finiteMask(_mm_loadu_ps(d + i)));
  bad = _mm_movemask_ps(all) != 0xf;
#endif
  for (; i < kPaddedVoxels; ++i) bad |= !std::isfinite(d[i]);
  return bad;
}

BrickScan sanitize(float* d, float background) {
  const uint64_t owned = anyNonFinite(d) ? ownedNonFinite(d) : 0;
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  int i = 0;
#if defined(__SSE2__)
  const __m128 bg = _mm_set1_ps(background);
  __m128 vlo = _mm_set1_ps(lo), vhi = _mm_set1_ps(hi);
  for (; i + 4 <= kPaddedVoxels; i += 4) {
    const __m128 v = _mm_loadu_ps(d + i);
    const __m128 keep = _mm_and_ps(finiteMask(v), _mm_cmpneq_ps(v, bg));
    const __m128 w = _mm_or_ps(_mm_and_ps(keep, v), _mm_andnot_ps(keep, bg));
    _mm_storeu_ps(d + i, w);
    vlo = _mm_min_ps(vlo, w);
    vhi = _mm_max_ps(vhi, w);
  }
  float l4[4], h4[4];
  _mm_storeu_ps(l4, vlo);
  _mm_storeu_ps(h4, vhi);
  for (int k = 0; k < 4; ++k) lo = std::min(lo, l4[k]), hi = std::max(hi, h4[k]);
#endif
  for (; i < kPaddedVoxels; ++i) {
    const float v = d[i];
    const float w = std::isfinite(v) && v != background ? v : background;
    d[i] = w;
    lo = std::min(lo, w);
    hi = std::max(hi, w);
  }
  return {lo, hi, owned};
}

}  // namespace

BrickVolume::BrickVolume(VolumeInfo info, Bounds3i loaded)
    : info_(std::move(info)), loaded_(loaded.intersect(info_.voxelBounds())), grid_(info_.brickGrid()) {
  index_.assign(size_t(grid_.volume()), -1);
  // Room for every brick the region can touch, allocated once: the pool never
  // moves while loading, and since only the pages of bricks written are
  // touched, a sparse volume stays small in RAM.
  reserveBricks(size_t(bricksTouching(loaded_).volume()));
}

BrickVolume::~BrickVolume() { releasePoolMemory({pool_, capacity_ * kPaddedVoxels * sizeof(float)}); }

void BrickVolume::reserveBricks(size_t bricks) {
  if (bricks <= capacity_) return;
  const size_t grown = std::max(bricks, capacity_ + capacity_ / 2);
  const PoolBlock block = acquirePoolMemory(grown * kPaddedVoxels * sizeof(float));
  if (count_ > 0) std::copy_n(pool_, count_ * kPaddedVoxels, static_cast<float*>(block.data));
  releasePoolMemory({pool_, capacity_ * kPaddedVoxels * sizeof(float)});
  pool_ = static_cast<float*>(block.data);
  capacity_ = block.bytes / (kPaddedVoxels * sizeof(float));
  gridIndexOf_.reserve(capacity_);
  range_.reserve(2 * capacity_);
}

size_t BrickVolume::memoryBytes() const {
  return index_.size() * sizeof(int32_t) + count_ * kPaddedVoxels * sizeof(float) +
         gridIndexOf_.size() * sizeof(uint32_t) + range_.size() * sizeof(float) + reachBytes_.load() +
         gradientBytes_.load();
}

const GradientBricks& BrickVolume::gradientChannel() const {
  std::call_once(gradientsOnce_, [this] {
    gradients_ = std::make_unique<GradientBricks>(*this);
    gradientBytes_ = gradients_->memoryBytes();
  });
  return *gradients_;
}

size_t BrickVolume::buildGradients(const std::vector<Vec3i>& bricks) const {
  gradientChannel();
  const std::lock_guard<std::mutex> lock(gradientsBuild_);
  const size_t computed = gradients_->build(*this, bricks);
  gradientBytes_ = gradients_->memoryBytes();
  return computed;
}

const GradientBricks& BrickVolume::gradients() const {
  std::vector<Vec3i> all;
  all.reserve(size_t(grid_.volume()));
  for (int z = 0; z < grid_.z; ++z)
    for (int y = 0; y < grid_.y; ++y)
      for (int x = 0; x < grid_.x; ++x) all.push_back({x, y, z});
  buildGradients(all);
  return *gradients_;
}

Bounds3i BrickVolume::bricksTouching(const Bounds3i& voxels) const {
  const Bounds3i v = voxels.intersect(info_.voxelBounds());
  if (v.empty()) return {};
  const Vec3i lo{floorDiv(v.lo.x - 1, kBrickSize), floorDiv(v.lo.y - 1, kBrickSize), floorDiv(v.lo.z - 1, kBrickSize)};
  const Vec3i hi{(v.hi.x - 1) / kBrickSize + 1, (v.hi.y - 1) / kBrickSize + 1, (v.hi.z - 1) / kBrickSize + 1};
  return Bounds3i{lo, hi}.intersect({{0, 0, 0}, grid_});
}

Bounds3i BrickVolume::paddedRegion(Vec3i b) const {
  const Vec3i lo{b.x * kBrickSize, b.y * kBrickSize, b.z * kBrickSize};
  return Bounds3i{lo, lo + Vec3i{kPaddedSize, kPaddedSize, kPaddedSize}}.intersect(loaded_);
}

float* BrickVolume::writableBrick(Vec3i b) {
  const size_t g = gridIndex(b);
  int32_t& id = index_[g];
  if (id < 0) {
    reserveBricks(count_ + 1);
    id = int32_t(count_++);
    std::fill_n(pool_ + size_t(id) * kPaddedVoxels, kPaddedVoxels, info_.background);
    gridIndexOf_.push_back(uint32_t(g));
    range_.push_back(info_.background);
    range_.push_back(info_.background);
  }
  return pool_ + size_t(id) * kPaddedVoxels;
}

void BrickVolume::setVoxel(Vec3i p, float v) {
  if (!std::isfinite(v)) {
    ++nonFinite_;
    return;
  }
  if (v == info_.background) return;  // pools start filled with background
  rangesStale_ = true;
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
  if (!rangesStale_) return;
  rangesStale_ = false;
  tbb::parallel_for(size_t(0), count_, [&](size_t id) {
    const float* d = pool_ + id * kPaddedVoxels;
    const auto [lo, hi] = std::minmax_element(d, d + kPaddedVoxels);
    range_[2 * id] = *lo;
    range_[2 * id + 1] = *hi;
  });
}

void BrickVolume::writeBricks(const std::vector<Vec3i>& bricks, const BrickWriter& write, const Bounds3i& region) {
  const Bounds3i r = region.intersect(loaded_);
  if (bricks.empty() || r.empty()) return;
  // Bricks already stored keep their slots; new ones take the next ones.
  const size_t before = count_;
  std::vector<int32_t> ids(bricks.size());
  size_t fresh = 0;
  for (size_t i = 0; i < bricks.size(); ++i) {
    const int32_t id = index_[gridIndex(bricks[i])];
    ids[i] = id >= 0 ? id : int32_t(before + fresh++);
  }
  reserveBricks(before + fresh);
  count_ = before + fresh;
  gridIndexOf_.resize(count_);
  range_.resize(2 * count_);
  for (size_t i = 0; i < bricks.size(); ++i)
    if (size_t(ids[i]) >= before) {
      const size_t g = gridIndex(bricks[i]);
      index_[g] = ids[i];
      gridIndexOf_[size_t(ids[i])] = uint32_t(g);
    }

  const float bg = info_.background;
  std::vector<uint8_t> empty(bricks.size(), 0);
  std::atomic<uint64_t> nonFinite{0};
  tbb::parallel_for(tbb::blocked_range<size_t>(0, bricks.size(), 16), [&](const tbb::blocked_range<size_t>& range) {
    uint64_t bad = 0;
    for (size_t i = range.begin(); i < range.end(); ++i) {
      const Vec3i b = bricks[i];
      float* d = pool_ + size_t(ids[i]) * kPaddedVoxels;
      const Bounds3i box = paddedRegion(b).intersect(r);
      const bool isNew = size_t(ids[i]) >= before;
      if (isNew && box.extent() != Vec3i{kPaddedSize, kPaddedSize, kPaddedSize}) std::fill_n(d, kPaddedVoxels, bg);
      if (!box.empty()) write(b, box, d);
      const BrickScan s = sanitize(d, bg);
      range_[2 * size_t(ids[i])] = s.lo;
      range_[2 * size_t(ids[i]) + 1] = s.hi;
      empty[i] = s.lo == bg && s.hi == bg;
      bad += s.nonFinite;
    }
    nonFinite += bad;
  });
  nonFinite_ += nonFinite.load();
  std::vector<int32_t> drop;
  for (size_t i = 0; i < bricks.size(); ++i)
    if (empty[i]) drop.push_back(ids[i]);
  removeBricks(std::move(drop));
}

// Drops stored bricks: the last brick of the pool moves into each hole, so
// the pool stays dense and only the holes' bricks are copied.
void BrickVolume::removeBricks(std::vector<int32_t> ids) {
  if (ids.empty()) return;
  std::sort(ids.begin(), ids.end());
  for (const int32_t id : ids) index_[gridIndexOf_[size_t(id)]] = -1;
  size_t next = 0, last = ids.size();  // holes still to fill: ids[next .. last)
  while (next < last) {
    // A hole at the end of the pool just shortens it.
    if (size_t(ids[last - 1]) == count_ - 1) {
      --count_;
      --last;
      continue;
    }
    const size_t hole = size_t(ids[next++]), from = count_ - 1;
    std::copy_n(pool_ + from * kPaddedVoxels, kPaddedVoxels, pool_ + hole * kPaddedVoxels);
    range_[2 * hole] = range_[2 * from];
    range_[2 * hole + 1] = range_[2 * from + 1];
    gridIndexOf_[hole] = gridIndexOf_[from];
    index_[gridIndexOf_[hole]] = int32_t(hole);
    --count_;
  }
  gridIndexOf_.resize(count_);
  range_.resize(2 * count_);
}

void BrickVolume::reachRange(Vec3i b, int reach, float& lo, float& hi) const {
  const size_t r = size_t(reach - 1);  // reach in [1, kBrickSize]
  std::call_once(reachOnce_[r], [this, reach, r] {
    const float bg = info_.background;
    // Per axis, the corners of a neighbour at offset d that the cells within
    // `reach` of b read: [8 - reach, 8] below, all [0, 8], [0, reach] above.
    const auto from = [reach](int d) { return d < 0 ? kBrickSize - reach : 0; };
    const auto to = [reach](int d) { return d > 0 ? reach : kBrickSize; };
    std::vector<float> table(2 * size_t(grid_.volume()));
    tbb::parallel_for(0, grid_.z, [&](int z) {
      for (int y = 0; y < grid_.y; ++y)
        for (int x = 0; x < grid_.x; ++x) {
          float l = std::numeric_limits<float>::infinity(), h = -l;
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                const Vec3i n{x + dx, y + dy, z + dz};
                if (n.x < 0 || n.y < 0 || n.z < 0 || n.x >= grid_.x || n.y >= grid_.y || n.z >= grid_.z) continue;
                const int32_t id = brickId(n);
                if (id < 0) {
                  l = std::min(l, bg), h = std::max(h, bg);
                } else if ((dx == 0 && dy == 0 && dz == 0) || reach == kBrickSize) {
                  // The whole padded brick: its range.
                  l = std::min(l, brickMin(id)), h = std::max(h, brickMax(id));
                } else {
                  const float* q = brickData(id);
                  for (int k = from(dz); k <= to(dz); ++k)
                    for (int j = from(dy); j <= to(dy); ++j)
                      for (int i = from(dx); i <= to(dx); ++i) {
                        const float v = q[(k * kPaddedSize + j) * kPaddedSize + i];
                        l = std::min(l, v), h = std::max(h, v);
                      }
                }
              }
          const size_t i = gridIndex({x, y, z});
          table[2 * i] = l;
          table[2 * i + 1] = h;
        }
    });
    reachBytes_ += table.size() * sizeof(float);
    reach_[r] = std::move(table);
  });
  const size_t i = gridIndex(b);
  lo = reach_[r][2 * i];
  hi = reach_[r][2 * i + 1];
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

void BrickVolume::fillRows(const RowFunction& rows, Bounds3i region) {
  const Bounds3i r = region.intersect(loaded_);
  if (r.empty()) return;
  const BrickWriter write = [&](Vec3i b, const Bounds3i& box, float* d) {
    const Vec3i o{b.x * kBrickSize, b.y * kBrickSize, b.z * kBrickSize};
    for (int z = box.lo.z; z < box.hi.z; ++z)
      for (int y = box.lo.y; y < box.hi.y; ++y)
        rows(y, z, box.lo.x, box.hi.x, d + ((z - o.z) * kPaddedSize + (y - o.y)) * kPaddedSize + (box.lo.x - o.x));
  };
  // One z slab of bricks at a time: a sparse field's empty bricks are dropped
  // before the next slab reuses their slots, so memory follows what is stored.
  const Bounds3i bricks = bricksTouching(r);
  std::vector<Vec3i> slab;
  for (int bz = bricks.lo.z; bz < bricks.hi.z; ++bz) {
    slab.clear();
    for (int by = bricks.lo.y; by < bricks.hi.y; ++by)
      for (int bx = bricks.lo.x; bx < bricks.hi.x; ++bx) slab.push_back({bx, by, bz});
    writeBricks(slab, write, r);
  }
}

void BrickVolume::fill(const std::function<float(int, int, int)>& value, Bounds3i region) {
  fillRows(
      [&](int y, int z, int x0, int x1, float* out) {
        for (int x = x0; x < x1; ++x) out[x - x0] = value(x, y, z);
      },
      region);
}

}  // namespace farm
