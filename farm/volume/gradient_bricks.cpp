#include "farm/volume/gradient_bricks.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace farm {

namespace {

// The exponent e of the word for a largest component m > 0: m / 2^e in [128, 255.5).
int exponentOf(float m) {
  int k = 0;
  std::frexp(m, &k);
  int e = k - 8;
  if (std::ldexp(double(m), -e) >= 255.5) ++e;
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
  for (int a = 0; a < 3; ++a) {
    const double q = std::min(std::max(std::ldexp(double(c[a]), -e), double(-kMax)), double(kMax));
    word |= (uint32_t(int32_t(std::lround(q))) & ((1u << kMantissaBits) - 1)) << ((2 - a) * kMantissaBits);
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

GradientBricks::GradientBricks(const BrickVolume& v) : grid_(v.brickGrid()) {
  const VolumeInfo& info = v.info();
  const Vec3i n = info.dims;
  // The largest gradient the value range allows (the same on every renderer):
  // its exponent is the word's top one.
  {
    const double span = double(std::max(info.valueMax, info.background)) - double(std::min(info.valueMin, info.background));
    const double largest = span / double(minComponent(info.spacing));
    low_ = !(largest > 0) ? -126 : !std::isfinite(float(largest)) ? 96 : exponentOf(float(largest)) - kTopExponent;
    low_ = std::min(std::max(low_, -126), 96);  // 2^(e + low) a normal float for every e
  }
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
  std::vector<float> all(candidates.size() * kBrickFloats);  // the words' bits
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
          Vec3f g;
          for (int a = 0; a < 3; ++a) {
            Vec3i hi = c0, lo = c0;
            hi[a] += 1, lo[a] -= 1;
            g[a] = (at(hi) - at(lo)) / info.spacing[a];
          }
          const uint32_t word = encode(g, low_);
          std::memcpy(out + o, &word, sizeof word);
          any = any || word != 0;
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
