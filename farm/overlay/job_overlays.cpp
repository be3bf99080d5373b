#include "farm/overlay/job_overlays.h"

#include "farm/render/frame_setup.h"

namespace farm {

JobOverlays::JobOverlays(const JobSpec& job, const VolumeInfo& info) : job_(job) {
  if (job.overlays.any()) painter_ = std::make_unique<OverlayPainter>(job.overlays, info);
}

uint64_t JobOverlays::paint(PartialImage& frame, double time, int frameIndex, const std::vector<RangeSpec>& ranges) {
  if (!painter_) return 0;
  OverlayFrame f;
  f.time = time;
  f.frame = frameIndex;
  if (job_.overlays.legend) f.transfer = makeTransferFunction(job_, ranges);
  return painter_->paint(frame, f).pixels;
}

}  // namespace farm
