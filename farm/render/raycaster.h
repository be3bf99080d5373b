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
  Gradient gradient = EffectsSpec{}.gradient;  // shading's normal (docs/rendering.md, "Gradients")
  SpaceSkipping skipping = SpaceSkipping::BrickDda;
  int tileSize = 16;
  // The inner loop's width (raycaster_simd.h): "" the best this CPU runs
  // (SIMD packets), "scalar" the reference (one ray at a time), or a vector
  // target ("AVX3", "AVX2", "SSE4"); farm-render --marcher. A frame whose pool
  // does not fit the packets' 32-bit offsets renders with the reference.
  std::string marcher;
  // Only these pixels of the frame are marched; the rest stay transparent.
  // Empty: every pixel. A ray's result does not depend on the rays marched
  // beside it, so a frame cut into windows across ranks that each hold the
  // whole volume is the one-rank frame, pixel for pixel (worker/groups/frame_stripes.h).
  std::vector<Rect2i> only;
  // Pre-integration skips a brick from the whole ranges of its neighbours
  // (their min and max, read from no voxel) instead of the voxels its pieces'
  // ends can reach (BrickVolume::reachRange: a table over the whole volume per
  // reach, built on first use, 40-65 ms a rank on Taylor-Green 256^3). Fewer
  // bricks are skipped, none that adds anything: the same image, a few more
  // samples. For small renders that would pay the table for a few thousand
  // rays: the accuracy estimate's (docs/accuracy.md, "How the estimate works").
  bool wholeBrickReach = false;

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

// What a viewer needs of one map at one pixel to composite the maps in depth
// order (the samples job's depth layers, docs/explorer.md "Layers"): the
// map's optical depth, how much of it lies in its first run (the pieces of
// opacity above MapLayers::runOpacity, from the first such piece to the
// next one below it), the opacity-weighted mean ray distance of that run and
// of the rest, and the mean hat weights of the map's colour node's
// neighbours, weighted by what each piece adds to the map's opacity (where
// the material the map shows sits between the nodes).
struct MapLayer {
  float tau = 0;          // -ln T over the whole ray (from double; +inf where T is 0)
  float runTau = 0;       // -ln T where the first run ends (0: no run)
  float runDepth = -1;    // ray distance from the eye; -1: no piece
  float restDepth = -1;
  float up = 0, down = 0;  // weights of the next and the previous node, in [0, 1]
};
struct MapLayers {
  // In: each map's colour node (normalised value), the inverse of the nodes'
  // spacing, and the per-piece opacity above which a piece belongs to a run.
  std::vector<float> nodes;
  float nodeScale = 1;
  double runOpacity = 0;
  // Out: per map, per pixel of the maps' rect (row-major).
  std::vector<std::vector<MapLayer>> pixels;
};

// N opacity maps in one pass (sample images): map i is the accumulated
// opacity under maps[i] (colour = alpha, white), equal to renderPartial with
// maps[i] alone. One brick walk and one set of values per piece; a ray ends
// when every map has terminated. Shading does not apply (opacity only).
// With `layers` also their depth layers (MapLayer). Exact for a whole volume
// only: a box behind others cannot know what lies in front of it.
// Clip planes and cut-aways (`clip`) apply to the maps as to the volume; surfaces
// and lights do not (a map is data of its curve alone).
std::vector<PartialImage> renderMaps(const FrameVolume& volume, const Camera& camera,
                                     const std::vector<TransferTable>& maps, const RenderSettings& settings,
                                     const Bounds3i& owned, RenderStats& stats, MapLayers* layers = nullptr,
                                     const ClipRegion* clip = nullptr);

}  // namespace farm
