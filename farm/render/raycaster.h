// The ray caster: front-to-back emission-absorption over a brick volume.
//
// Pieces of the global ray grid (ray_grid.h) are classified at their
// midpoint or, pre-integrated, from their two ends; a piece is taken by the
// renderer that owns the brick of its midpoint, so the ranks of a render
// group take disjoint piece sets whose union is the 1-rank set: their partial
// images composite to the 1-rank image within rounding.
//
// The pipeline is specialised at compile time for what the job declares
// (interpolation, time blending, classification, shading, surfaces, one
// image or N opacity maps: pipelines.h): an effect that is off has no code in
// the inner loop (packet_marcher-inl.h, one loop at every SIMD width).
#pragma once

#include <string>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/image/image.h"
#include "farm/job/job_spec.h"
#include "farm/render/camera.h"
#include "farm/render/render_stats.h"
#include "farm/scene/clip_region.h"
#include "farm/shading/light_volume.h"
#include "farm/surfaces/surface_scene.h"
#include "farm/transfer/transfer_table.h"
#include "farm/volume/brick_volume.h"

namespace farm {

// How transparent bricks are skipped: jumping over them one by one (BrickDda,
// the default), through an Embree BVH of the visible ones (EmbreeBvh), or not
// at all (None, the reference). Measured on an idle machine
// (bench_space_skipping, docs/benchmarks.md): BrickDda is the fastest on dense
// and sparse data alike; the BVH costs 1.4-2x more.
enum class SpaceSkipping { BrickDda, EmbreeBvh, None };

struct RenderSettings {
  float step = 0.5f;               // voxels
  float earlyTermination = 0.998f;  // accumulated opacity
  Interpolation interpolation = Interpolation::Trilinear;
  Classification classification = Classification::Point;  // PreIntegrated needs TransferTable::preIntegrate()
  Shading shading = Shading::None;
  Gradient gradient = Gradient::CentralDifferences;  // shading's normal (docs/rendering.md, "Gradients")
  SpaceSkipping skipping = SpaceSkipping::BrickDda;
  int tileSize = 16;
  // The inner loop's width (raycaster_simd.h): "" the best this CPU runs
  // (SIMD packets), "scalar" the reference (one ray at a time), or a vector
  // target ("AVX3", "AVX2", "SSE4"); farm-render --marcher. A frame whose pool
  // does not fit the packets' 32-bit offsets renders with the reference.
  std::string marcher;

  static RenderSettings fromJob(const JobSpec& job);
};

// The volume of one frame: one time step, or two blended (time-blend effect).
struct FrameVolume {
  const BrickVolume* a = nullptr;
  const BrickVolume* b = nullptr;  // only with time blending
  float blend = 0;                 // weight of b
};

// The scene effects of one frame (docs/effects.md), from what the job
// declares: the default declares nothing, and then the loop has no code for
// any of them. Pointers stay owned by the caller.
struct FrameEffects {
  const ClipRegion* clip = nullptr;        // clip planes and cut-aways; null or empty: none
  const SurfaceScene* surfaces = nullptr;  // null or empty: no surfaces
  LightSpec light;                          // lights shaded volume samples and surfaces
  const LightVolume* shadows = nullptr;     // shadows of the scene light; null: none
};

// Voxels a renderer needs beyond the bricks it owns (its ghost layer): one for
// trilinear cells, two when gradients are taken by central differences, and
// half a step more for the ends of pre-integrated pieces.
int ghostVoxels(const RenderSettings& s);

// Renders the bricks in `owned` (brick coordinates; default: all) into a
// partial image covering their screen rectangle. Adds to `stats`. The image
// borrows `into` when its rect fits there (a compositor's shared memory).
PartialImage renderPartial(const FrameVolume& volume, const Camera& camera, const TransferTable& tf,
                           const RenderSettings& settings, const Bounds3i& owned, RenderStats& stats,
                           const FrameEffects& effects = {}, PixelMemory into = {});

// The whole volume: renderPartial over all bricks.
PartialImage render(const FrameVolume& volume, const Camera& camera, const TransferTable& tf,
                    const RenderSettings& settings, RenderStats& stats, const FrameEffects& effects = {});

// N opacity maps in one pass (sample images): map i is the accumulated
// opacity under maps[i] (colour = alpha, white), equal to renderPartial with
// maps[i] alone. One brick walk and one set of values per piece; a ray ends
// when every map has terminated. Shading does not apply (opacity only).
// With `halfOpacityDepth` also, per map and pixel of the map's rect
// (row-major), the ray distance from the eye at which that map's opacity
// first reaches 0.5, or -1. Exact for a whole volume only: a box behind
// others cannot know the opacity in front of it.
// Clip planes and cut-aways (`clip`) apply to the maps as to the volume; surfaces
// and lights do not (a map is data of its curve alone).
std::vector<PartialImage> renderMaps(const FrameVolume& volume, const Camera& camera,
                                     const std::vector<TransferTable>& maps, const RenderSettings& settings,
                                     const Bounds3i& owned, RenderStats& stats,
                                     std::vector<std::vector<float>>* halfOpacityDepth = nullptr,
                                     const ClipRegion* clip = nullptr);

}  // namespace farm
