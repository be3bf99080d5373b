#include "farm/samples/sample_layout.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace farm {

int lastCurveOfGroup(int g, int curves) { return std::min(3 * g + 2, curves - 1); }

float ringZenith(int ring, int zenithSteps) { return 180.0f * (float(ring) + 0.5f) / float(zenithSteps); }

int poleAwareViews(int azimuthSteps, float zenithDegrees) {
  const double n = std::round(double(azimuthSteps) * std::sin(double(zenithDegrees) * 3.14159265358979323846 / 180.0));
  return std::max(1, int(n));
}

bool hasColorStrips(const JobSpec& job) { return !job.keyframes.empty(); }

int SampleLayout::views() const {
  int n = 0;
  for (const SampleRing& r : rings) n += r.views();
  return n;
}

int SampleLayout::filesPerTimestep() const {
  return zenithSteps * (channelGroups(curves) * (1 + (depthLayers ? kDepthLayerKinds : 0)) + (colorStrips ? 1 : 0));
}

SampleLayout makeSampleLayout(const JobSpec& job, int availableTimesteps) {
  const SamplesSpec& s = job.samples;
  if (s.zenithSteps < 1 || s.azimuthSteps < 1) throw std::invalid_argument("samples: zenith-steps and azimuth-steps must be at least 1");
  if (s.width < 1 || s.height < 1) throw std::invalid_argument("samples: width and height must be positive");
  if (job.transfer.kind != TransferKind::Gaussian || job.transfer.curves < 1)
    throw std::invalid_argument("samples: needs a Gaussian transfer function with at least one curve");
  const int last = s.lastTimestep < 0 ? availableTimesteps - 1 : s.lastTimestep;
  if (s.firstTimestep < 0 || last < s.firstTimestep || last >= availableTimesteps)
    throw std::invalid_argument("samples: time steps " + std::to_string(s.firstTimestep) + "-" + std::to_string(last) +
                                " outside the dataset's 0-" + std::to_string(availableTimesteps - 1));
  SampleLayout l;
  l.zenithSteps = s.zenithSteps;
  l.azimuthSteps = s.azimuthSteps;
  l.width = s.width;
  l.height = s.height;
  l.curves = job.transfer.curves;
  l.poleAware = s.poleAware;
  l.colorStrips = hasColorStrips(job);
  l.depthLayers = s.depth;
  for (int t = s.firstTimestep; t <= last; ++t) l.timesteps.push_back(t);
  for (int r = 0; r < s.zenithSteps; ++r) {
    SampleRing ring;
    ring.index = r;
    ring.zenith = ringZenith(r, s.zenithSteps);
    const int n = s.poleAware ? poleAwareViews(s.azimuthSteps, ring.zenith) : s.azimuthSteps;
    for (int k = 0; k < n; ++k) ring.azimuths.push_back(360.0f * float(k) / float(n));
    l.rings.push_back(std::move(ring));
  }
  return l;
}

std::string curveStripName(int timestep, int ring, int group, int curves) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "t%04d_ring%d_curves%d-%d.jpg", timestep, ring, firstCurveOfGroup(group),
                lastCurveOfGroup(group, curves));
  return buf;
}

std::string colorStripName(int timestep, int ring) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "t%04d_ring%d_color.jpg", timestep, ring);
  return buf;
}

std::string layerStripName(int timestep, int ring, const std::string& kind, int group, int curves) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "t%04d_ring%d_%s_curves%d-%d.jpg", timestep, ring, kind.c_str(), firstCurveOfGroup(group),
                lastCurveOfGroup(group, curves));
  return buf;
}

}  // namespace farm
