// Empty-space skipping through a BVH: Embree over the boxes of the bricks
// that the frame's transfer function does not make transparent. For a ray it
// gives the sorted, merged spans [t0, t1] that cross such bricks; the ray
// caster samples only there. The alternative to jumping brick by brick
// (SpaceSkipping::BrickDda); bench/bench_space_skipping.cpp compares them.
// Embree's header stays in brick_intervals.cpp.
#pragma once

#include <memory>
#include <utility>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/core/vec.h"

namespace farm {

class BrickIntervals {
 public:
  // Boxes in index space (VolumeInfo::sampleRegion of each brick).
  explicit BrickIntervals(std::vector<Bounds3f> boxes);
  ~BrickIntervals();
  BrickIntervals(const BrickIntervals&) = delete;
  BrickIntervals& operator=(const BrickIntervals&) = delete;

  // Spans of the index-space ray o + t d within [tmin, tmax], sorted and merged.
  void intersect(Vec3f o, Vec3f d, float tmin, float tmax, std::vector<std::pair<float, float>>& spans) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace farm
