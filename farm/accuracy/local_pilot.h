// The estimate's renderer in one process: farm::render (or renderMaps) of a
// whole volume, one time step. For the tests and bench_accuracy; a farm
// job's pilot renders through its render groups (worker/jobs/job_accuracy.h).
#pragma once

#include <vector>

#include "farm/accuracy/pilot_renderer.h"
#include "farm/job/job_spec.h"
#include "farm/render/camera.h"
#include "farm/volume/brick_volume.h"

namespace farm {

struct LocalView {
  OrbitView view;
  std::vector<RangeSpec> ranges;  // the frame's subranges (Gaussian transfer functions)
  int width = 0, height = 0;
};

class LocalPilot : public PilotRenderer {
 public:
  // Renders `job`'s volume `volume` as the job would (its interpolation,
  // shading, light, background); opacity maps of every curve when `maps`.
  LocalPilot(const JobSpec& job, const BrickVolume& volume, std::vector<LocalView> views, bool maps = false);

  int views() const override { return int(views_.size()); }
  std::pair<int, int> size(int view) const override;
  PilotRender render(int view, int width, int height, const QualitySetting& setting) override;
  StepBound stepBound(int view) override;

 private:
  const JobSpec& job_;
  const BrickVolume& volume_;
  std::vector<LocalView> views_;
  bool maps_;
  std::vector<float> gradients_;  // per stored brick, computed on first use
};

// The render of `job` (one time step, the whole volume) with `setting`,
// converted to what its output stores: the image over the job's background,
// or a view's opacity maps. What the tests and bench_accuracy measure with.
PilotRender renderLocal(const JobSpec& job, const BrickVolume& volume, const LocalView& view,
                        const QualitySetting& setting, bool maps = false);

}  // namespace farm
