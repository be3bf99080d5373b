#include "farm/render/render_stats.h"

#include <cstdio>

namespace farm {

RenderStats& RenderStats::operator+=(const RenderStats& o) {
  rays += o.rays;
  samples += o.samples;
  bricksVisited += o.bricksVisited;
  bricksSkipped += o.bricksSkipped;
  gradients += o.gradients;
  raysTerminatedEarly += o.raysTerminatedEarly;
  blendedSamples += o.blendedSamples;
  loadSeconds += o.loadSeconds;
  renderSeconds += o.renderSeconds;
  compositeSeconds += o.compositeSeconds;
  encodeSeconds += o.encodeSeconds;
  stepsLoaded += o.stepsLoaded;
  stepsPrefetched += o.stepsPrefetched;
  prefetchesUnused += o.prefetchesUnused;
  loadHiddenSeconds += o.loadHiddenSeconds;
  return *this;
}

std::string RenderStats::table() const {
  char b[1536];
  std::snprintf(b, sizeof b,
                "  rays                   %llu\n"
                "  samples                %llu\n"
                "  bricks visited         %llu\n"
                "  bricks skipped         %llu\n"
                "  gradients evaluated    %llu\n"
                "  rays terminated early  %llu\n"
                "  time-blended samples   %llu\n"
                "  load      %9.3f s\n"
                "  load hidden %7.3f s  (%.0f%% of the load; %llu steps loaded, %llu ahead of time, %llu of those unused)\n"
                "  render    %9.3f s\n"
                "  composite %9.3f s\n"
                "  encode    %9.3f s",
                (unsigned long long)rays, (unsigned long long)samples, (unsigned long long)bricksVisited,
                (unsigned long long)bricksSkipped, (unsigned long long)gradients,
                (unsigned long long)raysTerminatedEarly, (unsigned long long)blendedSamples, loadSeconds,
                loadHiddenSeconds, loadSeconds > 0 ? 100.0 * loadHiddenSeconds / loadSeconds : 0.0,
                (unsigned long long)stepsLoaded, (unsigned long long)stepsPrefetched,
                (unsigned long long)prefetchesUnused, renderSeconds, compositeSeconds, encodeSeconds);
  return b;
}

}  // namespace farm
