// A job's overlays as the frame loop sees them: built once per job on the
// rank that finishes frames, painted onto each composited frame before the
// background is applied and the frame is encoded. A job without <overlays>
// loads no font and paints nothing.
#pragma once

#include <memory>
#include <vector>

#include "farm/image/image.h"
#include "farm/job/job_spec.h"
#include "farm/overlay/overlay_painter.h"
#include "farm/volume/brick_volume.h"

namespace farm {

class JobOverlays {
 public:
  JobOverlays(const JobSpec& job, const VolumeInfo& info);
  bool any() const { return painter_ != nullptr; }
  // The frame at fractional time step `time` with the subranges `ranges`;
  // returns the pixels painted (RenderStats::overlayPixels).
  uint64_t paint(PartialImage& frame, double time, int frameIndex, const std::vector<RangeSpec>& ranges);

 private:
  const JobSpec& job_;
  std::unique_ptr<OverlayPainter> painter_;
};

}  // namespace farm
