#include "farm/render/render_stats.h"

#include <algorithm>
#include <cstdio>

namespace farm {

RenderStats& RenderStats::operator+=(const RenderStats& o) {
  MarchCounters::operator+=(o);
  overlayPixels += o.overlayPixels;
  gradientBricks += o.gradientBricks;
  gradientSeconds += o.gradientSeconds;
  loadSeconds += o.loadSeconds;
  renderSeconds += o.renderSeconds;
  compositeSeconds += o.compositeSeconds;
  encodeSeconds += o.encodeSeconds;
  stepsLoaded += o.stepsLoaded;
  stepsPrefetched += o.stepsPrefetched;
  prefetchesUnused += o.prefetchesUnused;
  loadHiddenSeconds += o.loadHiddenSeconds;
  groupFrames += o.groupFrames;
  imbalanceSum += o.imbalanceSum;
  imbalanceMax = std::max(imbalanceMax, o.imbalanceMax);
  balanceWaitSeconds += o.balanceWaitSeconds;
  return *this;
}

std::string RenderStats::table() const {
  char b[2048];
  std::snprintf(b, sizeof b,
                "  rays                   %llu\n"
                "  samples                %llu\n"
                "  bricks visited         %llu\n"
                "  bricks skipped         %llu\n"
                "  gradients evaluated    %llu\n"
                "  gradient bricks built  %llu (%.3f s)\n"
                "  rays terminated early  %llu\n"
                "  time-blended samples   %llu\n"
                "  rays in SIMD packets   %llu\n"
                "  lane steps             %llu\n"
                "  surface calls          %llu\n"
                "  surface hits           %llu\n"
                "  clipped samples        %llu\n"
                "  shadow samples         %llu\n"
                "  overlay pixels         %llu\n"
                "  load      %9.3f s\n"
                "  load hidden %7.3f s  (%.0f%% of the load; exposed %.3f s; %llu steps loaded, %llu ahead of time, %llu of those unused)\n"
                "  render    %9.3f s\n"
                "  composite %9.3f s\n"
                "  encode    %9.3f s",
                (unsigned long long)rays, (unsigned long long)samples, (unsigned long long)bricksVisited,
                (unsigned long long)bricksSkipped, (unsigned long long)gradients,
                (unsigned long long)gradientBricks, gradientSeconds,
                (unsigned long long)raysTerminatedEarly, (unsigned long long)blendedSamples,
                (unsigned long long)packetRays, (unsigned long long)laneSteps,
                (unsigned long long)surfaceCalls, (unsigned long long)surfaceHits, (unsigned long long)clippedSamples,
                (unsigned long long)shadowSamples, (unsigned long long)overlayPixels, loadSeconds,
                loadHiddenSeconds, loadSeconds > 0 ? 100.0 * loadHiddenSeconds / loadSeconds : 0.0,
                std::max(0.0, loadSeconds - loadHiddenSeconds),
                (unsigned long long)stepsLoaded, (unsigned long long)stepsPrefetched,
                (unsigned long long)prefetchesUnused,
                renderSeconds, compositeSeconds, encodeSeconds);
  std::string out = b;
  if (groupFrames > 0) {
    std::snprintf(b, sizeof b,
                  "\n  imbalance mean %.3f, max %.3f over %llu data-parallel frames (slowest rank's render / mean)"
                  "\n  balance wait %9.3f s (for the slowest rank, before compositing)",
                  meanImbalance(), imbalanceMax, (unsigned long long)groupFrames, balanceWaitSeconds);
    out += b;
  }
  return out;
}

}  // namespace farm
