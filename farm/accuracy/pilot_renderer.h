// What the accuracy estimate needs of a renderer, and nothing of its insides:
// the job's views rendered at a size and a quality setting, with the samples
// they took and their wall time. The worker implements it over a render group
// (collective: every rank of the group calls the same renders in the same
// order, the images arrive on the group's root); local_pilot.h over
// farm::render in one process. So the estimate is built on the renderer's
// public API only.
#pragma once

#include <cstdint>
#include <utility>

#include "farm/accuracy/image_error.h"
#include "farm/accuracy/quality_setting.h"
#include "farm/accuracy/step_bound.h"

namespace farm {

struct PilotRender {
  ChannelImage image;  // on the root only (empty elsewhere)
  // The accumulated opacity that ends a ray, per pixel and channel of
  // `image` where it differs (one channel for a colour frame: its alpha; the
  // maps themselves for opacity maps): what early termination compares.
  ChannelImage opacity;
  uint64_t samples = 0;  // taken by every rank of the render together
  double seconds = 0;    // wall time of the render
  // CPU time of the render (every thread of the process; of the busiest rank
  // of a group): the work, which a machine loaded by others disturbs far less
  // than the wall time. The estimate ranks settings by it.
  double cpuSeconds = 0;
};

// CPU seconds of this process so far (every thread).
double processCpuSeconds();

class PilotRenderer {
 public:
  virtual ~PilotRenderer() = default;
  // The views the pilot may render (frames of a video, views of a samples
  // job, the image), and a view's output size.
  virtual int views() const = 0;
  virtual std::pair<int, int> size(int view) const = 0;
  // View `view` at width x height with the setting.
  virtual PilotRender render(int view, int width, int height, const QualitySetting& setting) = 0;
  // The data's bound on the step in view `view` (its time step and transfer function).
  virtual StepBound stepBound(int view) = 0;
  // True where the images arrive; the root's value on every rank (a broadcast
  // in the worker), for the decisions the estimate takes from the images.
  virtual bool root() const { return true; }
  virtual double agree(double rootValue) { return rootValue; }
};

}  // namespace farm
