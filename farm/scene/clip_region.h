// Clip planes and cut-away boxes as one region of index space that is kept:
// the intersection of the planes' kept half-spaces minus the cut-away boxes.
// The volume and the surfaces are clipped by the same region, and along a
// ray by the same spans, so a sample and a surface hit at one t agree.
//
// A value type built once per job (fromScene); no state per frame. With no
// clip plane and no cut-away it is empty() and the ray caster has no clipping
// stage at all.
#pragma once

#include <string>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/core/vec.h"
#include "farm/job/scene_spec.h"
#include "farm/volume/brick_volume.h"

namespace farm {

// Kept where dot(normal, p) >= offset.
struct HalfSpace {
  Vec3f normal;
  float offset = 0;
  bool keeps(Vec3f p) const { return dot(normal, p) >= offset; }
};

// A span [t0, t1) of a ray.
struct RaySpan {
  float t0, t1;
};

class ClipRegion {
 public:
  ClipRegion() = default;
  ClipRegion(std::vector<HalfSpace> planes, std::vector<Bounds3f> cutAways);
  // The job's clip planes and cut-aways in index space of `info`'s volume.
  static ClipRegion fromScene(const SceneSpec& scene, const VolumeInfo& info);

  bool empty() const { return planes_.empty() && cutAways_.empty(); }
  const std::vector<HalfSpace>& planes() const { return planes_; }
  const std::vector<Bounds3f>& cutAways() const { return cutAways_; }

  // p in index space. A cut-away removes lo <= p < hi.
  bool keeps(Vec3f p) const;

  // The kept parts of the index-space ray o + t d within [t0, t1), sorted and
  // disjoint, replacing `spans`. The span ends depend on the ray alone (never on
  // t0, t1), so renderers that share a ray but not a segment agree on them.
  void keptSpans(Vec3f o, Vec3f d, float t0, float t1, std::vector<RaySpan>& spans) const;

  // True when nothing of `box` (index space) is kept: the planes leave no
  // volume of it, or a single cut-away covers all that they leave. Returns in
  // `culprit` the index of the plane (0..) or cut-away (planes().size() + i)
  // that removed the last of it.
  bool removesAll(const Bounds3f& box, int* culprit = nullptr) const;

  std::string toString() const;

 private:
  std::vector<HalfSpace> planes_;
  std::vector<Bounds3f> cutAways_;
};

}  // namespace farm
