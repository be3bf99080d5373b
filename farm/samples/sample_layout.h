// Where the cameras of a sample-image job (the "object movie", thesis 4.3)
// stand, and which file holds what.
//
// Rings: zenithSteps rings at zenith_r = 180 * (r + 0.5) / zenithSteps degrees,
// the midpoints of equal zenith bands, so no ring sits on a pole (0 < zenith <
// 180) and the rings are symmetric about the equator.
// Views of ring r: n_r views at azimuth 360 * k / n_r, k = 0..n_r-1 (0 <= a < 360),
// n_r = azimuthSteps, or with pole-aware sampling
//   n_r = max(1, round(azimuthSteps * sin(zenith_r))),
// so that each view covers about the same solid angle (a ring's circumference
// shrinks with sin(zenith)).
// Strips: one per (time step, ring, file kind); views side by side in azimuth
// order, view k at pixel x = k * width, y = 0.
// Files per time step: zenithSteps * ceil(N / 3) map JPEGs, plus
// zenithSteps colour JPEGs when the job has a colour transfer function, plus
// zenithSteps * ceil(N / 3) JPEGs of each of the 5 kinds of depth layer when
// it asks for them (depth_layers.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/job/job_spec.h"

namespace farm {

struct SampleRing {
  int index = 0;
  float zenith = 90;             // degrees
  std::vector<float> azimuths;   // degrees, increasing, in [0, 360)
  int views() const { return int(azimuths.size()); }
};

// Curve i of N lives in channel i % 3 ("r", "g", "b") of channel group i / 3.
struct CurveChannel {
  int group = 0;
  int channel = 0;
};
inline CurveChannel channelOfCurve(int curve) { return {curve / 3, curve % 3}; }
inline int channelGroups(int curves) { return (curves + 2) / 3; }
// The curves of group g: [first, last].
inline int firstCurveOfGroup(int g) { return 3 * g; }
int lastCurveOfGroup(int g, int curves);

struct SampleLayout {
  int zenithSteps = 0, azimuthSteps = 0;
  int width = 0, height = 0;   // of one view
  int curves = 0;
  bool poleAware = false;
  bool colorStrips = false;    // the job gives a colour transfer function
  bool depthLayers = false;
  std::vector<int> timesteps;  // the dataset's step numbers, increasing
  std::vector<SampleRing> rings;

  int views() const;                      // per time step
  int stripWidth(int ring) const { return rings[size_t(ring)].views() * width; }
  // Pixel rectangle of view v in its ring's strip.
  // (The same in every ring: views are side by side from x = 0.)
  Rect2i viewRect(int /*ring*/, int view) const { return {view * width, 0, (view + 1) * width, height}; }
  // Pixels of one time step's views (one image set, e.g. one channel).
  int64_t pixelsPerTimestep() const { return int64_t(views()) * width * height; }
  // The same for the full (not pole-aware) layout: zenithSteps * azimuthSteps views.
  int64_t fullLayoutPixels() const { return int64_t(zenithSteps) * azimuthSteps * width * height; }
  int filesPerTimestep() const;
  int fileCount() const { return int(timesteps.size()) * filesPerTimestep(); }
};

// The layout of a samples job over a source with `availableTimesteps` steps
// (resolves lastTimestep = -1 to the last one). Throws std::invalid_argument
// on a bad configuration.
SampleLayout makeSampleLayout(const JobSpec& job, int availableTimesteps);

// Views of ring r at a zenith angle (the pole-aware rule above).
int poleAwareViews(int azimuthSteps, float zenithDegrees);
float ringZenith(int ring, int zenithSteps);

// Kinds of depth layer (depth_layers.h).
constexpr int kDepthLayerKinds = 5;

// File names, e.g. t0003_ring2_curves0-2.jpg, t0003_ring2_color.jpg,
// t0003_ring2_run-depth_curves3-5.jpg.
std::string curveStripName(int timestep, int ring, int group, int curves);
std::string colorStripName(int timestep, int ring);
std::string layerStripName(int timestep, int ring, const std::string& kind, int group, int curves);

// The colour transfer function of the colour strips: the first keyframe's
// ranges (a samples job with a keyframe asks for colour strips).
bool hasColorStrips(const JobSpec& job);

}  // namespace farm
