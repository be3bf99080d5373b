// A job's report: the loop's counters (MarchCounters, march_counters.h) and
// what the job around the loop did: loading, compositing, encoding, overlays,
// the balance of data-parallel frames. farm-render prints it after each job
// ("render statistics").
#pragma once

#include <string>

#include "farm/render/march_counters.h"

namespace farm {

struct RenderStats : MarchCounters {
  uint64_t overlayPixels = 0;        // frame pixels painted by overlays (title, time label, legend)
  // Gradient-channel bricks this renderer's frames computed (each on its first
  // need, before the march: BrickVolume::buildGradients), per step, and the
  // seconds it took (inside the render time).
  uint64_t gradientBricks = 0;
  double gradientSeconds = 0;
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
