#include "worker/report/frame_preview.h"

#include "farm/image/preview_image.h"

namespace worker {

bool PreviewThrottle::due(bool last) const { return !any_ || last || Clock::now() - lastTaken_ >= interval_; }

void PreviewThrottle::frameDone(int index, const farm::ImageRGB8& frame, bool last) {
  if (!due(last)) return;
  any_ = true;
  lastTaken_ = Clock::now();
  ++taken_;
  sink_(index, farm::previewOf(frame));
}

}  // namespace worker
