// Volume sampling, apart from the renderer (after Open VKL): the ray caster
// asks a sampler for values and never reads voxels itself.
//
// Samplers are small value types dispatched statically: the ray caster is a
// template over them, so the inner loop has no virtual call and no branch for
// effects that are off.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "farm/job/job_spec.h"
#include "farm/volume/brick_volume.h"

namespace farm {

// Trilinear interpolation in one padded brick; (fx, fy, fz) in [0, 1] within cell (cx, cy, cz).
inline float trilinearInBrick(const float* d, int cx, int cy, int cz, float fx, float fy, float fz) {
  constexpr int sy = kPaddedSize, sz = kPaddedSize * kPaddedSize;
  const float* c = d + (cz * sz + cy * sy + cx);
  const float c00 = c[0] + (c[1] - c[0]) * fx;
  const float c10 = c[sy] + (c[sy + 1] - c[sy]) * fx;
  const float c01 = c[sz] + (c[sz + 1] - c[sz]) * fx;
  const float c11 = c[sz + sy] + (c[sz + sy + 1] - c[sz + sy]) * fx;
  const float c0 = c00 + (c10 - c00) * fy;
  const float c1 = c01 + (c11 - c01) * fy;
  return c0 + (c1 - c0) * fz;
}

// A point in index space, split into its cell (floor) and the fraction in it.
struct CellPoint {
  int cx, cy, cz;    // floor of the position
  float fx, fy, fz;  // position - floor, in [0, 1)
  // For p >= 0 (inside the volume) truncation is the floor, and much cheaper
  // than floorf without SSE4.1.
  static CellPoint ofNonNegative(Vec3f p) {
    const int x = int(p.x), y = int(p.y), z = int(p.z);
    return {x, y, z, p.x - float(x), p.y - float(y), p.z - float(z)};
  }
  Vec3i brick() const { return {cx >> 3, cy >> 3, cz >> 3}; }
};

// A point of the index domain [-1/2, dims - 1/2] moved to where its value is
// reconstructed: clamped to the voxel centres [0, dims - 1] (the outer half
// voxel takes the value of the face). Also keeps p >= 0 for ofNonNegative.
inline Vec3f clampToVoxelCentres(Vec3f p, Vec3f hi) {
  return {std::min(std::max(p.x, 0.0f), hi.x), std::min(std::max(p.y, 0.0f), hi.y), std::min(std::max(p.z, 0.0f), hi.z)};
}

// Any point of a sampler's volume: clamped to the voxel centres (so that
// gradients at a face see the face's values, not the background beyond it),
// then sampled in the brick of floor(p).
template <class S>
float sampleAnywhere(const S& s, Vec3f p) {
  const CellPoint c = CellPoint::ofNonNegative(clampToVoxelCentres(p, toFloat(s.v->info().dims - Vec3i{1, 1, 1})));
  return s.inBrick(s.v->brickId(c.brick()), c);
}

// Each sampler names its reconstruction: the inner loop's vector fetch
// (volume_fetch-inl.h) implements each one and compiles no other.
struct TrilinearSampler {
  static constexpr Interpolation kInterpolation = Interpolation::Trilinear;
  const BrickVolume* v;
  // Value at p whose cell lies in brick `id` (-1: background).
  float inBrick(int32_t id, const CellPoint& c) const {
    if (id < 0) return v->info().background;
    return trilinearInBrick(v->brickData(id), c.cx & 7, c.cy & 7, c.cz & 7, c.fx, c.fy, c.fz);
  }
  // Value at any point of the loaded region (used for gradients).
  float anywhere(Vec3f p) const { return sampleAnywhere(*this, p); }
};

struct NearestSampler {
  static constexpr Interpolation kInterpolation = Interpolation::Nearest;
  const BrickVolume* v;
  float inBrick(int32_t id, const CellPoint& c) const {
    if (id < 0) return v->info().background;
    // The nearest voxel of the cell's 8 corners; the padding holds the + side.
    const int x = (c.cx & 7) + (c.fx >= 0.5f), y = (c.cy & 7) + (c.fy >= 0.5f), z = (c.cz & 7) + (c.fz >= 0.5f);
    return v->brickData(id)[(z * kPaddedSize + y) * kPaddedSize + x];
  }
  float anywhere(Vec3f p) const { return sampleAnywhere(*this, p); }
};

// What the ray caster sees of a frame's volume, per brick: a handle to the
// brick, the value range it can produce, and samples in it.
template <class S>
struct OneStep {
  S s;
  static constexpr bool kBlend = false;
  struct Brick {
    int32_t id;
    Vec3i cell;
  };
  Brick brick(Vec3i b) const { return {s.v->brickId(b), b}; }
  // What a pre-integrated piece's ends can read (BrickVolume::reachRange).
  void reachRange(Brick r, int reach, float& lo, float& hi) const { s.v->reachRange(r.cell, reach, lo, hi); }
  void range(Brick r, float& lo, float& hi) const {
    if (r.id < 0) lo = hi = s.v->info().background;
    else lo = s.v->brickMin(r.id), hi = s.v->brickMax(r.id);
  }
  float anywhere(Vec3f p) const { return s.anywhere(p); }
  const VolumeInfo& info() const { return s.v->info(); }
};

// Two time steps blended linearly, (1 - w) a + w b (the time-blend effect).
template <class S>
struct TwoSteps {
  S a, b;
  float w;
  static constexpr bool kBlend = true;
  struct Brick {
    int32_t ia, ib;
    Vec3i cell;
  };
  Brick brick(Vec3i q) const { return {a.v->brickId(q), b.v->brickId(q), q}; }
  void reachRange(Brick r, int reach, float& lo, float& hi) const {
    float la, ha, lb, hb;
    a.v->reachRange(r.cell, reach, la, ha);
    b.v->reachRange(r.cell, reach, lb, hb);
    lo = std::fmin(la, lb);  // a blend stays within the hull of both ranges
    hi = std::fmax(ha, hb);
  }
  void range(Brick r, float& lo, float& hi) const {
    const float la = r.ia < 0 ? a.v->info().background : a.v->brickMin(r.ia);
    const float ha = r.ia < 0 ? a.v->info().background : a.v->brickMax(r.ia);
    const float lb = r.ib < 0 ? b.v->info().background : b.v->brickMin(r.ib);
    const float hb = r.ib < 0 ? b.v->info().background : b.v->brickMax(r.ib);
    lo = std::fmin(la, lb);  // a blend stays within the hull of both ranges
    hi = std::fmax(ha, hb);
  }
  float anywhere(Vec3f p) const { return a.anywhere(p) * (1 - w) + b.anywhere(p) * w; }
  // Both steps share dims, spacing and the normalisation range (the series' range).
  const VolumeInfo& info() const { return a.v->info(); }
};

}  // namespace farm
