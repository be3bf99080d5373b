// The gradient channel of a brick volume (docs/rendering.md, "Gradients"):
// per brick, the central-difference gradient at each of its padded voxels,
//   g_a(i) = (v(min(i + 1, n - 1)) - v(max(i - 1, 0))) / spacing_a,
// packed into one 32-bit word per voxel and stored like the values (9^3 per
// brick), so that shading reads it by the same 8-corner gathers as the value
// and interpolates it in the sample's own cell with the sample's own weights.
//
// Why this is central differences of the reconstruction: a shift by one
// voxel along an axis keeps a point's fractions in its cell, and trilinear
// (or nearest) interpolation is linear in the voxel values, so
// f(p + e_a) - f(p - e_a) is the interpolation of the voxels' differences
// v(i + 1) - v(i - 1). At the volume's faces the samples clamp to the voxel
// centres, and the clamped differences above give the same (for p in the
// last cell, f(p + e_a) = v(n - 1) and (1 - t) g(n - 2) + t g(n - 1) =
// v(n - 1) - f(p - e_a)).
//
// The word: a shared exponent (5 bits) and three signed 9-bit mantissas,
//   g_a = m_a 2^(e + low),  |m_a| <= 255,  the largest |m_a| >= 128,
// so each voxel's gradient keeps 8 bits relative to its own largest
// component (direction within ~0.2 degrees), and 32 octaves below the largest
// gradient the volume's value range allows (low comes from the range and the
// spacing, the same on every renderer). Decoding is exact in float, so every
// width of the loop interpolates the same numbers.
//
// Bricks whose padded gradient is zero everywhere (background all around)
// are not stored. Built per brick on first need: a frame builds the bricks
// it shades (its renderer's bricks that its transfer function does not make
// transparent), before its march, in parallel over them, and keeps them with
// the step; a later frame (another view's split, another table) adds the
// ones it lacks. A brick's words depend on its voxels and the range only, so
// they are the same whichever frame builds them. The pool's address space is
// reserved once for every brick that can have a gradient, so it never moves
// (lanes read it while nothing builds); only the pages of bricks stored are
// touched.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "farm/core/vec.h"
#include "farm/volume/brick_volume.h"

namespace farm {

class GradientBricks {
 public:
  // Per brick: one word per padded voxel, kept in floats (their bits) so
  // that the value's gathers read it.
  static constexpr int kBrickFloats = kPaddedVoxels;
  static constexpr int kMantissaBits = 9, kExponentBits = 5;
  // The word's largest exponent (above `low`): the range's largest gradient.
  static constexpr int kTopExponent = (1 << kExponentBits) - 1;

  // Nothing built yet: the exponent, the ids and the pool's address space.
  explicit GradientBricks(const BrickVolume& volume);
  ~GradientBricks();
  GradientBricks(const GradientBricks&) = delete;
  GradientBricks& operator=(const GradientBricks&) = delete;

  // Builds the bricks of `bricks` (of `volume`, the one constructed from)
  // not built yet, in parallel over them. Returns how many it computed (a
  // brick with no stored brick around it is zero without computing). Not
  // concurrent with itself or with readers: BrickVolume::buildGradients
  // serialises it, and frames call it before their march.
  size_t build(const BrickVolume& volume, const std::vector<Vec3i>& bricks);

  // The packed word of gradient g, exponent `low` as above (NaN components are 0).
  static uint32_t encode(Vec3f g, int low);
  static Vec3f decode(uint32_t word, int low);

  // -1 when the brick's gradient is zero everywhere, or not built (then no
  // frame reads it).
  int32_t brickId(Vec3i b) const { return ids_[gridIndex(b)]; }
  bool built(Vec3i b) const { return built_[gridIndex(b)] != 0; }
  // For vector code: the pool (brick id i at i * kBrickFloats) and the ids of the grid, x fastest.
  const float* pool() const { return pool_; }
  const int32_t* brickIds() const { return ids_.data(); }
  // 2^low scales the mantissas at exponent 0.
  int lowExponent() const { return low_; }
  size_t storedBricks() const { return stored_; }
  size_t builtBricks() const { return builtCount_; }
  // What is held: the pool's pages the stored bricks touched (the rest of
  // its reservation is address space only), the ids and the built flags.
  size_t memoryBytes() const;

 private:
  size_t gridIndex(Vec3i b) const { return (size_t(b.z) * grid_.y + b.y) * grid_.x + b.x; }
  // Brick b's words into out (kBrickFloats); false when every word is 0.
  bool compute(const BrickVolume& volume, Vec3i b, float* out) const;
  Vec3i grid_;
  int low_ = 0;
  std::vector<int32_t> ids_;
  std::vector<uint8_t> built_;
  float* pool_ = nullptr;  // mapped, kBrickFloats per brick that can have a gradient
  size_t capacity_ = 0, stored_ = 0, builtCount_ = 0;
};

}  // namespace farm
