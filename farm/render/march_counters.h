// What the inner loop counts: the proof that a job computes only the effects
// it asks for (zero gradients without shading) and the numbers of the
// benchmarks. The loop sees these alone; the job's report around them (load,
// compositing, encoding, balance) is RenderStats (render_stats.h).
#pragma once

#include <cstdint>

namespace farm {

// Per renderer, summed over its tiles and frames.
struct MarchCounters {
  uint64_t rays = 0;                 // rays that entered the volume
  uint64_t samples = 0;              // samples taken (transfer function looked up)
  uint64_t bricksVisited = 0;        // brick spans marched
  uint64_t bricksSkipped = 0;        // brick spans skipped as transparent
  uint64_t gradients = 0;            // gradients evaluated (shading only)
  uint64_t raysTerminatedEarly = 0;  // rays stopped at the early-termination opacity (or an opaque surface)
  uint64_t blendedSamples = 0;       // samples blended from two time steps (time-blend only)
  uint64_t packetRays = 0;           // rays marched in SIMD packets (0: all by the scalar reference)
  // Pieces the loop's lanes stepped over: sampled, passed over (another
  // renderer's), or entering a transparent brick. With the jumps over
  // transparent bricks about samples + 1 or 2 per brick skipped; a lost jump
  // walks the brick piece by piece with the same image and samples
  // (SpaceSkipping.AJumpOverATransparentBrickCostsOneOrTwoSteps).
  uint64_t laneSteps = 0;
  // Scene effects (docs/effects.md): each stays 0 unless the job declares its effect.
  uint64_t surfaceCalls = 0;         // surface queries sent to Embree (one per ray with surfaces)
  uint64_t surfaceHits = 0;          // surface hits handed to the loop (clipped and hidden ones not counted)
  uint64_t clippedSamples = 0;       // samples removed by clip planes and cut-aways
  uint64_t shadowSamples = 0;        // light-volume lookups at shaded samples and surface hits (shadows only)

  MarchCounters& operator+=(const MarchCounters& o);
};

}  // namespace farm
