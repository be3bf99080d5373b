// The surfaces of one frame as an Embree scene, and the one query the ray
// caster needs: every surface hit on a segment of a ray, front to back.
//
// Segment-exact: a hit at t belongs to the segment [t0, t1) that contains t,
// half-open. Renderers of a render group that split a ray into adjacent
// segments (each its own) therefore report every hit exactly once between
// them, never twice and never not at all, and sort-last compositing of their
// partial images equals one renderer's image. The hit's t is Embree's, which
// depends on the ray and the primitive only.
//
// Clipping: hits on `clipped` surfaces are kept only inside the clip region's
// spans of the ray (ClipRegion::keptSpans, the spans the volume is clipped by).
//
// Embree's headers stay in surface_scene.cpp.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/core/vec.h"
#include "farm/render/camera.h"
#include "farm/render/march_counters.h"
#include "farm/scene/clip_region.h"
#include "farm/scene/scene_coordinates.h"
#include "farm/surfaces/triangle_mesh.h"

namespace farm {

// One surface of the scene: a mesh or tubes (world space) and how it looks.
struct Surface {
  std::shared_ptr<const TriangleMesh> mesh;
  std::shared_ptr<const TubeSet> tubes;
  Color color{1, 1, 1};
  float opacity = 1;      // of one crossing
  bool clipped = true;    // false: clip planes and cut-aways leave it whole (the outline)
  std::string name;       // for logs: "isosurface 0.5", "mesh wing.obj", "outline"
};

struct SurfaceHit {
  float t = 0;          // world distance along the ray
  Vec3f normal;         // world space, unit; either orientation (shade two-sided)
  Color color;          // straight colour
  float opacity = 0;    // of this crossing, [0, 1]
  uint32_t surface = 0; // index into the scene's surfaces
};

struct SurfaceSceneOptions {
  ClipRegion clip;         // index space; empty: nothing clipped
  IndexToWorld frame;      // takes hit points to index space for clipping
  std::optional<Bounds3f> cull;  // world: build only primitives whose bounds meet this box
};

struct RawHit;        // surface_scene.cpp
struct QueryContext;

class SurfaceScene {
 public:
  SurfaceScene(std::vector<Surface> surfaces, SurfaceSceneOptions options);
  ~SurfaceScene();
  SurfaceScene(const SurfaceScene&) = delete;
  SurfaceScene& operator=(const SurfaceScene&) = delete;

  bool empty() const { return primitives_ == 0; }
  size_t primitives() const { return primitives_; }  // triangles and tube segments built
  const std::vector<Surface>& surfaces() const { return surfaces_; }
  // The world box of the surfaces (every mesh position, the tubes with their
  // radius, the culled primitives too), grown by a hair for rounding: a ray
  // that misses it hits none of them. Taken once, when the scene is built.
  const Bounds3f& bounds() const { return bounds_; }
  // Embree's allocations for this scene plus the normals kept for shading.
  size_t memoryBytes() const;

  // Every hit of the world ray with t0 <= t < t1, sorted by t, up to and
  // including the first opaque one (opacity 1): what lies behind it cannot
  // be seen. Replaces `hits`. Thread-safe; counts surfaceCalls (one per call
  // on a non-empty scene) and surfaceHits (hits returned).
  void intersect(const Ray& ray, float t0, float t1, std::vector<SurfaceHit>& hits, MarchCounters& stats) const;
  // The same query for n <= kPacket rays at once (Embree's rtcIntersect16),
  // ray r's hits into hits[r]; a ray with !(t0 < t1) gets none and is not counted.
  static constexpr int kPacket = 16;
  void intersectPacket(const Ray* rays, const float* t0, const float* t1, int n, std::vector<SurfaceHit>* hits,
                       MarchCounters& stats) const;

 private:
  using RawHits = std::vector<RawHit>;
  void prepare(QueryContext& ctx, int r, const Ray& ray, float t0, float t1, RawHits& raw,
               std::vector<RaySpan>& spans) const;
  void collect(RawHits& raw, float opaqueT, float t0, std::vector<SurfaceHit>& hits, MarchCounters& stats) const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<Surface> surfaces_;
  Bounds3f bounds_;
  size_t primitives_ = 0;
};

}  // namespace farm
