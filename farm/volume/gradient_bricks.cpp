#include "farm/volume/gradient_bricks.h"

#include <sys/mman.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <new>

namespace farm {

namespace {

// 2^k in double, exactly, for |k| <= 1022 (ldexp without the libm call).
double powerOfTwo(int k) {
  const uint64_t bits = uint64_t(1023 + k) << 52;
  double d;
  std::memcpy(&d, &bits, sizeof d);
  return d;
}

// 2^k in float, exactly, for -127 <= k <= 127 (2^-127 is subnormal).
float powerOfTwoF(int k) {
  const uint32_t bits = k >= -126 ? uint32_t(127 + k) << 23 : 0x00400000u;
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

// The exponent e of the word for a largest component m > 0 (finite): m / 2^e
// in [128, 255.5). A normal float's exponent field is frexp's k - 1.
int exponentOf(float m) {
  uint32_t bits;
  std::memcpy(&bits, &m, sizeof bits);
  int k = int(bits >> 23);  // the sign is 0
  if (k == 0) std::frexp(m, &k);  // subnormal
  else k -= 126;
  int e = k - 8;
  if (double(m) * powerOfTwo(-e) >= 255.5) ++e;
  return e;
}

}  // namespace

uint32_t GradientBricks::encode(Vec3f g, int low) {
  constexpr int kMax = (1 << (kMantissaBits - 1)) - 1;
  float c[3], m = 0;
  for (int a = 0; a < 3; ++a) {
    c[a] = std::isnan(g[a]) ? 0.0f : g[a];
    m = std::max(m, std::fabs(c[a]));
  }
  if (m == 0) return 0;
  // Beyond the range's largest gradient (values outside the range): saturated.
  const int e = std::isinf(m) ? low + kTopExponent : std::min(std::max(exponentOf(m), low), low + kTopExponent);
  uint32_t word = uint32_t(e - low) << (3 * kMantissaBits);
  // In float, with the same words as in double (c 2^-e is exact wherever it
  // can round to a mantissa other than 0: |c 2^-e| >= 0.5 is a normal float;
  // q - trunc(q) is exact for |q| <= 255), and without a branch on the sign:
  // encode was half the channel's build (perf), this form ~18 % faster.
  const float scale = powerOfTwoF(-e);  // -e in [-127, 126]
  for (int a = 0; a < 3; ++a) {
    const float q = std::min(std::max(c[a] * scale, float(-kMax)), float(kMax));
    // lround: half away from zero.
    const float t = std::trunc(q), f = q - t;
    const int32_t r = int32_t(t) + (f >= 0.5f) - (f <= -0.5f);
    word |= (uint32_t(r) & ((1u << kMantissaBits) - 1)) << ((2 - a) * kMantissaBits);
  }
  return word;
}

Vec3f GradientBricks::decode(uint32_t word, int low) {
  const float scale = std::ldexp(1.0f, int(word >> (3 * kMantissaBits)) + low);
  Vec3f g;
  for (int a = 0; a < 3; ++a) {
    // The mantissa's 9 bits to the top, then back with the sign (arithmetic shift).
    const int32_t q = int32_t(word << (32 - (3 - a) * kMantissaBits)) >> (32 - kMantissaBits);
    g[a] = float(q) * scale;
  }
  return g;
}

namespace {

// True when brick b or one of its 26 neighbours is stored: only then can its
// padded gradient differ from zero.
bool nearStored(const BrickVolume& v, Vec3i b) {
  const Vec3i grid = v.brickGrid();
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const Vec3i q{b.x + dx, b.y + dy, b.z + dz};
        if (q.x >= 0 && q.y >= 0 && q.z >= 0 && q.x < grid.x && q.y < grid.y && q.z < grid.z && v.brickId(q) >= 0)
          return true;
      }
  return false;
}

size_t pageBytes() {
  static const size_t page = size_t(sysconf(_SC_PAGESIZE));
  return page;
}

}  // namespace

GradientBricks::GradientBricks(const BrickVolume& v) : grid_(v.brickGrid()) {
  const VolumeInfo& info = v.info();
  // The largest gradient the value range allows (the same on every renderer):
  // its exponent is the word's top one.
  {
    const double span = double(std::max(info.valueMax, info.background)) - double(std::min(info.valueMin, info.background));
    const double largest = span / double(minComponent(info.spacing));
    low_ = !(largest > 0) ? -126 : !std::isfinite(float(largest)) ? 96 : exponentOf(float(largest)) - kTopExponent;
    low_ = std::min(std::max(low_, -126), 96);  // 2^(e + low) a normal float for every e
  }
  ids_.assign(size_t(grid_.volume()), -1);
  built_.assign(size_t(grid_.volume()), 0);
  // Room for every brick that can be stored, as address space: mapped
  // pages are only backed as bricks are written (4 KiB pages: the THP advice
  // measured slower, 11c4014), and the pool never moves.
  for (int z = 0; z < grid_.z; ++z)
    for (int y = 0; y < grid_.y; ++y)
      for (int x = 0; x < grid_.x; ++x) capacity_ += nearStored(v, {x, y, z});
  if (capacity_ > 0) {
    void* p = mmap(nullptr, capacity_ * kBrickFloats * sizeof(float), PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS,
                   -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    pool_ = static_cast<float*>(p);
  }
}

GradientBricks::~GradientBricks() {
  if (pool_) munmap(pool_, capacity_ * kBrickFloats * sizeof(float));
}

size_t GradientBricks::memoryBytes() const {
  const size_t page = pageBytes();
  const size_t touched = (stored_ * kBrickFloats * sizeof(float) + page - 1) / page * page;
  return touched + ids_.size() * sizeof(int32_t) + built_.size() * sizeof(uint8_t);
}

size_t GradientBricks::build(const BrickVolume& v, const std::vector<Vec3i>& bricks) {
  // The bricks asked for the first time, in the order given.
  std::vector<Vec3i> todo;
  for (const Vec3i b : bricks) {
    uint8_t& done = built_[gridIndex(b)];
    if (done) continue;
    done = 1;
    ++builtCount_;
    if (nearStored(v, b)) todo.push_back(b);
  }
  // In chunks: computed in parallel into a scratch, then the ones not zero
  // appended to the pool in order (a pool slot is written only for a brick
  // kept, so the pages touched are the bricks stored).
  constexpr size_t kChunk = 512;
  std::vector<float> scratch(std::min(todo.size(), kChunk) * kBrickFloats);
  std::vector<uint8_t> nonZero(kChunk);
  for (size_t first = 0; first < todo.size(); first += kChunk) {
    const size_t n = std::min(kChunk, todo.size() - first);
    tbb::parallel_for(size_t(0), n, [&](size_t i) { nonZero[i] = compute(v, todo[first + i], scratch.data() + i * kBrickFloats); });
    for (size_t i = 0; i < n; ++i) {
      if (!nonZero[i]) continue;
      std::copy_n(scratch.data() + i * kBrickFloats, kBrickFloats, pool_ + stored_ * kBrickFloats);
      ids_[gridIndex(todo[first + i])] = int32_t(stored_++);
    }
  }
  return todo.size();
}

bool GradientBricks::compute(const BrickVolume& v, Vec3i b, float* out) const {
  const VolumeInfo& info = v.info();
  const Vec3i n = info.dims;
  const float background = info.background;
  const float* const pool = v.pool();
  const auto clampTo = [](int i, int hi) { return std::min(std::max(i, 0), hi - 1); };
  // The voxels [8b - 1, 8b + 9] of every axis (clamped into the volume): a
  // padded voxel and its two neighbours on each axis. Per axis, block
  // index i holds voxel clamp(8b - 1 + i): in brick b + brick[i] - 1 (one
  // of three), at local[i] (as BrickVolume::voxel reads it).
  constexpr int kBlock = kPaddedSize + 2;
  int brick[3][kBlock], local[3][kBlock];
  for (int a = 0; a < 3; ++a)
    for (int i = 0; i < kBlock; ++i) {
      const int p = clampTo(b[a] * kBrickSize - 1 + i, n[a]);
      brick[a][i] = p / kBrickSize - b[a] + 1, local[a][i] = p % kBrickSize;
    }
  float block[kBlock][kBlock][kBlock];
  for (int k = 0; k < kBlock; ++k)
    for (int j = 0; j < kBlock; ++j) {
      // The row's (up to) three bricks along x.
      const float* rows[3] = {nullptr, nullptr, nullptr};
      for (int d = 0; d < 3; ++d) {
        const Vec3i q{b.x + d - 1, b.y + brick[1][j] - 1, b.z + brick[2][k] - 1};
        if (q.x < 0 || q.x >= grid_.x) continue;
        const int32_t id = v.brickId(q);
        if (id >= 0) rows[d] = pool + size_t(id) * kPaddedVoxels + (local[2][k] * kPaddedSize + local[1][j]) * kPaddedSize;
      }
      for (int i = 0; i < kBlock; ++i) {
        const float* row = rows[brick[0][i]];
        block[k][j][i] = row ? row[local[0][i]] : background;
      }
    }
  // Per axis and padded voxel l: the block indices of the voxel clamped
  // into the volume and of its neighbours, clamped too (at a face the
  // difference is one-sided, v(n - 1) - v(n - 2), as the clamped samples are).
  int mid[3][kPaddedSize], up[3][kPaddedSize], down[3][kPaddedSize];
  for (int a = 0; a < 3; ++a)
    for (int l = 0; l < kPaddedSize; ++l) {
      const int origin = b[a] * kBrickSize - 1, c0 = clampTo(b[a] * kBrickSize + l, n[a]);
      mid[a][l] = c0 - origin, up[a][l] = clampTo(c0 + 1, n[a]) - origin, down[a][l] = clampTo(c0 - 1, n[a]) - origin;
    }
  bool any = false;
  for (int lz = 0; lz < kPaddedSize; ++lz)
    for (int ly = 0; ly < kPaddedSize; ++ly)
      for (int lx = 0; lx < kPaddedSize; ++lx) {
        const int x = mid[0][lx], y = mid[1][ly], z = mid[2][lz];
        const Vec3f g{(block[z][y][up[0][lx]] - block[z][y][down[0][lx]]) / info.spacing.x,
                      (block[z][up[1][ly]][x] - block[z][down[1][ly]][x]) / info.spacing.y,
                      (block[up[2][lz]][y][x] - block[down[2][lz]][y][x]) / info.spacing.z};
        const uint32_t word = encode(g, low_);
        std::memcpy(out + size_t((lz * kPaddedSize + ly) * kPaddedSize + lx), &word, sizeof word);
        any = any || word != 0;
      }
  return any;
}

}  // namespace farm
