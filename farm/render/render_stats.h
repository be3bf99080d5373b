// What a render did, counted: the proof that a job computes only the effects it
// asks for (zero gradients without shading) and the numbers of the benchmarks.
#pragma once

#include <cstdint>
#include <string>

namespace farm {

// What the inner loop counts, per renderer, summed over its tiles and frames.
struct MarchCounters {
  uint64_t rays = 0;                 // rays that entered the volume
  uint64_t samples = 0;              // samples taken (transfer function looked up)
  uint64_t bricksVisited = 0;        // brick spans marched
  uint64_t bricksSkipped = 0;        // brick spans skipped as transparent
  uint64_t gradients = 0;            // gradients evaluated (shading only)
  uint64_t raysTerminatedEarly = 0;  // rays stopped at the early-termination opacity (or an opaque surface)
  uint64_t blendedSamples = 0;       // samples blended from two time steps (time-blend only)
  uint64_t packetRays = 0;           // rays marched in SIMD packets (0: all by the scalar reference)
  // Scene effects (docs/effects.md): each stays 0 unless the job declares its effect.
  uint64_t surfaceCalls = 0;         // surface queries sent to Embree (one per ray with surfaces)
  uint64_t surfaceHits = 0;          // surface hits handed to the loop (clipped and hidden ones not counted)
  uint64_t clippedSamples = 0;       // samples removed by clip planes and cut-aways
  uint64_t shadowSamples = 0;        // light-volume lookups at shaded samples and surface hits (shadows only)

  MarchCounters& operator+=(const MarchCounters& o);
};

// A job's report: the loop's counters and what the job around the loop did
// (loading, compositing, encoding, overlays, the balance of data-parallel frames).
struct RenderStats : MarchCounters {
  uint64_t overlayPixels = 0;        // frame pixels painted by overlays (title, time label, legend)
  double loadSeconds = 0, renderSeconds = 0, compositeSeconds = 0, encodeSeconds = 0;
  // Time steps: loaded (on demand or ahead), of which prefetched (loaded on
  // a background thread while frames rendered) and prefetched but never used;
  // the seconds of loading that frames did not wait for.
  uint64_t stepsLoaded = 0, stepsPrefetched = 0, prefetchesUnused = 0;
  double loadHiddenSeconds = 0;
  // Data-parallel frames (render groups of more than one rank). A frame's
  // render imbalance is its slowest rank's render time over the ranks' mean;
  // balanceWaitSeconds is this rank's wait for the slowest before compositing.
  uint64_t groupFrames = 0;
  double imbalanceSum = 0, imbalanceMax = 0;
  double balanceWaitSeconds = 0;
  double meanImbalance() const { return groupFrames ? imbalanceSum / double(groupFrames) : 0.0; }

  using MarchCounters::operator+=;
  RenderStats& operator+=(const RenderStats& o);
  std::string table() const;  // human-readable, one line per counter
};

}  // namespace farm
