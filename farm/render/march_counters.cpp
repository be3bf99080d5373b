#include "farm/render/march_counters.h"

namespace farm {

MarchCounters& MarchCounters::operator+=(const MarchCounters& o) {
  rays += o.rays;
  samples += o.samples;
  bricksVisited += o.bricksVisited;
  bricksSkipped += o.bricksSkipped;
  gradients += o.gradients;
  raysTerminatedEarly += o.raysTerminatedEarly;
  blendedSamples += o.blendedSamples;
  packetRays += o.packetRays;
  laneSteps += o.laneSteps;
  surfaceCalls += o.surfaceCalls;
  surfaceHits += o.surfaceHits;
  clippedSamples += o.clippedSamples;
  shadowSamples += o.shadowSamples;
  return *this;
}

}  // namespace farm
